//! Planner-guided exploration (`train --guide-envs`).

#![allow(clippy::unwrap_used)]

use burn::tensor::Device;
use fmaac_core::{EnvConfig, ObsScaling};
use fmaac_trainer::train::{Algo, EpisodeRecord, RunOptions, TrainConfig, train};

/// Two environments of the default map, 300-step episodes, and a batch
/// the buffer never reaches: the actors stay as initialised.
fn guided_run() -> TrainConfig {
    let mut c = TrainConfig::paper(Algo::Fmaac);
    c.env = EnvConfig { episode_len: 300, obs_scaling: ObsScaling::Scaled, ..EnvConfig::default() };
    (c.episodes, c.envs, c.batch, c.buffer) = (4, 2, 10_000, 10_000);
    (c.guide_envs, c.guide_episodes) = (1, Some(2));
    c
}

#[test]
fn the_planner_flies_the_guided_environments_until_the_given_episode() {
    let d = std::env::temp_dir().join(format!("fmaac-guide-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    let opts = RunOptions::new(false, false, Device::flex());
    train(&d, guided_run(), None, &opts).unwrap();
    let log: Vec<EpisodeRecord> = std::fs::read_to_string(d.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let guided: Vec<bool> = log.iter().map(|e| e.guided).collect();
    assert_eq!(guided, [true, false, false, false]);
    // The planner delivers within 300 steps; untrained actors do not.
    assert!(log[0].small + log[0].big > 0, "{:?}", log[0]);
    for e in &log[1..] {
        assert_eq!(e.small + e.big, 0, "{e:?}");
    }
    // The guide is part of the run's config, so a resume keeps it.
    let cfg: TrainConfig = serde_json::from_str(&std::fs::read_to_string(d.join("config.json")).unwrap()).unwrap();
    assert_eq!((cfg.guide_envs, cfg.guide_episodes), (1, Some(2)));
    std::fs::remove_dir_all(&d).ok();
}
