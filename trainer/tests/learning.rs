//! The learning test: a short run of the default protocol on a small
//! scene makes the greedy policy of F-MAAC, MAAC and MAPPO beat random
//! play and every constant action on 40 layouts it never trained on, for
//! two training seeds each.
//!
//! The small scene: 2 UAVs, a 4 x 4 map without buildings, 200-step
//! episodes; the default protocol (`configs/default.toml`: a
//! decision every 5 physics steps, 3-step targets, shared parameters, the
//! learned temperature, the big-cargo bonus; its collision penalty starts
//! after these runs end) for 1 500 episodes: 2 396 updates of batch 128
//! for F-MAAC and MAAC, 940 PPO gradient steps for MAPPO, 5-40 s each in a
//! debug build. The policies are scored under the paper's rules
//! (`EnvConfig::paper_rules`), as `trainer eval` scores them.
//!
//! Runs are reproducible (`tests/reproducible.rs`), so each seed's figure
//! is one number on a given machine; it differs across machines (burn picks
//! AVX2 or AVX-512 kernels at run time), so the test asserts the margins,
//! not the figures. The command line, and its evaluation:
//! `trainer train --algo A --set env.num_agents=2 --set env.map_size=4
//! --set env.num_buildings=0 --set env.episode_len=200 --episodes 1500
//! --seed S`, then `trainer eval --policy
//! runs/A-sS/policy.safetensors --agents 2 --map-size 4 --buildings 0
//! --steps 200 --episodes 40 --seed 10000`; `--policy constant:down` and
//! the other actions give the constant rows. Random play scores -1.87
//! (median -0.84), the best constant action (Down) 3.87 (1.64), on any
//! host. Greedy mean return (median) for seeds 1-5:
//!
//! - 2-core AMD EPYC, AVX2 only (2026-12-25), 1 500 episodes: F-MAAC 228.9
//!   (166.1), 240.9 (196.2), 314.4 (291.5), 300.0 (274.2), 174.1 (103.0);
//!   MAPPO 309.5 (259.1), 331.4 (297.1), 341.8 (299.7), 278.0 (266.3),
//!   335.5 (281.5); MAAC seeds 1-2 364.9 (342.1), 304.0 (304.7).
//! - The same host at 1 000 episodes, the budget before: MAPPO seed 2 67.1
//!   (-1.70), under random play's median, and F-MAAC seed 1 52.4 (4.46);
//!   MAAC 166.5-321.9 (146.8-311.9).
//! - 2-core AMD EPYC with AVX-512, 1 000 episodes: F-MAAC 133.6-250.3
//!   (29.9-224.5), MAAC 206.1-312.4 (155.9-296.3), MAPPO 131.0-285.9
//!   (24.8-244.1).
//!
//! With 500 episodes two of five MAAC seeds fell to or below Down's
//! median (AVX-512). The paper's protocol on the same scene (`--config
//! paper`, 1 000 episodes, 7 996 updates, 46 s) learned much less there:
//! F-MAAC seed 1 -5.13, below random play; MAAC seed 2 1.09; MAPPO seed 1
//! a median of 0.21.

#![allow(clippy::unwrap_used)]

use burn::tensor::Device;
use fmaac_core::{ActMode, Action, EnvConfig, ObsScaling};
use fmaac_learn::stats::Summary;
use fmaac_trainer::eval::{LoadedPolicy, evaluate};
use fmaac_trainer::train::{Algo, RunOptions, TrainConfig, train};

/// The small scene under the default protocol, 1 500 episodes.
fn small(algo: Algo, seed: u64) -> TrainConfig {
    let mut cfg = TrainConfig::default_protocol(algo);
    cfg.env = EnvConfig {
        num_agents: 2,
        map_size: 4,
        num_buildings: 0,
        episode_len: 200,
        obs_scaling: ObsScaling::Scaled,
        ..cfg.env
    };
    cfg.episodes = 1500;
    cfg.checkpoint_every = 100;
    cfg.keep_checkpoints_every = 0;
    cfg.seed = seed;
    cfg
}

/// Trains `algo` with seed `seed` on the small config and checks that its
/// greedy policy beats random play and the best constant action, mean (by
/// 2) and median, on the same 40 episodes.
fn learns(algo: Algo, seed: u64) {
    // One training at a time: each keeps both cores busy.
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let cfg = small(algo, seed);
    let dir = std::env::temp_dir().join(format!("fmaac-learning-{}-{}-s{seed}", algo.name(), std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let opts = RunOptions::new(false, false, Device::flex());
    let run = train(&dir, cfg.clone(), None, &opts).unwrap();
    let policy = fmaac_trainer::io::read_policy(&run.policy).unwrap();

    // Seeds 10 000.. are not among the training episodes' layouts.
    let eval = |p: &LoadedPolicy| {
        evaluate(&cfg.env.paper_rules(), p, ActMode::Greedy, 40, 10_000, true).unwrap().summary.mean_return
    };
    let trained = eval(&LoadedPolicy::Neural("trained".into(), Box::new(policy)));
    let random = eval(&LoadedPolicy::Random);
    // Pressing one action whatever the UAV sees (Down earns a positive
    // return here): the trained actors must read their observations.
    let constants: Vec<(Action, Summary)> = Action::ALL.map(|a| (a, eval(&LoadedPolicy::Constant(a)))).into();
    let best = |f: fn(&Summary) -> f64| {
        constants.iter().map(|(a, s)| (*a, f(s))).max_by(|x, y| x.1.total_cmp(&y.1)).expect("seven actions")
    };
    let (best_mean, best_median) = (best(|s| s.mean), best(|s| s.median));
    let name = algo.name();
    eprintln!(
        "{name} seed {seed} mean return: trained {:.2} (median {:.2}), random {:.2} (median {:.2}), best constant \
         {:?} {:.2} (best median: {:?} {:.2})",
        trained.mean,
        trained.median,
        random.mean,
        random.median,
        best_mean.0,
        best_mean.1,
        best_median.0,
        best_median.1
    );
    assert!(
        trained.mean > random.mean + 2.0,
        "{name} seed {seed}: trained {:.2} vs random {:.2}",
        trained.mean,
        random.mean
    );
    assert!(trained.median > random.median, "{name} seed {seed}: median {:.2} vs random's", trained.median);
    assert!(
        trained.mean > best_mean.1 + 2.0,
        "{name} seed {seed}: trained {:.2} vs {:?} {:.2}",
        trained.mean,
        best_mean.0,
        best_mean.1
    );
    assert!(
        trained.median > best_median.1,
        "{name} seed {seed}: median {:.2} vs {:?}'s",
        trained.median,
        best_median.0
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_short_fmaac_run_beats_random_and_constant_play_seed_1() {
    learns(Algo::Fmaac, 1);
}

#[test]
fn a_short_fmaac_run_beats_random_and_constant_play_seed_2() {
    learns(Algo::Fmaac, 2);
}

#[test]
fn a_short_maac_run_beats_random_and_constant_play_seed_1() {
    learns(Algo::Maac, 1);
}

#[test]
fn a_short_maac_run_beats_random_and_constant_play_seed_2() {
    learns(Algo::Maac, 2);
}

#[test]
fn a_short_mappo_run_beats_random_and_constant_play_seed_1() {
    learns(Algo::Mappo, 1);
}

#[test]
fn a_short_mappo_run_beats_random_and_constant_play_seed_2() {
    learns(Algo::Mappo, 2);
}
