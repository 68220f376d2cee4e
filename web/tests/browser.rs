//! The web API in a real browser (headless Chromium via
//! wasm-bindgen-test-runner): a known tiny scenario, errors as JS errors,
//! and the same fingerprints as the native build.

#![cfg(target_arch = "wasm32")]
#![allow(clippy::unwrap_used)]

use fmaac_web::{Playground, scenario};
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

#[wasm_bindgen_test]
fn fingerprints_match_the_native_build() {
    let pinned: serde_json::Value = serde_json::from_str(include_str!("fingerprints.json")).unwrap();
    let got = scenario::all().unwrap();
    assert_eq!(got, pinned);
}

#[wasm_bindgen_test]
fn playground_steps_and_reports() {
    let mut pg = Playground::new(r#"{"num_agents": 3, "num_buildings": 2}"#, 4).unwrap();
    assert_eq!((pg.num_agents(), pg.num_buildings()), (3, 2));
    assert_eq!(pg.step(200), 200);
    let s = pg.stats();
    assert_eq!(s.steps, 200);
    assert!(s.movement > 0.0);
    assert_eq!(pg.actions().len(), 3);
    pg.set_policy("random").unwrap();
    pg.step(10);
    assert_eq!(pg.policy_name(), "random");
}

/// A file trained with a decision period plays as trained: its sampled
/// actions change only every k steps.
#[wasm_bindgen_test]
fn a_files_decision_period_holds_its_actions() {
    let mut file = fmaac_core::policy_file::PolicyFile::from_bytes(scenario::GOLDEN_FUSION).unwrap();
    file.meta.decision_period = 5;
    let mut pg = Playground::new(r#"{"num_agents": 6}"#, 2).unwrap();
    let info: serde_json::Value = serde_json::from_str(&pg.load_policy(&file.to_bytes().unwrap()).unwrap()).unwrap();
    assert_eq!(info["decision_period"], 5);
    assert_eq!(pg.decision_period(), 5);
    pg.set_sampling(true);
    let (mut changes_inside, mut changes_at) = (0, 0);
    let mut last = pg.actions();
    for t in 1..=60u32 {
        pg.step(1);
        let now = pg.actions();
        if now != last {
            if t % 5 == 0 { changes_at += 1 } else { changes_inside += 1 }
        }
        last = now;
    }
    assert_eq!(changes_inside, 0, "actions held between decisions");
    assert!(changes_at >= 8, "sampled decisions change the actions: {changes_at} of 12");
    pg.set_policy("planner").unwrap();
    assert_eq!(pg.decision_period(), 1);
}

#[wasm_bindgen_test]
fn bad_input_is_a_js_error_and_changes_nothing() {
    assert!(Playground::new(r#"{"num_agents": 0}"#, 1).is_err());
    assert!(Playground::new("{not json", 1).is_err());
    assert!(Playground::new("[]", 1).is_err(), "a config is an object, not an array");
    let mut pg = Playground::new("", 1).unwrap();
    pg.step(5);
    assert!(pg.load_policy(b"definitely not a policy").is_err());
    assert!(pg.configure(r#"{"map_size": 1}"#).is_err());
    assert!(pg.set_policy("file").is_err(), "no file loaded yet");
    assert_eq!((pg.policy_name().as_str(), pg.stats().steps), ("planner", 5));
    let summary = pg.load_policy(scenario::GOLDEN_FUSION).unwrap();
    assert!(summary.contains("\"actors\":2"), "{summary}");
    assert_eq!(pg.policy_name(), "file");
    pg.step(50);
    assert_eq!(pg.num_agents(), 5, "5 UAVs on 2 actors, round-robin");
}

/// A file whose weights pass validation but overflow on real observations
/// leaves the UAVs hovering and says which actor failed; the page runs on.
#[wasm_bindgen_test]
fn an_actor_that_overflows_is_reported_and_its_uavs_hover() {
    use fmaac_core::nn::Actor;
    let mut file = fmaac_core::policy_file::PolicyFile::from_bytes(scenario::GOLDEN_FUSION).unwrap();
    let a = &file.actors[1];
    // The action head at the largest float: its sum overflows.
    let mut layers = a.layers().to_vec();
    if let Some(head) = layers.last_mut() {
        head.weight.fill(f32::MAX);
    }
    file.actors[1] = Actor::new(a.arch().clone(), *a.layout(), layers).unwrap();
    let mut pg = Playground::new(r#"{"num_agents": 2}"#, 3).unwrap();
    pg.load_policy(&file.to_bytes().unwrap()).unwrap();
    assert_eq!(pg.step(20), 20, "the episode goes on");
    let err = pg.policy_error().expect("the failure is reported");
    assert!(err.contains("actor 1"), "{err}");
    assert!(pg.actions().iter().all(|&a| a == 0), "every UAV hovers: {:?}", pg.actions());
    pg.set_policy("planner").unwrap();
    assert_eq!(pg.policy_error(), None, "a new policy starts clean");
}
