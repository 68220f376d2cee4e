//! Same seed, same run: two trainings of one config, in this process one
//! after the other, beside each other on two threads, and in a `trainer`
//! process of their own, write the same metrics log (every field but the
//! wall clock) and the same policy file, for every learner.
//!
//! At a fixed thread count on one machine. Across machines the figures can
//! differ: burn's matrix products pick their kernels (AVX2, AVX-512) from
//! the CPU at run time.
//!
//! And the same default run gives the same numbers as before: a short run
//! of the default protocol per learner against the fingerprint stored in
//! `tests/fingerprint.json` (its metrics log and a hash of its policy
//! file), per kind of CPU; on a kind with none stored the test says so and
//! checks nothing. Refactors must leave it alone. A change meant to change
//! training (a new default, a fix in a learner) rewrites it, and says so in
//! its commit: `FMAAC_WRITE_FINGERPRINT=1 cargo test -p fmaac-trainer --test
//! reproducible fingerprint`.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use fmaac_core::{EnvConfig, ObsScaling};
use fmaac_trainer::report::fnv1a;
use fmaac_trainer::train::{Algo, Hyper, RunOptions, TrainConfig, train};

/// A run small enough for a debug build that still makes updates: 2 UAVs,
/// 60-step episodes, the default protocol's levers (decision period,
/// n-step targets, shared parameters, learned temperature, collision
/// penalty, big-cargo bonus) switched on from the first episodes.
fn small(algo: Algo, seed: u64) -> TrainConfig {
    let mut c = TrainConfig::default_protocol(algo);
    c.env = EnvConfig {
        num_agents: 2,
        map_size: 4,
        num_buildings: 1,
        episode_len: 60,
        obs_scaling: ObsScaling::Scaled,
        pair_drives_cube: true,
        ..EnvConfig::default()
    };
    c.seed = seed;
    c.episodes = 16;
    c.envs = 2;
    c.batch = 32;
    c.steps_per_update = 4;
    c.buffer = 10_000;
    c.checkpoint_every = 4;
    c.keep_checkpoints_every = 0;
    c.collision_penalty_from = 2;
    c.collision_penalty_ramp = 4;
    match &mut c.hyper {
        Hyper::Maac(h) => (h.hidden, h.heads) = (32, 2),
        Hyper::Ddpg(h) => h.hidden = 32,
        Hyper::Ppo(h) => (h.value_hidden, h.rollout_len, h.epochs, h.minibatches) = (32, 6, 2, 2),
    }
    c
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fmaac-reproducible-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&d).ok();
    d
}

/// The metrics log without its wall-clock field, one value per line.
fn log_without_clock(dir: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(dir.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_seconds");
            v
        })
        .collect()
}

/// What must repeat: the log and the policy file's bytes.
fn outcome(dir: &Path) -> Outcome {
    (log_without_clock(dir), std::fs::read(dir.join("policy.safetensors")).unwrap())
}

type Outcome = (Vec<serde_json::Value>, Vec<u8>);

/// Where two outcomes part: the first log line and field that differ, or
/// the policy file; `None` when they are the same.
fn first_difference(a: &Outcome, b: &Outcome) -> Option<String> {
    if a.0.len() != b.0.len() {
        return Some(format!("{} against {} log lines", a.0.len(), b.0.len()));
    }
    for (i, (x, y)) in a.0.iter().zip(&b.0).enumerate() {
        for (key, v) in x.as_object().unwrap() {
            if y.get(key) != Some(v) {
                return Some(format!(
                    "log line {i}, `{key}`: {v} against {}",
                    y.get(key).unwrap_or(&serde_json::Value::Null)
                ));
            }
        }
    }
    (a.1 != b.1).then(|| "the policy files".to_string())
}

fn run(cfg: &TrainConfig, name: &str) -> Outcome {
    let d = dir(name);
    let summary = train(&d, cfg.clone(), None, &RunOptions::new(false, false, Device::flex())).unwrap();
    assert!(summary.updates > 0, "{name}: the run must update");
    eprintln!("{name}: {} updates", summary.updates);
    let out = outcome(&d);
    std::fs::remove_dir_all(&d).ok();
    out
}

fn same_run_twice(algo: Algo) {
    let name = algo.name();
    let cfg = small(algo, 3);
    let first = run(&cfg, &format!("{name}-a"));
    assert_eq!(first.0.len(), 16);
    // One after the other.
    let again = run(&cfg, &format!("{name}-b"));
    if let Some(d) = first_difference(&first, &again) {
        panic!("{name}: a second run of the same config differs at {d}");
    }
    // Beside another run of another seed, which reseeds burn and trains on
    // the other thread meanwhile.
    let (beside, _other) = std::thread::scope(|s| {
        let a = s.spawn(|| run(&cfg, &format!("{name}-c")));
        let b = s.spawn(|| run(&small(algo, 4), &format!("{name}-d")));
        (a.join().unwrap(), b.join().unwrap())
    });
    if let Some(d) = first_difference(&first, &beside) {
        panic!("{name}: a run beside another differs at {d}");
    }
    // Another seed is another run.
    assert!(first.0 != _other.0, "{name}: seeds 3 and 4 trained alike");
}

#[test]
fn fmaac_trains_the_same_run_from_the_same_seed() {
    same_run_twice(Algo::Fmaac);
}

#[test]
fn maac_trains_the_same_run_from_the_same_seed() {
    same_run_twice(Algo::Maac);
}

#[test]
fn mappo_trains_the_same_run_from_the_same_seed() {
    same_run_twice(Algo::Mappo);
}

#[test]
fn maddpg_trains_the_same_run_from_the_same_seed() {
    same_run_twice(Algo::Maddpg);
}

/// A `trainer` process, run as a user would, and this process train the
/// same run from the config the process wrote; and a second process, given
/// the run's `config.toml` as its config, trains it again.
#[test]
fn a_trainer_process_writes_the_same_run_and_its_config_file_trains_it_again() {
    let d = dir("process");
    let sets = "env.num_agents=2 env.map_size=4 env.num_buildings=1 env.episode_len=60 batch=32 steps_per_update=4 \
                buffer=10000 checkpoint_every=4 keep_checkpoints_every=0 collision_penalty_from=2 \
                collision_penalty_ramp=4 fmaac.hidden=32 fmaac.heads=2";
    let mut args: Vec<String> = "train --algo fmaac --seed 5 --episodes 16 --envs 2 --final-eval 0 --quiet --out"
        .split_whitespace()
        .map(String::from)
        .collect();
    args.push(d.display().to_string());
    for kv in sets.split_whitespace() {
        args.extend(["--set".to_string(), kv.to_string()]);
    }
    let trainer = |args: &[String]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_trainer")).args(args).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    };
    trainer(&args);
    let cfg: TrainConfig = serde_json::from_str(&std::fs::read_to_string(d.join("config.json")).unwrap()).unwrap();
    assert_eq!((cfg.env.num_agents, cfg.episodes, cfg.seed, cfg.envs), (2, 16, 5, 2));
    let first = outcome(&d);
    if let Some(diff) = first_difference(&run(&cfg, "inside"), &first) {
        panic!("this process trained another run than the trainer's: {diff}");
    }
    let again = dir("process-again");
    let toml = d.join("config.toml");
    trainer(
        &[
            "train",
            "--config",
            toml.to_str().unwrap(),
            "--final-eval",
            "0",
            "--quiet",
            "--out",
            again.to_str().unwrap(),
        ]
        .map(String::from),
    );
    if let Some(diff) = first_difference(&first, &outcome(&again)) {
        panic!("the run's config.toml trained another run: {diff}");
    }
    std::fs::remove_dir_all(&d).ok();
    std::fs::remove_dir_all(&again).ok();
}

const FINGERPRINTS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fingerprint.json");

/// The kind of CPU whose kernels the figures come from.
fn cpu_kind() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        return "x86_64-avx512";
    }
    #[cfg(target_arch = "x86_64")]
    return "x86_64-avx2";
    #[allow(unreachable_code)]
    std::env::consts::ARCH
}

/// Serialises the rewrites of the fingerprint file by this process's tests.
static FINGERPRINT_FILE: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The default run of `algo` (12 episodes of [`small`]) against its stored
/// fingerprint, or (with `FMAAC_WRITE_FINGERPRINT`) stored as it.
fn matches_its_fingerprint(algo: Algo) {
    let (log, policy) = run(&TrainConfig { episodes: 12, ..small(algo, 3) }, &format!("fingerprint-{}", algo.name()));
    let got = serde_json::json!({ "log": log, "policy_fnv1a": fnv1a(&policy) });
    let kind = cpu_kind();
    let _file = FINGERPRINT_FILE.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let mut stored: serde_json::Value = std::fs::read_to_string(FINGERPRINTS)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(serde_json::json!({}));
    if std::env::var_os("FMAAC_WRITE_FINGERPRINT").is_some() {
        stored[kind][algo.name()] = got;
        std::fs::write(FINGERPRINTS, serde_json::to_string_pretty(&stored).unwrap() + "\n").unwrap();
        return;
    }
    let Some(want) = stored.get(kind).and_then(|k| k.get(algo.name())) else {
        eprintln!("no fingerprint of {} for a {kind} CPU in {FINGERPRINTS}: nothing to compare", algo.name());
        return;
    };
    let as_outcome = |v: &serde_json::Value| -> Outcome {
        (v["log"].as_array().unwrap().clone(), v["policy_fnv1a"].as_str().unwrap().as_bytes().to_vec())
    };
    if let Some(d) = first_difference(&as_outcome(want), &as_outcome(&got)) {
        panic!("{}: the default run differs from its fingerprint at {d}", algo.name());
    }
}

#[test]
fn the_default_fmaac_run_matches_its_fingerprint() {
    matches_its_fingerprint(Algo::Fmaac);
}

#[test]
fn the_default_mappo_run_matches_its_fingerprint() {
    matches_its_fingerprint(Algo::Mappo);
}

#[test]
fn the_default_maddpg_run_matches_its_fingerprint() {
    matches_its_fingerprint(Algo::Maddpg);
}
