//! Fixed-seed property tests over random valid configs and action sequences.

#![allow(clippy::unwrap_used)]

use fmaac_core::math::length;
use fmaac_core::{Action, Env, EnvConfig, ObsScaling};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn config() -> impl Strategy<Value = EnvConfig> {
    (
        1usize..12,
        2usize..16,
        0usize..12,
        (0u32..6, 0u32..6),
        1u32..200,
        proptest::option::of(0usize..10),
        any::<bool>(),
        proptest::option::of(0.0f32..3.0),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(agents, map, buildings, (small, big), len, slots, scaled, arena, cutoff, pair)| EnvConfig {
            num_agents: agents,
            map_size: map,
            num_buildings: buildings.min(map * map - 3),
            max_small: small,
            max_big: big,
            episode_len: len,
            radar_slots: slots,
            obs_scaling: if scaled { ObsScaling::Scaled } else { ObsScaling::Raw },
            arena_margin: arena,
            motor_cutoff: cutoff,
            pair_drives_cube: pair,
        })
}

proptest! {
    // A fixed seed, so CI runs the same cases every time; a failing case is
    // saved in properties.proptest-regressions (commit it) and run first
    // from then on.
    #![proptest_config(ProptestConfig { cases: 96, rng_seed: RngSeed::Fixed(0x0F3A_AC01), ..ProptestConfig::default() })]

    #[test]
    fn any_valid_config_and_actions_run_cleanly(
        cfg in config(),
        seed in any::<u64>(),
        actions in proptest::collection::vec(0usize..7, 1..2000),
    ) {
        let mut env = Env::new(cfg.clone()).expect("generated configs are valid");
        env.reset(seed);
        let n = cfg.num_agents;
        let mut path = 0.0f64;
        let (low, high) = fmaac_core::sensors::bounds(env.layout(), &fmaac_core::sensors::Scale::for_config(&cfg));
        let mut chunks = actions.chunks_exact(n);
        for chunk in chunks.by_ref() {
            if env.is_done() {
                break;
            }
            let before: Vec<_> = env.world().uavs.iter().map(|u| u.position).collect();
            let acts: Vec<Action> = chunk.iter().map(|&a| Action::from_index(a).unwrap()).collect();
            let step = env.step(&acts).expect("valid step");
            prop_assert!(step.observations.iter().all(|x| x.is_finite()), "observation not finite");
            for (i, x) in step.observations.iter().enumerate() {
                let j = i % low.len();
                prop_assert!(low[j] <= *x && *x <= high[j], "float {} = {} outside [{}, {}]", j, x, low[j], high[j]);
            }
            prop_assert!(step.rewards.iter().all(|x| x.is_finite()), "reward not finite");
            prop_assert!(env.world().cargo_conserved(), "cargo not conserved: {:?}", env.world().counts);
            path += env.world().uavs.iter().zip(&before).map(|(u, b)| length(u.position - *b) as f64).sum::<f64>();
            for u in &env.world().uavs {
                prop_assert!(u.position.y >= 0.42 - 1e-6, "below the floor: {}", u.position);
            }
        }
        let m = env.metrics();
        prop_assert!((m.movement - path).abs() <= 1e-9 * path.max(1.0), "movement {} vs path {}", m.movement, path);
        prop_assert!(m.score_per_1000m().is_finite());
        let spawned = env.world().counts.spawned_small + env.world().counts.spawned_big;
        prop_assert!(spawned <= cfg.max_small + cfg.max_big);
    }

    /// Any text as a JSON config: a config or a `ConfigError`, never a
    /// panic; a config it accepts runs.
    #[test]
    fn any_text_as_a_json_config_is_a_config_or_an_error(text in ".{0,80}") {
        if let Ok(cfg) = EnvConfig::from_json(&text) {
            prop_assert!(Env::new(cfg).is_ok());
        }
    }

    /// Objects of the real field names with values of any JSON kind.
    #[test]
    fn any_object_of_config_fields_is_a_config_or_an_error(
        fields in proptest::collection::vec((0usize..12, json_value()), 0..6),
    ) {
        const NAMES: [&str; 12] = ["num_agents", "map_size", "num_buildings", "max_small", "max_big", "episode_len",
            "radar_slots", "obs_scaling", "arena_margin", "motor_cutoff", "partner_call", "nonsense"];
        let body: Vec<String> = fields.iter().map(|(k, v)| format!("\"{}\": {v}", NAMES[*k])).collect();
        let text = format!("{{{}}}", body.join(", "));
        if let Ok(cfg) = EnvConfig::from_json(&text) {
            let mut env = Env::new(cfg.clone()).expect("a validated config builds");
            env.reset(1);
            prop_assert!(env.step(&vec![Action::Up; cfg.num_agents]).is_ok());
        }
    }

    #[test]
    fn wrong_action_counts_are_refused_without_change(cfg in config(), extra in 1usize..3) {
        let mut env = Env::new(cfg.clone()).unwrap();
        let before = env.observations().to_vec();
        let too_many = vec![Action::Up; cfg.num_agents + extra];
        prop_assert!(env.step(&too_many).is_err());
        prop_assert!(env.step(&too_many[..cfg.num_agents - 1]).is_err());
        prop_assert_eq!(env.observations(), &before[..]);
        prop_assert_eq!(env.steps(), 0);
    }
}

/// A JSON value of any kind, small enough to run: integers (some out of
/// range), floats, strings, booleans, null, arrays.
fn json_value() -> impl Strategy<Value = String> {
    prop_oneof![
        (-3i64..40).prop_map(|i| i.to_string()),
        any::<i64>().prop_map(|i| i.to_string()),
        (-2.0f64..5.0).prop_map(|f| format!("{f:?}")),
        Just("\"scaled\"".to_string()),
        Just("\"raw\"".to_string()),
        "[a-z]{0,6}".prop_map(|s| format!("\"{s}\"")),
        any::<bool>().prop_map(|b| b.to_string()),
        Just("null".to_string()),
        Just("[1, 2]".to_string()),
        Just("1e999".to_string()),
    ]
}

/// Plays `steps` steps with a fixed action pattern and returns every
/// observation and reward, as bits.
fn trajectory(cfg: &EnvConfig, seed: u64, steps: usize) -> Vec<u32> {
    let mut env = Env::new(cfg.clone()).unwrap();
    let mut bits: Vec<u32> = env.reset(seed).iter().map(|x| x.to_bits()).collect();
    let mut rng = fmaac_core::EnvRng::new(99);
    let mut acts = vec![Action::Hover; cfg.num_agents];
    for _ in 0..steps {
        for a in acts.iter_mut() {
            *a = Action::ALL[rng.below(7)];
        }
        let s = env.step(&acts).unwrap();
        bits.extend(s.observations.iter().chain(s.rewards).map(|x| x.to_bits()));
    }
    bits
}

#[test]
fn same_seed_and_actions_are_bit_identical() {
    let cfg = EnvConfig::default();
    assert_eq!(trajectory(&cfg, 11, 500), trajectory(&cfg, 11, 500));
}

#[test]
fn different_seeds_give_different_layouts() {
    let cfg = EnvConfig::default();
    let layout = |seed| {
        let env = Env::new(cfg.clone()).map(|mut e| {
            e.reset(seed);
            e
        });
        let env = env.unwrap();
        let w = env.world();
        (w.small_hub.cell, w.big_hub.cell, w.buildings.iter().map(|b| b.cell).collect::<Vec<_>>())
    };
    let distinct: std::collections::HashSet<_> = (0..20).map(layout).collect();
    assert!(distinct.len() >= 19, "only {} distinct layouts in 20 seeds", distinct.len());
    assert_ne!(trajectory(&cfg, 1, 10), trajectory(&cfg, 2, 10));
}

#[test]
fn stepping_past_the_episode_end_is_an_error() {
    let mut env = Env::new(EnvConfig { num_agents: 1, episode_len: 3, ..EnvConfig::default() }).unwrap();
    for _ in 0..3 {
        env.step(&[Action::Up]).unwrap();
    }
    assert!(env.is_done());
    assert_eq!(env.step(&[Action::Up]).unwrap_err(), fmaac_core::StepError::EpisodeOver { len: 3 });
    env.reset(1);
    assert!(env.step(&[Action::Up]).is_ok());
}
