//! The policies the playground bundles (`www/policies`): every entry of
//! the index is a readable policy file, exactly one is the default and it
//! is F-MAAC's, each one was trained with 5 UAVs, delivers cargo on the
//! default environment where random play delivers none, and carries big
//! cargo in pairs.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use fmaac_core::{ActMode, EnvConfig, NeuralPolicy, RandomPolicy};
use fmaac_trainer::{eval, io};

#[derive(serde::Deserialize)]
struct Entry {
    label: String,
    file: String,
    #[serde(default)]
    default: bool,
}

/// Score of two 1000-step greedy episodes of the default environment, the
/// policy deciding every `period` steps.
fn score(cfg: &EnvConfig, policy: &mut dyn fmaac_core::Policy, period: u32) -> f64 {
    (0..2).map(|s| eval::run_episode(cfg, policy, ActMode::Greedy, 500 + s, period).unwrap().score).sum()
}

#[test]
fn bundled_policies_load_and_deliver() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../www/policies");
    let index: Vec<Entry> = serde_json::from_str(&std::fs::read_to_string(dir.join("index.json")).unwrap()).unwrap();
    assert!(!index.is_empty(), "nothing bundled");
    let defaults: Vec<&Entry> = index.iter().filter(|e| e.default).collect();
    assert_eq!(defaults.len(), 1, "exactly one default");
    let cfg = EnvConfig { episode_len: 1000, ..EnvConfig::default() };
    assert_eq!(score(&cfg, &mut RandomPolicy, 1), 0.0);
    for e in &index {
        let file = io::read_policy(&dir.join(&e.file)).unwrap();
        if e.default {
            assert_eq!(file.meta.algorithm, "fmaac", "{}", e.label);
        }
        assert_eq!(file.meta.env.num_agents, 5, "{} was trained with 5 UAVs", e.label);
        let period = file.meta.decision_period;
        let cfg = file.adapt_env(cfg.clone());
        let s = score(&cfg, &mut NeuralPolicy::new(file.actors.clone()), period);
        // The bundled files score 44.5 (F-MAAC) and 40.5 (MAAC) on these two
        // episodes, the planner 37.5: below the planner is a regression.
        assert!(s >= 36.0, "{} scored {s} in two episodes", e.label);
        // Big cargo needs two UAVs together: at least one in the first
        // five episodes of the paper's protocol (3000 steps, seeds 0-4).
        let long = EnvConfig { episode_len: 3000, ..cfg };
        let mut policy = NeuralPolicy::new(file.actors);
        let big: u32 =
            (0..5).map(|s| eval::run_episode(&long, &mut policy, ActMode::Greedy, s, period).unwrap().big).sum();
        assert!(big >= 1, "{} carried no big cargo in five 3000-step episodes", e.label);
    }
}
