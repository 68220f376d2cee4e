//! The scripted planner solves the task: a regression guard on its Score.

#![allow(clippy::unwrap_used)]

use fmaac_core::sensors::Scale;
use fmaac_core::{ActMode, Env, EnvConfig, EnvRng, HeuristicPolicy, Policy, RandomPolicy};

fn score(cfg: &EnvConfig, policy: &mut dyn Policy, seed: u64) -> (f32, u32) {
    let mut env = Env::new(cfg.clone()).unwrap();
    env.reset(seed);
    fmaac_core::policy::play(&mut env, policy, ActMode::Greedy, &mut EnvRng::new(seed), cfg.episode_len, 1).unwrap();
    (env.metrics().score(), env.metrics().big_delivered)
}

#[test]
fn the_planner_delivers_both_kinds_and_beats_random_by_far() {
    let cfg = EnvConfig { episode_len: 1500, ..EnvConfig::default() };
    let mut planner = HeuristicPolicy::new(Scale::for_config(&cfg));
    let runs: Vec<_> = (0..3).map(|seed| score(&cfg, &mut planner, 100 + seed)).collect();
    let mean = runs.iter().map(|r| r.0).sum::<f32>() / 3.0;
    // Measured 25.5-30 per 1500 steps (about 62 per 3000); a real regression
    // falls well below this floor.
    eprintln!("planner over 1500 steps: {runs:?}");
    assert!(mean >= 22.0, "mean Score {mean} over 1500 steps: {runs:?}");
    assert!(runs.iter().all(|r| r.1 >= 2), "big cargo delivered in every episode: {runs:?}");
    let random = score(&cfg, &mut RandomPolicy, 100).0;
    assert!(random < 1.0, "random scored {random}");
}

#[test]
fn the_planner_delivers_on_odd_configs_and_scalings() {
    for (agents, map, buildings, scaled) in [(1, 5, 2, false), (2, 13, 3, true), (8, 13, 6, false), (32, 20, 10, true)]
    {
        let cfg = EnvConfig {
            num_agents: agents,
            map_size: map,
            num_buildings: buildings,
            episode_len: 400,
            obs_scaling: if scaled { fmaac_core::ObsScaling::Scaled } else { fmaac_core::ObsScaling::Raw },
            ..EnvConfig::default()
        };
        let mut planner = HeuristicPolicy::new(Scale::for_config(&cfg));
        let (score, _) = score(&cfg, &mut planner, 1);
        // It still delivers in each: raw or scaled views, 1 to 32 UAVs.
        assert!(score >= 1.0, "{agents} UAVs, map {map}, {buildings} buildings, scaled {scaled}: Score {score}");
    }
}

/// Observations shorter (or longer) than whole rows of the layout are an
/// error, where the planner once left the actions as they were.
#[test]
fn the_planner_refuses_observations_that_are_not_whole_rows() {
    use fmaac_core::{ActError, Action};
    let cfg = EnvConfig::default();
    let mut env = Env::new(cfg.clone()).unwrap();
    env.reset(1);
    let layout = *env.layout();
    let obs = env.observations();
    let mut planner = HeuristicPolicy::new(Scale::for_config(&cfg));
    let mut probs = vec![0.0; 5 * Action::COUNT];
    let mut actions = [Action::Up; 5];
    for cut in [1, layout.len() - 1, layout.len() + 1] {
        let short = &obs[..obs.len() - cut];
        let got = planner.act(short, &layout, ActMode::Greedy, &mut EnvRng::new(1), &mut probs, &mut actions);
        assert!(matches!(got, Err(ActError::Batch { .. })), "{cut}: {got:?}");
        assert_eq!(actions, [Action::Up; 5], "no action changed");
    }
    planner.act(obs, &layout, ActMode::Greedy, &mut EnvRng::new(1), &mut probs, &mut actions).unwrap();
}
