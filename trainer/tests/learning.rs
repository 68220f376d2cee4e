//! The learning test the trainer issue asks for: a short F-MAAC run on a
//! small config makes the greedy policy beat the random one, on evaluation
//! seeds it never trained on. Deterministic by seed.
//!
//! Small config: 2 UAVs, a 4 x 4 map without buildings, 200-step episodes,
//! 4 environments, batch 128, an update cycle every 50 steps, tau 0.01 and
//! reward scale 10 (alpha 0.1: with the paper's 0.01 the actors turn
//! nearly deterministic within the first updates); 1 000 episodes, about
//! 8 000 updates, ~100 s in a release build.
//!
//! The same run from the command line, and its evaluation:
//! `trainer train --algo fmaac --agents 2 --map-size 4 --buildings 0
//! --episode-len 200 --envs 4 --batch 128 --steps-per-update 50 --episodes
//! 1000 --tau 0.01 --reward-scale 10 --seed S`, then `trainer eval --policy
//! runs/fmaac-sS/policy.safetensors --agents 2 --map-size 4 --buildings 0
//! --steps 200 --episodes 40 --seed 10000`. Greedy mean return for seeds
//! 1..5: 14.97, 5.97, 8.73, 18.35, 15.82 (random play: -1.87; medians
//! 8.9, 9.5, 4.0, 6.5, 11.5 against -0.84). With 200 episodes (1 600 updates)
//! it was no better than random: the learner needs the updates.

use burn::tensor::Device;
use fmaac_core::{ActMode, EnvConfig, ObsScaling};
use fmaac_trainer::eval::{LoadedPolicy, evaluate};
use fmaac_trainer::train::{Algo, Hyper, RunOptions, TrainConfig, train};

#[test]
fn a_short_fmaac_run_beats_random_play() {
    let mut cfg = TrainConfig::paper(Algo::Fmaac);
    cfg.env = EnvConfig {
        num_agents: 2,
        map_size: 4,
        num_buildings: 0,
        episode_len: 200,
        obs_scaling: ObsScaling::Scaled,
        ..EnvConfig::default()
    };
    cfg.episodes = 1000;
    cfg.envs = 4;
    cfg.batch = 128;
    cfg.steps_per_update = 50;
    cfg.checkpoint_every = 100;
    let Hyper::Maac(h) = &mut cfg.hyper else { unreachable!("F-MAAC has MAAC hyperparameters") };
    (h.tau, h.reward_scale) = (0.01, 10.0);
    let dir = std::env::temp_dir().join(format!("fmaac-learning-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let opts = RunOptions::new(false, false, Device::flex());
    let run = train(&dir, cfg.clone(), None, &opts).unwrap();
    let policy = fmaac_trainer::io::read_policy(&run.policy).unwrap();

    // Seeds 10 000.. are not among the training episodes' layouts.
    let eval = |p: &LoadedPolicy| evaluate(&cfg.env, p, ActMode::Greedy, 40, 10_000, true).unwrap().summary;
    let trained = eval(&LoadedPolicy::Neural("trained".into(), Box::new(policy)));
    let random = eval(&LoadedPolicy::Random);
    eprintln!(
        "mean return: trained {:.2} (median {:.2}), random {:.2} (median {:.2})",
        trained.mean_return.mean, trained.mean_return.median, random.mean_return.mean, random.mean_return.median
    );
    assert!(
        trained.mean_return.mean > random.mean_return.mean + 2.0,
        "trained {:.2} vs random {:.2}",
        trained.mean_return.mean,
        random.mean_return.mean
    );
    assert!(trained.mean_return.median > random.mean_return.median);
    std::fs::remove_dir_all(dir).ok();
}
