//! The playground's JSON entry points under arbitrary input, natively
//! (through the `try_*` twins of the exported calls): every input is a
//! playground or a message, never a panic, and a refused change leaves the
//! running scene as it was.

#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used)]

use fmaac_web::{Playground, scenario};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

const NAMES: &[&str] = &[
    "num_agents",
    "map_size",
    "num_buildings",
    "max_small",
    "max_big",
    "episode_len",
    "radar_slots",
    "obs_scaling",
    "arena_margin",
    "motor_cutoff",
    // A removed lever: refused with its reason.
    "partner_call",
    "pair_drives_cube",
    "speed",
];

/// Mostly small numbers, so that a good share of the objects are valid
/// configs and the rebuild path runs too.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-2i64..14).prop_map(|i| i.to_string()),
        1 => any::<i64>().prop_map(|i| i.to_string()),
        1 => (-1.0f64..3.0).prop_map(|f| format!("{f:?}")),
        1 => prop_oneof![Just("\"scaled\""), Just("\"raw\""), Just("true"), Just("null"), Just("[]"), Just("{}")]
            .prop_map(String::from),
    ]
}

fn object() -> impl Strategy<Value = String> {
    proptest::collection::vec((0..NAMES.len(), value()), 0..5).prop_map(|fields| {
        let body: Vec<String> = fields.iter().map(|(k, v)| format!("\"{}\": {v}", NAMES[*k])).collect();
        format!("{{{}}}", body.join(", "))
    })
}

/// What a refused call must leave alone.
fn scene(pg: &Playground) -> (String, u32, u32, u32, u32, Vec<u8>) {
    let s = pg.stats();
    (pg.policy_name(), pg.num_agents(), pg.map_size(), s.steps, s.episode, pg.actions())
}

proptest! {
    // A fixed seed, so CI runs the same cases every time; a failing case is
    // saved in fuzz.proptest-regressions beside this file (commit it).
    #![proptest_config(ProptestConfig { cases: 160, rng_seed: RngSeed::Fixed(0x0F3A_AC03), ..ProptestConfig::default() })]

    /// Any text into the constructor: a playground that steps, or a
    /// message.
    #[test]
    fn any_text_builds_a_playground_or_says_why(text in prop_oneof![".{0,60}", object()], seed in any::<u32>()) {
        match Playground::try_new(&text, seed) {
            Ok(mut pg) => prop_assert_eq!(pg.step(10), 10),
            Err(e) => prop_assert!(!e.0.trim().is_empty(), "an empty message for {:?}", text),
        }
    }

    /// Any config into a running playground, flown by each kind of
    /// policy (a file's actors adapt the config, which can fail on its
    /// own): it is taken, or refused with a message and nothing changes.
    #[test]
    fn any_config_is_taken_or_refused_without_change(configs in proptest::collection::vec(object(), 1..4), driver in 0..3usize) {
        let mut pg = Playground::try_new(r#"{"num_agents": 3}"#, 7).unwrap();
        match driver {
            0 => pg.try_set_policy("random").unwrap(),
            1 => drop(pg.try_load_policy(scenario::GOLDEN_FUSION).unwrap()),
            _ => {}
        }
        let name = pg.policy_name();
        for text in &configs {
            pg.step(3);
            let before = scene(&pg);
            match pg.try_configure(text) {
                Ok(()) => prop_assert_eq!(pg.policy_name(), name.clone()),
                Err(e) => {
                    prop_assert!(!e.0.trim().is_empty(), "an empty message for {}", text);
                    prop_assert_eq!(scene(&pg), before, "{} was refused but changed the scene", text);
                }
            }
            prop_assert_eq!(pg.step(5), 5);
        }
    }
}
