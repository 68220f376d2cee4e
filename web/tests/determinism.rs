//! The scenario fingerprints, natively: they must equal the pinned file that
//! the browser test (tests/browser.rs) checks too.

#![allow(clippy::unwrap_used)]

use fmaac_web::scenario;

fn pinned() -> serde_json::Value {
    serde_json::from_str(include_str!("fingerprints.json")).unwrap()
}

#[test]
fn native_fingerprints_match_the_pinned_ones() {
    let got = scenario::all().unwrap();
    if std::env::var_os("FMAAC_PIN_FINGERPRINTS").is_some() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fingerprints.json");
        std::fs::write(path, serde_json::to_string_pretty(&got).unwrap()).unwrap();
    }
    assert_eq!(got, pinned(), "rules or kernels changed: rerun with FMAAC_PIN_FINGERPRINTS=1 if that was intended");
}

#[test]
fn the_scenario_actually_does_something() {
    let h = scenario::planner_1000().unwrap();
    assert!(f32::from_bits(h[0] as u32) >= 5.0, "the planner delivers in 1000 steps: {h:?}");
    assert!(f64::from_bits(h[4]) > 100.0, "UAVs move");
}
