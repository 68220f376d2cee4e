//! Training in the page (the `train` feature): the learners of
//! `fmaac-learn`, the same code `trainer train` runs, on burn's portable
//! CPU backend (flex) in wasm32. The playground's Train panel runs a
//! [`Trainer`] in a Web Worker (www/train-worker.js), one batch of
//! episodes per call, so the page keeps drawing and a Pause takes effect
//! between batches.
//!
//! A run's settings are those of `trainer train`: the bundled `default`
//! config, the learner, then `KEY=VALUE` lines in the order given (`seed=2`,
//! `env.num_agents=2`, `mappo.lr=0.0005`), so a page's run is the command
//! `trainer train --algo A --set K=V ...`. It is built without the
//! module the page loads on start (`scripts/build-web` writes it to
//! www/pkg/fmaac_train.js), so the page costs no more until the panel opens.

use burn::tensor::Device;
use fmaac_learn::{Algo, Run, TrainConfig, config_file};
use wasm_bindgen::prelude::*;

use crate::{PlaygroundError, js_error, refuse};

/// A training run in the page.
#[wasm_bindgen]
pub struct Trainer {
    run: Run,
}

#[wasm_bindgen]
impl Trainer {
    /// Starts a run of `algo` (`mappo`, `fmaac`, `maac`, ...) from the
    /// bundled `default` config with `settings` over it: one `KEY=VALUE`
    /// per line, as `trainer train --set` takes them. Bad settings throw
    /// with the key and the reason.
    #[wasm_bindgen(constructor)]
    pub fn new(algo: &str, settings: &str) -> Result<Trainer, JsError> {
        console_error_panic_hook::set_once();
        Self::try_new(algo, settings).map_err(js_error)
    }

    /// The run's resolved config as a config file: saved as `run.toml`,
    /// `trainer train --config run.toml` trains the same run natively.
    pub fn config_toml(&self) -> Result<String, JsError> {
        config_file::to_toml(self.run.config()).map_err(|e| JsError::new(&format!("{e:#}")))
    }

    /// The run's environment (its `EnvConfig` as JSON), for playing and
    /// evaluating its policy.
    pub fn env_json(&self) -> String {
        serde_json::to_string(&self.run.config().env).unwrap_or_default()
    }

    /// Plays the next batch of episodes (the config's `envs`) with their
    /// updates; returns one JSON object per episode, as a line of a run's
    /// `metrics.jsonl` (episode, score, big, collisions,
    /// mean_episode_reward, updates, ...). An empty array once finished.
    pub fn play_batch(&mut self) -> Result<String, JsError> {
        let batch = self.run.play_batch().map_err(|e| JsError::new(&format!("{e:#}")))?;
        serde_json::to_string(&batch.records).map_err(|e| JsError::new(&e.to_string()))
    }

    /// Whether the run has played its episodes.
    pub fn is_finished(&self) -> bool {
        self.run.is_finished()
    }

    /// Episodes played so far.
    pub fn episodes(&self) -> u64 {
        self.run.progress().episodes
    }

    /// The run's episode budget.
    pub fn total_episodes(&self) -> u64 {
        self.run.config().episodes
    }

    /// The current actors as a policy file: the bytes `trainer eval
    /// --policy`, `fmaac.Policy.load` and the page's file loader read.
    pub fn policy_file(&self) -> Result<Vec<u8>, JsError> {
        let file = self.run.policy_file().map_err(|e| JsError::new(&format!("{e:#}")))?;
        file.to_bytes().map_err(|e| JsError::new(&e.to_string()))
    }
}

impl Trainer {
    /// [`Trainer::new`]'s work, in Rust's terms.
    pub fn try_new(algo: &str, settings: &str) -> Result<Trainer, PlaygroundError> {
        let cfg = settings_config(algo, settings)?;
        let run = Run::new(cfg, None, &Device::flex()).map_err(|e| refuse(format!("{e:#}")))?;
        Ok(Trainer { run })
    }
}

/// The learner's own settings in the default config, one `KEY = VALUE`
/// line each (`mappo.lr_actor = 0.0003`): the Train panel shows them to
/// edit. Settings that are tables (the actor's layout) are left out.
#[wasm_bindgen]
pub fn learner_settings(algo: &str) -> Result<String, JsError> {
    let cfg = settings_config(algo, "").map_err(js_error)?;
    let text = config_file::to_toml(&cfg).map_err(|e| JsError::new(&format!("{e:#}")))?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| JsError::new(&e.to_string()))?;
    let name = cfg.algo.name();
    let Some(toml::Value::Table(own)) = table.get(name) else { return Ok(String::new()) };
    let lines: Vec<String> =
        own.iter().filter(|(_, v)| !v.is_table() && !v.is_array()).map(|(k, v)| format!("{name}.{k} = {v}")).collect();
    Ok(lines.join("\n"))
}

/// The config of a page's run: `default` with `algo` and `settings`.
pub fn settings_config(algo: &str, settings: &str) -> Result<TrainConfig, PlaygroundError> {
    let algo = Algo::from_name(algo).map_err(|e| refuse(format!("{e:#}")))?;
    let set: Vec<String> =
        settings.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).map(String::from).collect();
    let text = config_file::bundled_text("default").ok_or_else(|| refuse("the default config is not bundled"))?;
    config_file::resolve_text(Some(algo), "the page's settings", text, &set).map_err(|e| refuse(format!("{e:#}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "env.num_agents = 2\nenv.map_size=4\n\n# a comment\nenv.num_buildings=0\nenv.episode_len=40\n\
                         episodes=4\nenvs=2\nseed=3";

    #[test]
    fn settings_lay_over_the_default_config() {
        let cfg = settings_config("mappo", SMALL).unwrap();
        assert_eq!((cfg.env.num_agents, cfg.env.map_size, cfg.episodes, cfg.envs, cfg.seed), (2, 4, 4, 2, 3));
        // What the settings leave alone is the default protocol's.
        assert_eq!(cfg.decision_period, config_file::bundled("default", Algo::Mappo).decision_period);
        assert_eq!(cfg.algo, Algo::Mappo);
    }

    #[test]
    fn bad_settings_say_which_and_why() {
        let e = settings_config("ppo", "").unwrap_err();
        assert!(e.0.contains("ppo"), "{e}");
        let e = settings_config("mappo", "env.num_agents=0").unwrap_err();
        assert!(e.0.contains("num_agents") || e.0.contains("agent"), "{e}");
        let e = settings_config("mappo", "no_such_key=1").unwrap_err();
        assert!(e.0.contains("no_such_key"), "{e}");
        let e = settings_config("mappo", "episodes").unwrap_err();
        assert!(e.0.contains("KEY=VALUE"), "{e}");
    }

    #[test]
    fn the_learners_own_settings_are_listed_and_read_back() {
        let lines = learner_settings("mappo").unwrap();
        assert!(lines.lines().any(|l| l.starts_with("mappo.lr_actor = ")), "{lines}");
        // Each line is a setting the page's runs take, with the same value.
        assert_eq!(settings_config("mappo", &lines).unwrap(), settings_config("mappo", "").unwrap());
    }

    #[test]
    fn a_run_plays_its_batches_and_gives_a_policy_file() {
        let mut t = Trainer::try_new("mappo", SMALL).unwrap();
        let mut episodes = 0;
        while !t.is_finished() {
            episodes += t.run.play_batch().unwrap().records.len();
        }
        assert_eq!((episodes, t.episodes(), t.total_episodes()), (4, 4, 4));
        let file = t.run.policy_file().unwrap();
        assert_eq!(file.meta.episodes, 4);
        // The page's file plays in the page's evaluation.
        let bytes = file.to_bytes().unwrap();
        let r = crate::evaluate::try_evaluate(&t.env_json(), "file", Some(&bytes), 2, 10_000).unwrap();
        assert_eq!(r.len(), 2);
    }
}
