//! The same default run gives the same numbers as before: a short run of
//! the default protocol per learner, against the fingerprint stored in
//! `tests/fingerprint.json`: its metrics log (every field but the wall
//! clock) and a hash of its policy file.
//!
//! Refactors must leave it alone. A change meant to change training (a
//! new default, a fix in a learner) rewrites it, and says so in its commit:
//! `FMAAC_WRITE_FINGERPRINT=1 cargo test -p fmaac-trainer --test fingerprint`.
//!
//! burn picks its matrix kernels from the CPU at run time (AVX2, AVX-512),
//! so the figures are stored per kind of CPU; on a kind with none stored
//! the test says so and checks nothing.

#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use fmaac_core::{EnvConfig, ObsScaling};
use fmaac_trainer::train::{Algo, Hyper, RunOptions, TrainConfig, train};

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fingerprint.json");

/// The default protocol on a scene small enough for a debug build, with
/// the collision penalty's schedule inside the run.
fn small(algo: Algo) -> TrainConfig {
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
    (c.seed, c.episodes, c.envs, c.batch, c.steps_per_update, c.buffer) = (3, 12, 2, 32, 4, 10_000);
    (c.checkpoint_every, c.keep_checkpoints_every, c.collision_penalty_from, c.collision_penalty_ramp) = (4, 0, 2, 4);
    match &mut c.hyper {
        Hyper::Maac(h) => (h.hidden, h.heads) = (32, 2),
        Hyper::Ddpg(h) => h.hidden = 32,
        Hyper::Ppo(h) => (h.value_hidden, h.rollout_len, h.epochs, h.minibatches) = (32, 6, 2, 2),
    }
    c
}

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

/// FNV-1a, 64 bits: enough to tell two policy files apart.
fn fnv(bytes: &[u8]) -> String {
    let h = bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3));
    format!("{h:016x}")
}

/// The run's metrics log without the clock, and its policy file's hash.
fn fingerprint(algo: Algo) -> serde_json::Value {
    let dir: PathBuf = std::env::temp_dir().join(format!("fmaac-fingerprint-{}-{}", algo.name(), std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    train(&dir, small(algo), None, &RunOptions::new(false, false, Device::flex())).unwrap();
    let log: Vec<serde_json::Value> = std::fs::read_to_string(dir.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
            v.as_object_mut().unwrap().remove("wall_seconds");
            v
        })
        .collect();
    let policy = fnv(&std::fs::read(dir.join("policy.safetensors")).unwrap());
    std::fs::remove_dir_all(&dir).ok();
    serde_json::json!({ "log": log, "policy_fnv1a": policy })
}

fn check(algo: Algo) {
    let got = fingerprint(algo);
    let path = Path::new(FILE);
    let mut stored: serde_json::Value =
        std::fs::read_to_string(path).ok().and_then(|t| serde_json::from_str(&t).ok()).unwrap_or(serde_json::json!({}));
    let kind = cpu_kind();
    if std::env::var_os("FMAAC_WRITE_FINGERPRINT").is_some() {
        // Each learner's test writes its own entry; they run one at a time
        // under the file's lock of this process's tests.
        let _guard = LOCK.lock().unwrap();
        let mut stored: serde_json::Value = std::fs::read_to_string(path)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or(serde_json::json!({}));
        stored[kind][algo.name()] = got;
        std::fs::write(path, serde_json::to_string_pretty(&stored).unwrap() + "\n").unwrap();
        return;
    }
    let Some(want) = stored.get_mut(kind).and_then(|k| k.get_mut(algo.name())).map(|v| v.take()) else {
        eprintln!("no fingerprint of {} for a {kind} CPU in {FILE}: nothing to compare", algo.name());
        return;
    };
    if want == got {
        return;
    }
    let (w, g) = (&want["log"], &got["log"]);
    for (i, (a, b)) in w.as_array().unwrap().iter().zip(g.as_array().unwrap()).enumerate() {
        assert_eq!(a, b, "{}: episode {} of the default run differs from its fingerprint", algo.name(), i + 1);
    }
    assert_eq!(want, got, "{}: the default run's policy file differs from its fingerprint", algo.name());
}

static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn the_default_fmaac_run_matches_its_fingerprint() {
    check(Algo::Fmaac);
}

#[test]
fn the_default_mappo_run_matches_its_fingerprint() {
    check(Algo::Mappo);
}

#[test]
fn the_default_maddpg_run_matches_its_fingerprint() {
    check(Algo::Maddpg);
}
