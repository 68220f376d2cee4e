//! Config files: a run's settings as TOML, in layers.
//!
//! `trainer train` starts from the paper's settings for its learner
//! ([`TrainConfig::paper`]), lays a config file over them (a bundled one,
//! `configs/default.toml` unless told otherwise, or any file), then each
//! `--set key=value` in order. A file is a partial config: run settings at
//! the top, the scene in `[env]`, and each learner's hyperparameters in a
//! table of its name (`[fmaac]`, `[mappo]`, ...), which may also override
//! a run setting for that learner alone (MAPPO's environments). Tables of
//! other learners are left alone, so one file serves every learner.
//!
//! The resolved config a run writes ([`to_toml`], `RUN/config.toml`) is a
//! config file of its one learner: `--config RUN/config.toml` trains the
//! same run again. Every error names the key and the layer (the file or
//! the `--set`) it came from.

use anyhow::{Context, Result, anyhow, bail};
use toml::{Table, Value};

use crate::config::{Algo, Hyper, TrainConfig};

/// The config files that ship with the trainer (configs/): a name stands
/// for its file.
pub const BUNDLED: [(&str, &str); 2] =
    [("default", include_str!("../../configs/default.toml")), ("paper", include_str!("../../configs/paper.toml"))];

/// Every learner, for the tables a file may hold.
const LEARNERS: [Algo; 6] = Algo::ALL;

/// The run settings of [`TrainConfig`]: the keys a learner's table may
/// override beside its hyperparameters (the two sets share no name).
const RUN_KEYS: [&str; 17] = [
    "episodes",
    "envs",
    "steps_per_update",
    "updates_per_cycle",
    "batch",
    "buffer",
    "normalise_rewards",
    "seed",
    "checkpoint_every",
    "keep_checkpoints_every",
    "decision_period",
    "n_step",
    "team_reward",
    "collision_penalty",
    "collision_penalty_from",
    "collision_penalty_ramp",
    "big_bonus",
];

/// Settings that earlier versions had and this one dropped, each measured
/// and found not to help (docs/results, "What did not work"), with what
/// became of it. Commit 599e379 is the last with all of them.
pub const REMOVED: [(&str, &str); 6] = [
    ("init_actors", "warm starts from imitated actors did not help (removed with `trainer imitate`)"),
    ("guide_envs", "planner-guided exploration did not help"),
    ("guide_episodes", "planner-guided exploration did not help"),
    ("actor_warmup", "holding warm-started actors did not help"),
    ("train_max_small", "fewer small cargo in training did not help"),
    ("hyper", "a config file holds hyperparameters in a table named after the learner, e.g. [fmaac]"),
];

/// Where a layer came from, for its errors.
#[derive(Clone, Debug)]
enum Origin {
    File(String),
    Set(String),
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::File(name) => write!(f, "config file {name}"),
            Self::Set(arg) => write!(f, "--set {arg}"),
        }
    }
}

/// The text of a bundled config (`default`, `paper`), if `name` is one.
pub fn bundled_text(name: &str) -> Option<&'static str> {
    BUNDLED.iter().find(|(n, _)| *n == name).map(|(_, text)| *text)
}

/// The learner a config names with `algo = "..."`, if it does.
fn algo_of(file: &Table, origin: &Origin) -> Result<Option<Algo>> {
    match file.get("algo") {
        None => Ok(None),
        Some(v) => {
            let name = v.as_str().ok_or_else(|| anyhow!("{origin}: `algo` must be a learner's name, got {v}"))?;
            let algo = LEARNERS.iter().copied().find(|a| a.name() == name).ok_or_else(|| {
                let names: Vec<&str> = LEARNERS.iter().map(|a| a.name()).collect();
                anyhow!("{origin}: `algo = {name:?}` is not a learner ({})", names.join(", "))
            })?;
            Ok(Some(algo))
        }
    }
}

/// The config of a run: the paper's settings for the learner, the
/// config file `text` over them, then each `KEY=VALUE` of `set`; `name`
/// names the file in errors. The learner is `algo`, else the file's
/// `algo`, else F-MAAC.
pub fn resolve_text(algo: Option<Algo>, name: &str, text: &str, set: &[String]) -> Result<TrainConfig> {
    let origin = Origin::File(name.to_string());
    let file: Table = toml::from_str(text).map_err(|e| anyhow!("{origin} is not valid TOML: {e}"))?;
    let algo = match algo {
        Some(a) => a,
        None => algo_of(&file, &origin)?.unwrap_or(Algo::Fmaac),
    };
    let mut table = to_table(&TrainConfig::paper(algo))?;
    lay(&mut table, file, algo, &origin)?;
    let mut cfg = from_table(&table, algo, &origin)?;
    for arg in set {
        let origin = Origin::Set(arg.clone());
        lay(&mut table, parse_set(arg, algo)?, algo, &origin)?;
        cfg = from_table(&table, algo, &origin)?;
    }
    cfg.validate().with_context(|| format!("the config from {name} cannot train"))?;
    Ok(cfg)
}

/// The text of a config: a bundled name (`default`, `paper`) or a path
/// (`trainer train --config`, `fmaac.train(config=..)`),
/// with the name its errors give it. A value with a `/` or a `.toml`
/// ending is always a path.
#[cfg(feature = "folder")]
pub fn read(config: &str) -> Result<(String, String)> {
    use std::path::Path;
    let is_path = config.contains('/') || config.contains('\\') || config.ends_with(".toml");
    if !is_path && let Some(text) = bundled_text(config) {
        return Ok((format!("{config} (configs/{config}.toml)"), text.to_string()));
    }
    if !is_path && !Path::new(config).exists() {
        let names: Vec<&str> = BUNDLED.iter().map(|(n, _)| *n).collect();
        bail!("config {config:?} is neither a bundled config ({}) nor a file", names.join(", "));
    }
    let text = std::fs::read_to_string(config).with_context(|| format!("cannot read config file {config}"))?;
    Ok((config.to_string(), text))
}

/// The config of a run: the paper's settings for the learner, the config
/// (`read`'s name or path) over them, then each `KEY=VALUE` of `set`. The
/// learner is `algo`, else the config's `algo`, else F-MAAC.
#[cfg(feature = "folder")]
pub fn resolve(algo: Option<Algo>, config: &str, set: &[String]) -> Result<TrainConfig> {
    let (name, text) = read(config)?;
    resolve_text(algo, &name, &text, set)
}

/// The config of `algo` in a bundled file, which the tests keep valid.
pub fn bundled(name: &str, algo: Algo) -> TrainConfig {
    let text = bundled_text(name).expect("a bundled config's name");
    resolve_text(Some(algo), name, text, &[]).expect("the bundled configs are valid for every learner")
}

/// A config as a config file: run settings, `[env]` and the learner's
/// table, with a header that says how to use it again.
pub fn to_toml(cfg: &TrainConfig) -> Result<String> {
    let body = toml::to_string(&to_table(cfg)?).context("cannot write the config as TOML")?;
    Ok(format!(
        "# The resolved config of a `trainer train` run: `trainer train --config <this file>`\n\
         # trains the same run again (a new --out, or --set seed=N for another seed).\n\n{body}"
    ))
}

/// A config as a table, its hyperparameters under the learner's name.
fn to_table(cfg: &TrainConfig) -> Result<Table> {
    let Value::Table(mut t) = Value::try_from(cfg).context("cannot express the config in TOML")? else {
        bail!("a config is a table");
    };
    let hyper = t.remove("hyper").ok_or_else(|| anyhow!("a config has hyperparameters"))?;
    t.insert(cfg.algo.name().to_string(), hyper);
    Ok(t)
}

/// The config a table describes, or the error of `origin`'s layer.
fn from_table(table: &Table, algo: Algo, origin: &Origin) -> Result<TrainConfig> {
    let mut t = table.clone();
    let hyper_table = Value::Table(match t.remove(algo.name()) {
        Some(Value::Table(h)) => h,
        _ => Table::new(),
    });
    let hyper = match algo.hyper() {
        Hyper::Maac(_) => Hyper::Maac(deserialize(hyper_table, origin, algo.name())?),
        Hyper::Ddpg(_) => Hyper::Ddpg(deserialize(hyper_table, origin, algo.name())?),
        Hyper::Ppo(_) => Hyper::Ppo(deserialize(hyper_table, origin, algo.name())?),
    };
    t.insert("algo".into(), Value::String(algo.name().into()));
    t.insert("hyper".into(), Value::try_from(&hyper).context("cannot express the hyperparameters in TOML")?);
    let mut cfg: TrainConfig = deserialize(Value::Table(t), origin, "")?;
    cfg.hyper = hyper;
    Ok(cfg)
}

/// Deserialises `value`, naming the key of any error (under `prefix`).
fn deserialize<T: serde::de::DeserializeOwned>(value: Value, origin: &Origin, prefix: &str) -> Result<T> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let key = match (prefix, path.as_str()) {
            (p, ".") => p.to_string(),
            ("", p) => p.to_string(),
            (p, q) => format!("{p}.{q}"),
        };
        let at = if key.is_empty() { String::new() } else { format!(" at `{key}`") };
        anyhow!("{origin}{at}: {}", e.into_inner())
    })
}

/// Lays a layer over the config's table: run settings and `[env]` at the
/// top, the learner's table into its hyperparameters (its run settings
/// to the top), other learners' tables left alone.
fn lay(table: &mut Table, layer: Table, algo: Algo, origin: &Origin) -> Result<()> {
    for (key, value) in layer {
        if let Some((_, why)) = REMOVED.iter().find(|(k, _)| *k == key) {
            bail!("{origin}: `{key}` is no longer a setting: {why}");
        }
        if key == "algo" {
            continue;
        }
        if let (true, Value::Table(env)) = (key == "env", &value)
            && let Some(reason) = fmaac_core::config::removed_field(|k| env.contains_key(k))
        {
            bail!("{origin}: in env: {reason}");
        }
        let Some(learner) = LEARNERS.iter().find(|a| a.name() == key) else {
            merge_key(table, key, value);
            continue;
        };
        if *learner != algo {
            continue;
        }
        let Value::Table(settings) = value else {
            bail!("{origin}: `{key}` must be a table of {key}'s settings");
        };
        for (k, v) in settings {
            if RUN_KEYS.contains(&k.as_str()) {
                merge_key(table, k, v);
            } else if let Some(Value::Table(h)) = table.get_mut(&key) {
                merge_key(h, k, v);
            }
        }
    }
    Ok(())
}

/// Lays `value` at `key`: tables merge key by key (unless they describe
/// different kinds, e.g. another actor architecture), anything else
/// replaces; an empty string removes the key, so an optional setting goes
/// back to none.
fn merge_key(table: &mut Table, key: String, value: Value) {
    if matches!(&value, Value::String(s) if s.is_empty()) {
        table.remove(&key);
        return;
    }
    if let (Some(Value::Table(base)), Value::Table(over)) = (table.get_mut(&key), &value)
        && (over.get("kind").is_none() || base.get("kind") == over.get("kind"))
    {
        for (k, v) in over.clone() {
            merge_key(base, k, v);
        }
        return;
    }
    table.insert(key, value);
}

/// A `--set KEY=VALUE` as a one-key layer: VALUE is a TOML value (a number,
/// `true`, `"text"`, `[1, 2]`, `{ ... }`) or, if it is none, text; an empty
/// VALUE removes the key. A learner's table must be the run's learner's.
fn parse_set(arg: &str, algo: Algo) -> Result<Table> {
    let origin = Origin::Set(arg.to_string());
    let Some((key, raw)) = arg.split_once('=') else {
        bail!("{origin}: expected KEY=VALUE, e.g. --set batch=256 or --set env.num_agents=3");
    };
    let path: Vec<&str> = key.trim().split('.').collect();
    if path.iter().any(|p| p.is_empty() || !p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')) {
        bail!("{origin}: `{key}` is not a key (names of letters, digits and _, joined by dots)");
    }
    if let Some(learner) = LEARNERS.iter().find(|a| a.name() == path[0])
        && *learner != algo
    {
        bail!(
            "{origin}: this run trains {}, not {}; set {}.{} instead",
            algo.name(),
            path[0],
            algo.name(),
            path[1..].join(".")
        );
    }
    let raw = raw.trim();
    let value = match toml::from_str::<Table>(&format!("v = {raw}")) {
        Ok(mut t) if !raw.is_empty() => t.remove("v").unwrap_or(Value::String(raw.into())),
        _ => Value::String(raw.into()),
    };
    let mut layer = value;
    for p in path.iter().rev() {
        let mut t = Table::new();
        t.insert((*p).to_string(), layer);
        layer = Value::Table(t);
    }
    match layer {
        Value::Table(t) => Ok(t),
        _ => unreachable!("a key path of at least one name"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::maac::MaacHyper;

    /// The trainer's resolve, for bundled names.
    fn resolve(algo: Option<Algo>, name: &str, set: &[String]) -> Result<TrainConfig> {
        resolve_text(algo, name, bundled_text(name).expect("a bundled config"), set)
    }

    fn set(args: &[&str]) -> Vec<String> {
        args.iter().map(|s| s.to_string()).collect()
    }

    /// The default config is the protocol docs/results reports: the
    /// paper's settings with these changes, for every learner.
    #[test]
    fn the_default_config_is_the_documented_protocol() {
        for algo in LEARNERS {
            let c = bundled("default", algo);
            let mut want = TrainConfig {
                episodes: 10_000,
                envs: 4,
                steps_per_update: 50,
                batch: 128,
                buffer: 300_000,
                decision_period: 5,
                n_step: 3,
                big_bonus: 20.0,
                collision_penalty: 60.0,
                collision_penalty_from: 3000,
                collision_penalty_ramp: 1500,
                keep_checkpoints_every: 250,
                ..TrainConfig::paper(algo)
            };
            want.env.pair_drives_cube = true;
            match &mut want.hyper {
                Hyper::Maac(h) => (h.tau, h.shared, h.target_entropy) = (0.01, true, Some(1.0)),
                Hyper::Ddpg(h) => h.tau = 0.01,
                Hyper::Ppo(_) => (want.envs, want.n_step) = (crate::config::ON_POLICY_ENVS, 1),
            }
            assert_eq!(c, want, "{}", algo.name());
            assert_eq!(bundled("paper", algo), TrainConfig::paper(algo), "{}", algo.name());
        }
    }

    /// Every file in configs/ is bundled and resolves for every learner.
    #[test]
    fn every_config_in_the_folder_loads_for_every_learner() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok()?.file_name().into_string().ok()?.strip_suffix(".toml").map(String::from))
            .collect();
        names.sort();
        let mut bundled_names: Vec<String> = BUNDLED.iter().map(|(n, _)| n.to_string()).collect();
        bundled_names.sort();
        assert_eq!(names, bundled_names, "configs/ and BUNDLED name the same files");
        for name in &names {
            let path = dir.join(format!("{name}.toml"));
            for algo in LEARNERS {
                let text = std::fs::read_to_string(&path).unwrap();
                let from_file = resolve_text(Some(algo), name, &text, &[]).unwrap();
                assert_eq!(from_file, bundled(name, algo), "{name}: the file and the bundled text agree");
            }
        }
    }

    /// A run's config.toml, read back as a config, is the same config, for
    /// every learner and whatever its settings.
    #[test]
    fn a_written_config_reads_back_as_itself() {
        for algo in LEARNERS {
            let mut c = bundled("default", algo);
            c.seed = 7;
            c.env.num_agents = 3;
            c.env.radar_slots = Some(2);
            let text = to_toml(&c).unwrap();
            assert_eq!(resolve_text(None, "run", &text, &[]).unwrap(), c, "{}:\n{text}", algo.name());
            assert!(
                text.contains(&format!("algo = \"{}\"", algo.name())) && text.contains(&format!("[{}]", algo.name()))
            );
        }
    }

    #[test]
    fn sets_apply_in_order_to_the_runs_learner() {
        let c = resolve(
            Some(Algo::Maac),
            "default",
            &set(&[
                "batch=64",
                "env.num_agents=3",
                "maac.hidden=32",
                "env.obs_scaling=raw",
                "batch=32",
                "maac.target_entropy=",
            ]),
        )
        .unwrap();
        let Hyper::Maac(h) = &c.hyper else { panic!("MAAC's hyperparameters") };
        assert_eq!((c.batch, c.env.num_agents, h.hidden, h.target_entropy), (32, 3, 32, None));
        assert_eq!(c.env.obs_scaling, fmaac_core::ObsScaling::Raw);
        assert_eq!(MaacHyper { hidden: 128, target_entropy: Some(1.0), ..h.clone() }, {
            let Hyper::Maac(d) = bundled("default", Algo::Maac).hyper else { unreachable!() };
            d
        });
        // A learner's table may carry run settings for it alone.
        let c = resolve(Some(Algo::Mappo), "default", &set(&["mappo.envs=8"])).unwrap();
        assert_eq!(c.envs, 8);
    }

    #[test]
    fn bad_input_names_the_key_and_where_it_came_from() {
        let err = |algo, args: &[&str]| format!("{:#}", resolve(algo, "default", &set(args)).unwrap_err());
        let e = err(None, &["batchh=3"]);
        assert!(e.contains("--set batchh=3") && e.contains("batchh"), "{e}");
        let e = err(None, &["batch=many"]);
        assert!(e.contains("--set batch=many") && e.contains("`batch`"), "{e}");
        let e = err(None, &["env.num_agent=3"]);
        assert!(e.contains("num_agent") && e.contains("env"), "{e}");
        let e = err(None, &["fmaac.hiden=3"]);
        assert!(e.contains("--set fmaac.hiden=3") && e.contains("hiden"), "{e}");
        let e = err(Some(Algo::Maac), &["fmaac.hidden=3"]);
        assert!(e.contains("trains maac") && e.contains("maac.hidden"), "{e}");
        let e = err(None, &["batch"]);
        assert!(e.contains("KEY=VALUE"), "{e}");
        let e = err(None, &["batch=0"]);
        assert!(e.contains("batch must be at least 1"), "{e}");
        let e = err(None, &["guide_envs=1"]);
        assert!(e.contains("no longer a setting") && e.contains("planner-guided"), "{e}");
        let e = err(None, &["env.partner_call=true"]);
        assert!(e.contains("--set env.partner_call=true") && e.contains("no longer a setting"), "{e}");
        let e = err(None, &["env.num_agents=0"]);
        assert!(e.contains("num_agents"), "{e}");

        let e = format!("{:#}", resolve_text(None, "my.toml", "batch = [", &[]).unwrap_err());
        assert!(e.contains("config file my.toml") && e.contains("TOML"), "{e}");
        let e = format!("{:#}", resolve_text(None, "my.toml", "algo = \"ppo\"", &[]).unwrap_err());
        assert!(e.contains("my.toml") && e.contains("ppo") && e.contains("mappo"), "{e}");
        let e = format!("{:#}", resolve_text(None, "my.toml", "[fmaac]\nheads = 3", &[]).unwrap_err());
        assert!(e.contains("my.toml") && e.contains("heads"), "{e}");
        let e = format!("{:#}", resolve_text(None, "my.toml", "fmaac = 3", &[]).unwrap_err());
        assert!(e.contains("must be a table"), "{e}");
    }

    /// The learner comes from the command line, else the file, else
    /// F-MAAC; a file's learner table for another learner is left alone.
    #[test]
    fn the_learner_is_the_flags_then_the_files() {
        let text = "algo = \"maddpg\"\n[fmaac]\nhidden = 64\n[maddpg]\nhidden = 32";
        let c = resolve_text(None, "f", text, &[]).unwrap();
        assert_eq!(c.algo, Algo::Maddpg);
        assert!(matches!(&c.hyper, Hyper::Ddpg(h) if h.hidden == 32));
        let c = resolve_text(Some(Algo::Fmaac), "f", text, &[]).unwrap();
        assert!(matches!(&c.hyper, Hyper::Maac(h) if h.hidden == 64));
        assert_eq!(resolve_text(None, "f", "", &[]).unwrap(), TrainConfig::paper(Algo::Fmaac));
    }
}

#[cfg(all(test, feature = "folder"))]
mod file_tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn names_and_paths_resolve_and_bad_ones_say_why() {
        assert_eq!(resolve(Some(Algo::Maac), "default", &[]).unwrap(), bundled("default", Algo::Maac));
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/default.toml");
        assert_eq!(resolve(Some(Algo::Maac), path.to_str().unwrap(), &[]).unwrap(), bundled("default", Algo::Maac));
        let e = format!("{:#}", resolve(None, "defualt", &[]).unwrap_err());
        assert!(e.contains("defualt") && e.contains("default, paper"), "{e}");
        let e = format!("{:#}", resolve(None, "missing/run.toml", &[]).unwrap_err());
        assert!(e.contains("cannot read config file missing/run.toml"), "{e}");
    }
}
