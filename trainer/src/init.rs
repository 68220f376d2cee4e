//! Untrained policies: actors as burn initialises them, exported to
//! plain Rust the way a trained run exports its actors.
//!
//! Used by `trainer policy-init` (a file to wire up a consumer before any
//! training) and by the actor benchmark.

use anyhow::Result;
use burn::tensor::Device;
use fmaac_core::nn::ActorArch;
use fmaac_core::{EnvConfig, ObsLayout, PolicyFile};

use crate::nets::actor::ActorBank;

/// Untrained burn actors, one per UAV of `env`, from `seed`.
pub fn random_nets(arch: &ActorArch, env: &EnvConfig, seed: u64, device: &Device) -> ActorBank {
    let layout = ObsLayout::new(env.resolved_radar_slots());
    crate::nets::seeded(device, seed, || ActorBank::init(arch.clone(), layout, env.num_agents, device))
}

/// A policy file of untrained actors, one per UAV of `env`.
pub fn random_policy(arch: ActorArch, algorithm: &str, env: EnvConfig, seed: u64) -> Result<PolicyFile> {
    let actors = random_nets(&arch, &env, seed, &Device::flex()).to_core()?;
    crate::io::policy_file(algorithm, arch, env, seed, 0, actors)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn untrained_file_round_trips_through_disk() {
        let dir = std::env::temp_dir().join(format!("fmaac-init-{}", std::process::id()));
        let path = dir.join("p.safetensors");
        let p = random_policy(ActorArch::fusion(), "fmaac", EnvConfig::default(), 3).unwrap();
        crate::io::write_policy(&path, &p).unwrap();
        assert_eq!(crate::io::read_policy(&path).unwrap(), p);
        std::fs::remove_dir_all(dir).ok();
    }
}
