//! Untrained policies: actors with PyTorch-style uniform initialisation.
//!
//! Used by `trainer policy-init` (a file to wire up a consumer before any
//! training) and by the actor benchmark.

use anyhow::{Result, anyhow};
use fmaac_core::nn::{Actor, ActorArch, Linear};
use fmaac_core::{EnvConfig, EnvRng, ObsLayout, PolicyFile, PolicyMeta};

/// One actor with every weight and bias uniform in `±1/sqrt(inputs)`.
pub fn random_actor(arch: &ActorArch, layout: ObsLayout, rng: &mut EnvRng) -> Result<Actor> {
    let layers = arch
        .layers(&layout)
        .iter()
        .map(|s| {
            let mut l = Linear::zeros(s.in_dim, s.out_dim);
            let bound = 1.0 / (s.in_dim as f32).sqrt();
            l.weight.iter_mut().for_each(|w| *w = rng.uniform(-bound, bound));
            l.bias.iter_mut().for_each(|b| *b = rng.uniform(-bound, bound));
            l
        })
        .collect();
    Actor::new(arch.clone(), layout, layers).map_err(|l| anyhow!("layer {} does not fit the architecture", l.name))
}

/// A policy file of untrained actors, one per UAV of `env`.
pub fn random_policy(arch: ActorArch, algorithm: &str, env: EnvConfig, seed: u64) -> Result<PolicyFile> {
    let layout = ObsLayout::new(env.resolved_radar_slots());
    let mut rng = EnvRng::new(seed);
    let actors = (0..env.num_agents).map(|_| random_actor(&arch, layout, &mut rng)).collect::<Result<Vec<_>>>()?;
    let meta = PolicyMeta {
        algorithm: algorithm.into(),
        arch,
        layout,
        obs_scaling: env.obs_scaling,
        agents_trained: env.num_agents,
        env,
        seed,
        episodes: 0,
        eval: None,
    };
    Ok(PolicyFile::new(meta, actors)?)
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
