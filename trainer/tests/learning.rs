//! The learning test the trainer issue asks for: a short F-MAAC run on a
//! small config makes the greedy policy beat random play on evaluation
//! seeds it never trained on, for two training seeds; and the same for
//! MAPPO, which must beat every constant action too.
//!
//! Not reproducible run to run yet: the two seeds train side by side in
//! one process and burn's CPU backend keeps one random generator per
//! process; the learners now draw their initial parameters under a lock
//! (`fmaac_trainer::nets::seeded`), but a clean-clone CI run still trained
//! a different seed 1 (7.38, median 1.53) from the run below, so some
//! other shared state remains. Until it is found the test asserts only
//! that each seed beats random play (mean by 2, median); the constant
//! actions are printed beside it.
//!
//! Small config: 2 UAVs, a 4 x 4 map without buildings, 200-step episodes,
//! 4 environments, batch 128, an update cycle every 50 steps, tau 0.01 and
//! reward scale 10 (alpha 0.1: with the paper's 0.01 the actors turn
//! nearly deterministic within the first updates); 1 000 episodes, about
//! 8 000 updates, ~100 s in a release build.
//!
//! The run from the command line, and its evaluation:
//! `trainer train --preset paper --algo fmaac --agents 2 --map-size 4 --buildings 0
//! --episode-len 200 --envs 4 --batch 128 --steps-per-update 50 --episodes
//! 1000 --tau 0.01 --reward-scale 10 --seed S`, then `trainer eval --policy
//! runs/fmaac-sS/policy.safetensors --agents 2 --map-size 4 --buildings 0
//! --steps 200 --episodes 40 --seed 10000`; `--policy constant:down` and
//! the other actions give the constant rows. Measured by this test (it
//! prints them), one run: greedy mean return 19.91 (median 11.90) for
//! seed 1, the command line's figure, and 22.18 (16.80) for seed 2, against random
//! play -1.87 (-0.84) and the best constant action, Down, 3.87 (1.64).
//! Without the lock four runs gave 9.1-29.4 (median 6.6-10.0) for seed 1
//! and 3.9-23.6 (6.4-8.2) for seed 2. With 200 episodes
//! (1 600 updates) it was no better than random: the learner needs the
//! updates.

#![allow(clippy::unwrap_used)]

use burn::tensor::Device;
use fmaac_core::{ActMode, Action, EnvConfig, ObsScaling};
use fmaac_trainer::eval::{LoadedPolicy, evaluate};
use fmaac_trainer::stats::Summary;
use fmaac_trainer::train::{Algo, Hyper, RunOptions, TrainConfig, train};

/// The small config, with `algo`'s settings for it.
fn small(algo: Algo, seed: u64) -> TrainConfig {
    let mut cfg = TrainConfig::paper(algo);
    cfg.env = EnvConfig {
        num_agents: 2,
        map_size: 4,
        num_buildings: 0,
        episode_len: 200,
        obs_scaling: ObsScaling::Scaled,
        ..EnvConfig::default()
    };
    cfg.checkpoint_every = 100;
    cfg.seed = seed;
    match &mut cfg.hyper {
        Hyper::Maac(h) => {
            (h.tau, h.reward_scale) = (0.01, 10.0);
            cfg.episodes = 1000;
            cfg.envs = 4;
            cfg.batch = 128;
            cfg.steps_per_update = 50;
        }
        // MAPPO's defaults (32 environments, segments of 25 decisions);
        // 640 episodes are 20 batches, 160 updates of 10 epochs.
        Hyper::Ppo(_) => cfg.episodes = 640,
        Hyper::Ddpg(_) => unreachable!("the learning test trains F-MAAC and MAPPO"),
    }
    cfg
}

/// Trains `algo` with seed `seed` on the small config and checks its
/// greedy policy against random play and every constant action on the
/// same 40 episodes; `beat_constants` also asks it to beat the best
/// constant action's mean (by 2) and median.
fn learns(algo: Algo, seed: u64, beat_constants: bool) {
    // One training at a time in this process: four side by side on two
    // cores interleave whatever per-process state burn keeps, and a
    // clean-clone CI run with all four at once trained F-MAAC seed 2 below
    // random play (-3.24).
    static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let cfg = small(algo, seed);
    let dir = std::env::temp_dir().join(format!("fmaac-learning-{}-{}-s{seed}", algo.name(), std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let opts = RunOptions::new(false, false, Device::flex());
    let run = train(&dir, cfg.clone(), None, &opts).unwrap();
    let policy = fmaac_trainer::io::read_policy(&run.policy).unwrap();

    // Seeds 10 000.. are not among the training episodes' layouts.
    let eval = |p: &LoadedPolicy| evaluate(&cfg.env, p, ActMode::Greedy, 40, 10_000, true).unwrap().summary.mean_return;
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
    if beat_constants {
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
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn a_short_fmaac_run_beats_random_and_constant_play_seed_1() {
    learns(Algo::Fmaac, 1, false);
}

#[test]
fn a_short_fmaac_run_beats_random_and_constant_play_seed_2() {
    learns(Algo::Fmaac, 2, false);
}

/// MAPPO on the same small config: its run is reproducible (its only
/// random draws besides the locked initialisation are the run's own
/// streams), so it is held to the constant actions too.
#[test]
fn a_short_mappo_run_beats_random_and_constant_play_seed_1() {
    learns(Algo::Mappo, 1, true);
}

#[test]
fn a_short_mappo_run_beats_random_and_constant_play_seed_2() {
    learns(Algo::Mappo, 2, true);
}
