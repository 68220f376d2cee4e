//! Untrained policies: actors as burn initialises them, exported to
//! plain Rust the way a trained run exports its actors.
//!
//! Used by `trainer policy-init` (a file to wire up a consumer before any
//! training) and by the actor benchmark; [`policy_file`] is how every
//! learner's actors become a policy file.

use anyhow::Result;
use burn::tensor::Device;
use fmaac_core::nn::{Actor, ActorArch};
use fmaac_core::{EnvConfig, ObsLayout, PolicyFile, PolicyMeta};

use crate::nets::actor::ActorBank;

/// Untrained burn actors, one per UAV of `env`, from `seed`.
pub fn random_nets(arch: &ActorArch, env: &EnvConfig, seed: u64, device: &Device) -> ActorBank {
    let layout = ObsLayout::new(env.resolved_radar_slots());
    crate::nets::seeded(device, seed, || ActorBank::init(arch.clone(), layout, env.num_agents, device))
}

/// A policy file of untrained actors, one per UAV of `env`.
pub fn random_policy(arch: ActorArch, algorithm: &str, env: EnvConfig, seed: u64) -> Result<PolicyFile> {
    let actors = random_nets(&arch, &env, seed, &Device::flex()).to_core()?;
    policy_file(algorithm, arch, env, seed, 0, actors)
}

/// A policy file of `actors` (one per UAV of `env`), with the metadata a
/// consumer needs to run them.
pub fn policy_file(
    algorithm: &str,
    arch: ActorArch,
    env: EnvConfig,
    seed: u64,
    episodes: u64,
    actors: Vec<Actor>,
) -> Result<PolicyFile> {
    let meta = PolicyMeta {
        algorithm: algorithm.into(),
        arch,
        layout: ObsLayout::new(env.resolved_radar_slots()),
        obs_scaling: env.obs_scaling,
        // One per UAV, or one shared by all.
        agents_trained: actors.len(),
        env,
        seed,
        episodes,
        eval: None,
        decision_period: 1,
    };
    Ok(PolicyFile::new(meta, actors)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn untrained_file_round_trips_through_bytes() {
        let p = random_policy(ActorArch::fusion(), "fmaac", EnvConfig::default(), 3).unwrap();
        assert_eq!(PolicyFile::from_bytes(&p.to_bytes().unwrap()).unwrap(), p);
        assert_eq!(p.meta.agents_trained, EnvConfig::default().num_agents);
    }
}
