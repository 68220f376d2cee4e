//! Environment snapshots: a restored env continues bit for bit, and bad
//! bytes are an error, never a panic.

#![allow(clippy::unwrap_used)]

use fmaac_core::env::snapshot::{SNAPSHOT_MAGIC, SNAPSHOT_VERSION};
use fmaac_core::{Action, Env, EnvConfig, EnvRng, ObsScaling, SnapshotError};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn config() -> impl Strategy<Value = EnvConfig> {
    (1usize..7, 2usize..10, 0usize..8, 1u32..300, any::<bool>(), proptest::option::of(0.0f32..2.0), any::<bool>())
        .prop_map(|(agents, map, buildings, len, scaled, arena, cutoff)| EnvConfig {
            num_agents: agents,
            map_size: map,
            num_buildings: buildings.min(map * map - 3),
            episode_len: len,
            obs_scaling: if scaled { ObsScaling::Scaled } else { ObsScaling::Raw },
            arena_margin: arena,
            motor_cutoff: cutoff,
            pair_drives_cube: cutoff && scaled,
            ..EnvConfig::default()
        })
}

/// Steps `env` with random actions from `rng` until it is done or `steps`
/// have passed, recording what every step gave.
fn play(env: &mut Env, rng: &mut EnvRng, steps: usize) -> Vec<(Vec<f32>, Vec<f32>, String)> {
    let n = env.config().num_agents;
    let mut out = Vec::new();
    for _ in 0..steps {
        if env.is_done() {
            break;
        }
        let actions: Vec<Action> = (0..n).map(|_| Action::ALL[rng.below(7)]).collect();
        let s = env.step(&actions).unwrap();
        out.push((s.observations.to_vec(), s.rewards.to_vec(), format!("{:?}", s.events)));
    }
    out
}

/// The default 5-UAV scene, snapshotted mid-episode with cargo held.
#[test]
fn a_restored_env_continues_bit_for_bit() {
    let mut env = Env::new(EnvConfig::default()).unwrap();
    env.reset(11);
    let mut rng = EnvRng::new(3);
    play(&mut env, &mut rng, 400);
    let bytes = env.snapshot();
    assert!(bytes.starts_with(SNAPSHOT_MAGIC));
    let mut copy = Env::from_snapshot(&bytes).unwrap();
    assert_eq!(copy.observations(), env.observations());
    assert_eq!(copy.metrics(), env.metrics());
    assert_eq!((copy.seed(), copy.steps()), (env.seed(), env.steps()));
    assert!(copy.snapshot() == bytes, "a restored env writes the same snapshot");
    let (mut a, mut b) = (rng.clone(), rng);
    assert!(play(&mut env, &mut a, 600) == play(&mut copy, &mut b, 600));
    assert_eq!(copy.metrics(), env.metrics());
    // Resets after the restore draw the same worlds.
    env.reset(12);
    copy.reset(12);
    assert_eq!(copy.observations(), env.observations());
}

#[test]
fn foreign_and_damaged_bytes_are_errors() {
    let env = Env::new(EnvConfig { num_agents: 2, ..EnvConfig::default() }).unwrap();
    let good = env.snapshot();
    assert_eq!(Env::from_snapshot(b"").unwrap_err(), SnapshotError::NotASnapshot);
    assert_eq!(Env::from_snapshot(b"{\"cfg\": 1}").unwrap_err(), SnapshotError::NotASnapshot);
    let mut later = good.clone();
    later[8..12].copy_from_slice(&(SNAPSHOT_VERSION + 1).to_le_bytes());
    assert_eq!(Env::from_snapshot(&later).unwrap_err(), SnapshotError::Version(SNAPSHOT_VERSION + 1));
    assert!(matches!(Env::from_snapshot(&good[..good.len() - 1]), Err(SnapshotError::Damaged(_))));
    assert!(matches!(Env::from_snapshot(&good[..10]), Err(SnapshotError::Damaged(_))));
    // A well-formed state whose parts disagree: three UAVs' rewards for two.
    let text = String::from_utf8(good[12..].to_vec()).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["rewards"] = serde_json::json!([0.0, 0.0, 0.0]);
    let mut bad = good[..12].to_vec();
    bad.extend_from_slice(serde_json::to_string(&v).unwrap().as_bytes());
    let e = Env::from_snapshot(&bad).unwrap_err();
    assert!(matches!(&e, SnapshotError::Inconsistent(m) if m.contains("rewards")), "{e}");
    // A config that cannot run.
    v["rewards"] = serde_json::json!([0.0, 0.0]);
    v["cfg"]["num_agents"] = serde_json::json!(0);
    let mut bad = good[..12].to_vec();
    bad.extend_from_slice(serde_json::to_string(&v).unwrap().as_bytes());
    assert!(matches!(Env::from_snapshot(&bad), Err(SnapshotError::Config(_))));
}

proptest! {
    // Fixed seed: the same cases on every run.
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: RngSeed::Fixed(0x0F3A_AC03), ..ProptestConfig::default() })]

    #[test]
    fn any_config_restores_mid_episode(cfg in config(), seed in any::<u64>(), before in 0usize..300, actions in any::<u64>()) {
        let mut env = Env::new(cfg).unwrap();
        env.reset(seed);
        let mut rng = EnvRng::new(actions);
        play(&mut env, &mut rng, before);
        let mut copy = Env::from_snapshot(&env.snapshot()).unwrap();
        let (mut a, mut b) = (rng.clone(), rng);
        prop_assert!(play(&mut env, &mut a, 300) == play(&mut copy, &mut b, 300));
        prop_assert_eq!(copy.metrics(), env.metrics());
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        let mut with_header = SNAPSHOT_MAGIC.to_vec();
        with_header.extend_from_slice(&SNAPSHOT_VERSION.to_le_bytes());
        with_header.extend_from_slice(&bytes);
        let _ = Env::from_snapshot(&bytes);
        let _ = Env::from_snapshot(&with_header);
    }

    /// Changed bytes of a real snapshot either fail to read or give an env
    /// that steps without panicking.
    #[test]
    fn damaged_snapshots_never_panic(cuts in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..6)) {
        let mut env = Env::new(EnvConfig { num_agents: 3, map_size: 4, num_buildings: 2, ..EnvConfig::default() }).unwrap();
        env.reset(5);
        play(&mut env, &mut EnvRng::new(1), 50);
        let mut bytes = env.snapshot();
        for (at, value) in cuts {
            let i = 12 + at % (bytes.len() - 12);
            // Digits for digits, so that many damaged states still parse.
            bytes[i] = if bytes[i].is_ascii_digit() { b'0' + value % 10 } else { value };
        }
        if let Ok(mut restored) = Env::from_snapshot(&bytes) {
            let n = restored.config().num_agents;
            let mut rng = EnvRng::new(2);
            for _ in 0..100 {
                if restored.is_done() {
                    break;
                }
                let actions: Vec<Action> = (0..n).map(|_| Action::ALL[rng.below(7)]).collect();
                restored.step(&actions).unwrap();
            }
        }
    }
}
