//! Runs that start from a policy file's actors (`train --init-actors`).

#![allow(clippy::unwrap_used)]

use burn::tensor::Device;
use fmaac_core::nn::ActorArch;
use fmaac_core::{EnvConfig, ObsScaling};
use fmaac_trainer::train::{Algo, RunOptions, TrainConfig, train};
use fmaac_trainer::{init, io};

/// One 30-step episode of 2 UAVs whose batch is never reached, so the run
/// makes no update and its policy file holds the actors it started with.
fn no_update_run() -> TrainConfig {
    let mut c = TrainConfig::paper(Algo::Fmaac);
    c.env = EnvConfig {
        num_agents: 2,
        map_size: 4,
        num_buildings: 0,
        episode_len: 30,
        obs_scaling: ObsScaling::Scaled,
        ..EnvConfig::default()
    };
    (c.episodes, c.batch, c.buffer) = (1, 1000, 1000);
    c
}

#[test]
fn a_run_starts_from_the_given_actors_and_rejects_foreign_ones() {
    let d = std::env::temp_dir().join(format!("fmaac-init-actors-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    let opts = RunOptions::new(false, false, Device::flex());
    let cfg = no_update_run();

    let start = init::random_policy(ActorArch::fusion(), "fmaac", cfg.env.clone(), 7).unwrap();
    let path = d.join("start.safetensors");
    io::write_policy(&path, &start).unwrap();
    let run = train(&d.join("run"), TrainConfig { init_actors: Some(path), ..cfg.clone() }, None, &opts).unwrap();
    assert_eq!(io::read_policy(&run.policy).unwrap().actors, start.actors);
    // Without the flag the same seed starts elsewhere.
    let plain = train(&d.join("plain"), cfg.clone(), None, &opts).unwrap();
    assert_ne!(io::read_policy(&plain.policy).unwrap().actors, start.actors);

    // With a warm-up longer than the run, updates leave the actors as they
    // started.
    let mut warm = cfg.clone();
    (warm.batch, warm.steps_per_update, warm.actor_warmup) = (16, 10, 1_000);
    warm.init_actors = Some(d.join("start.safetensors"));
    let run = train(&d.join("warm"), warm.clone(), None, &opts).unwrap();
    assert!(run.updates > 0);
    assert_eq!(io::read_policy(&run.policy).unwrap().actors, start.actors);
    warm.actor_warmup = 0;
    let run = train(&d.join("cold"), warm, None, &opts).unwrap();
    assert_ne!(io::read_policy(&run.policy).unwrap().actors, start.actors);

    // One actor starts both UAVs of the run.
    let one = init::random_policy(ActorArch::fusion(), "fmaac", cfg.env.clone(), 9).unwrap();
    let meta = fmaac_core::PolicyMeta { agents_trained: 1, ..one.meta.clone() };
    let one = fmaac_core::PolicyFile { meta, actors: one.actors[..1].to_vec() };
    let path = d.join("one.safetensors");
    io::write_policy(&path, &one).unwrap();
    let run = train(&d.join("lent"), TrainConfig { init_actors: Some(path), ..cfg.clone() }, None, &opts).unwrap();
    assert_eq!(io::read_policy(&run.policy).unwrap().actors, [one.actors[0].clone(), one.actors[0].clone()]);

    // MAAC's actors do not fit an F-MAAC run; raw-observation actors do
    // not fit a run that scales them.
    let mlp = d.join("mlp.safetensors");
    io::write_policy(&mlp, &init::random_policy(ActorArch::maac(), "maac", cfg.env.clone(), 7).unwrap()).unwrap();
    let raw = d.join("raw.safetensors");
    let raw_env = EnvConfig { obs_scaling: ObsScaling::Raw, ..cfg.env.clone() };
    io::write_policy(&raw, &init::random_policy(ActorArch::fusion(), "fmaac", raw_env, 7).unwrap()).unwrap();
    for (name, file) in [("mlp", mlp), ("raw", raw)] {
        let c = TrainConfig { init_actors: Some(file.clone()), ..cfg.clone() };
        let err = format!("{:#}", train(&d.join(name), c, None, &opts).unwrap_err());
        assert!(err.contains("cannot start this run from the actors of"), "{name}: {err}");
        assert!(err.contains(&file.display().to_string()), "{name}: {err}");
    }
    std::fs::remove_dir_all(&d).ok();
}
