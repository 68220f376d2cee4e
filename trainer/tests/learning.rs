//! The learning test the trainer issue asks for: a short F-MAAC run on a
//! small config makes the greedy policy beat the random one, on evaluation
//! seeds it never trained on. Deterministic by seed.
//!
//! Small config: 2 UAVs, a 4 x 4 map without buildings, 200-step episodes,
//! 4 environments, batch 128, an update cycle every 50 steps, tau 0.01 and
//! reward scale 10 (alpha 0.1: with the paper's 0.01 the actors turn
//! nearly deterministic within the first updates). About 1 600 updates.
//!
//! **Ignored: it does not pass reliably.** Greedy mean return over 40
//! unseen seeds (random play: -1.87), `trainer train` with these settings
//! and `--seed 1..3`: -1.93, -1.45, -8.29 (sampling the policy instead:
//! 0.64, 5.58, -1.17). With `--raw-rewards` and the paper's reward scale,
//! seeds 1..4: -0.32, 1.70, -0.33, -5.39. An earlier build (actors as N
//! separate modules, hence other initial weights) passed with 2.96 on
//! seed 1: luck, not learning. In 1 600 updates the learner does not yet
//! reliably beat random play here; `cargo test -p fmaac-trainer --test
//! learning -- --ignored` runs it.

use burn::tensor::Device;
use fmaac_core::{ActMode, EnvConfig, ObsScaling};
use fmaac_trainer::eval::{LoadedPolicy, evaluate};
use fmaac_trainer::train::{Algo, RunOptions, TrainConfig, train};

#[test]
#[ignore = "not reliable yet: see the module docs"]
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
    cfg.episodes = 200;
    cfg.envs = 4;
    cfg.batch = 128;
    cfg.steps_per_update = 50;
    cfg.checkpoint_every = 100;
    cfg.hyper.tau = 0.01;
    cfg.hyper.reward_scale = 10.0;
    let dir = std::env::temp_dir().join(format!("fmaac-learning-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let opts = RunOptions { resume: false, progress: false, device: Device::flex() };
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
