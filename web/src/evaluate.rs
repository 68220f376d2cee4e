//! Whole evaluation episodes without drawing: what the Train panel reports
//! for the policy it is training, and what `trainer eval` reports natively
//! for the same policy, config and seeds (both play
//! [`fmaac_core::policy::play_episode`]). Exported to JS in the Train
//! panel's module only (the `train` feature), so the page's own module
//! does not grow.

use fmaac_core::policy_file::PolicyFile;
use fmaac_core::sensors::Scale;
use fmaac_core::{
    ActMode, Action, ConstantPolicy, Env, EpisodeResult, HeuristicPolicy, NeuralPolicy, Policy, RandomPolicy,
};
use wasm_bindgen::prelude::*;

use crate::{PlaygroundError, js_error, parse_config, refuse};

/// Plays `policy` on `episodes` episodes of `config_json` from seed `seed`
/// (episode i from seed + i), greedily, under the paper's rules, as
/// `trainer eval --seed SEED --episodes EPISODES` does. `policy` is
/// `random`, `planner`, `constant:ACTION` (`constant:down`) or `file`,
/// which plays the policy file `bytes` at its own decision period. Returns
/// a JSON array of one [`EpisodeResult`] per episode, as `trainer eval
/// --json` lists them under `per_episode`.
#[cfg_attr(feature = "train", wasm_bindgen)]
pub fn evaluate(
    config_json: &str,
    policy: &str,
    bytes: Option<Vec<u8>>,
    episodes: u32,
    seed: u32,
) -> Result<String, JsError> {
    let results = try_evaluate(config_json, policy, bytes.as_deref(), episodes, seed as u64).map_err(js_error)?;
    serde_json::to_string(&results).map_err(|e| JsError::new(&e.to_string()))
}

/// The actions' names in index order, as `constant:NAME` takes them.
#[cfg_attr(feature = "train", wasm_bindgen)]
pub fn action_names() -> Vec<String> {
    Action::ALL.iter().map(|a| a.name().to_string()).collect()
}

/// [`evaluate`]'s work, in Rust's terms.
pub fn try_evaluate(
    config_json: &str,
    policy: &str,
    bytes: Option<&[u8]>,
    episodes: u32,
    seed: u64,
) -> Result<Vec<EpisodeResult>, PlaygroundError> {
    let cfg = parse_config(config_json)?.paper_rules();
    let (cfg, actors, period) = match policy {
        "file" => {
            let bytes = bytes.ok_or_else(|| refuse("policy \"file\" needs the file's bytes"))?;
            let file = PolicyFile::from_bytes(bytes).map_err(refuse)?;
            let cfg = file.adapt_env(cfg);
            cfg.validate().map_err(refuse)?;
            file.check_env(&cfg).map_err(refuse)?;
            let period = file.meta.decision_period;
            (cfg, Some(file.actors), period)
        }
        _ => (cfg, None, 1),
    };
    let mut env = Env::new(cfg.clone()).map_err(refuse)?;
    let mut results = Vec::with_capacity(episodes as usize);
    for i in 0..episodes as u64 {
        let mut p: Box<dyn Policy> = match (policy, &actors) {
            (_, Some(actors)) => Box::new(NeuralPolicy::new(actors.clone())),
            ("random", _) => Box::new(RandomPolicy),
            ("planner", _) => Box::new(HeuristicPolicy::new(Scale::for_config(&cfg))),
            (name, _) => match name.strip_prefix("constant:").and_then(Action::from_name) {
                Some(a) => Box::new(ConstantPolicy(a)),
                None => {
                    return Err(refuse(format!(
                        "unknown policy {name:?}: use random, planner, constant:ACTION (constant:down) or file"
                    )));
                }
            },
        };
        let s = seed.wrapping_add(i);
        fmaac_core::policy::play_episode(&mut env, p.as_mut(), ActMode::Greedy, s, period).map_err(refuse)?;
        results.push(EpisodeResult::of(s, env.metrics()));
    }
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::GOLDEN_FUSION;

    const SMALL: &str = r#"{"num_agents": 2, "map_size": 4, "num_buildings": 0, "episode_len": 200}"#;

    #[test]
    fn episodes_play_from_consecutive_seeds_and_repeat() {
        let a = try_evaluate(SMALL, "planner", None, 3, 7).unwrap();
        assert_eq!(a.iter().map(|r| r.seed).collect::<Vec<_>>(), [7, 8, 9]);
        assert_eq!(a, try_evaluate(SMALL, "planner", None, 3, 7).unwrap());
        // Episode 8 alone is the second of the three.
        assert_eq!(a[1], try_evaluate(SMALL, "planner", None, 1, 8).unwrap()[0]);
    }

    #[test]
    fn a_file_and_the_baselines_play() {
        let f = try_evaluate(SMALL, "file", Some(GOLDEN_FUSION), 2, 0).unwrap();
        assert_eq!(f.len(), 2);
        let down = try_evaluate(SMALL, "constant:down", None, 2, 0).unwrap();
        assert_eq!(down.len(), 2);
        assert_eq!(try_evaluate(SMALL, "random", None, 0, 0).unwrap(), []);
    }

    #[test]
    fn bad_requests_are_refused_with_the_reason() {
        let e = try_evaluate(SMALL, "constant:sideways", None, 1, 0).unwrap_err();
        assert!(e.0.contains("unknown policy"), "{e}");
        let e = try_evaluate(SMALL, "file", None, 1, 0).unwrap_err();
        assert!(e.0.contains("bytes"), "{e}");
        assert!(try_evaluate(SMALL, "file", Some(b"not a policy"), 1, 0).is_err());
        assert!(try_evaluate(r#"{"num_agents": 0}"#, "planner", None, 1, 0).is_err());
    }
}
