//! The determinism fingerprint that the Python package checks too
//! (python/tests/test_determinism.py): one episode's every observation and
//! reward, hashed, must be the same natively and through `fmaac.Env`,
//! `fmaac.parallel_env` and `fmaac.VecEnv`.
//!
//! The scenario: the default config with 400-step episodes, seed 11, and
//! UAV `u`'s action at step `t` = `(t / 10 + 3u + (t * u) % 5) % 7`. The
//! hash is SHA-256 over the reset observations, then each step's
//! observations and rewards, as little-endian f32.

#![allow(clippy::unwrap_used)]

use fmaac_core::{Action, Env, EnvConfig};
use sha2::{Digest, Sha256};

const PINNED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../python/tests/fingerprint.json");

fn scenario() -> serde_json::Value {
    let cfg = EnvConfig { episode_len: 400, ..EnvConfig::default() };
    let n = cfg.num_agents;
    let mut env = Env::new(cfg).unwrap();
    let mut hash = Sha256::new();
    let mut put = |xs: &[f32]| xs.iter().for_each(|x| hash.update(x.to_le_bytes()));
    put(env.reset(11));
    for t in 0..400usize {
        let actions: Vec<Action> = (0..n).map(|u| Action::ALL[(t / 10 + 3 * u + (t * u) % 5) % 7]).collect();
        let step = env.step(&actions).unwrap();
        put(step.observations);
        put(step.rewards);
    }
    let m = env.metrics();
    let digest: String = hash.finalize().iter().map(|b| format!("{b:02x}")).collect();
    serde_json::json!({
        "sha256": digest,
        "movement": m.movement,
        "collisions": m.collisions,
        "returns": m.returns,
    })
}

#[test]
fn the_python_fingerprint_matches_the_native_episode() {
    let got = scenario();
    // Compared as text: serde_json reads floats back exactly only with its
    // `float_roundtrip` feature, which this crate does not ask for.
    let text = serde_json::to_string_pretty(&got).unwrap() + "\n";
    if std::env::var_os("FMAAC_PIN_FINGERPRINTS").is_some() {
        std::fs::write(PINNED, &text).unwrap();
    }
    let pinned = std::fs::read_to_string(PINNED).unwrap();
    assert_eq!(text, pinned, "rules or kernels changed: rerun with FMAAC_PIN_FINGERPRINTS=1 if that was intended");
    assert!(got["collisions"].as_u64().unwrap() > 0 && got["movement"].as_f64().unwrap() > 100.0, "{got}");
}
