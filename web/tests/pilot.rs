//! Taking the controls of one UAV and the watched UAV's event log,
//! natively (the browser test flies it with the keyboard).

#![allow(clippy::unwrap_used)]

use fmaac_web::Playground;
use fmaac_web::scenario::PAGE_WORLD;

/// INS position (world units: the planner reads raw observations).
fn position(pg: &Playground, u: u32) -> [f32; 3] {
    let o = pg.observation(u);
    [o[27], o[28], o[29]]
}

#[test]
fn a_hand_flown_uav_takes_its_keys_action_and_the_others_their_policys() {
    let mut pg = Playground::try_new(PAGE_WORLD, 3).unwrap();
    assert_eq!(pg.pilot(), -1);
    let err = pg.try_set_pilot_action(3).unwrap_err().to_string();
    assert!(err.contains("take the controls"), "{err}");
    let err = pg.try_take_controls(5).unwrap_err().to_string();
    assert_eq!(err, "there is no UAV 5 to fly: the UAVs are 0 to 4");

    pg.try_take_controls(2).unwrap();
    // Up first, clear of the other UAVs and the buildings' roofs (it
    // keeps some of its climb while it flies +x).
    pg.try_set_pilot_action(5).unwrap();
    pg.step(40);
    let [x0, y0, z0] = position(&pg, 2);
    pg.try_set_pilot_action(3).unwrap(); // +x
    pg.step(50);
    let [x1, y1, z1] = position(&pg, 2);
    assert!(x1 - x0 > 3.0 && (z1 - z0).abs() < 0.05, "{x0},{y0},{z0} -> {x1},{y1},{z1}");
    assert_eq!(pg.actions()[2], 3, "the UAV takes the key's action, whatever the planner chose");
    let err = pg.try_set_pilot_action(7).unwrap_err().to_string();
    assert!(err.contains("actions are 0 to 6"), "{err}");

    // Released, the planner flies it again and it leaves the +x course.
    pg.release_controls();
    pg.step(100);
    assert_eq!(pg.pilot(), -1);
    assert_ne!(position(&pg, 2)[2], z1);
}

#[test]
fn the_log_holds_the_watched_uavs_events_with_their_step_and_reward() {
    let mut pg = Playground::try_new(PAGE_WORLD, 3).unwrap();
    pg.watch(1);
    pg.step(1500);
    let log: Vec<serde_json::Value> = serde_json::from_str(&pg.event_log()).unwrap();
    assert!(!log.is_empty(), "the planner's UAV 1 does something in 1500 steps");
    let mut last = 0;
    for e in &log {
        let step = e["step"].as_u64().unwrap();
        assert!(step >= last && step <= 1500, "{log:?}");
        last = step;
        let event: fmaac_core::Event = serde_json::from_value(e["event"].clone()).unwrap();
        assert!(event.involves(1), "{e}");
        if matches!(event, fmaac_core::Event::SmallPickedUp { .. }) {
            let r = e["reward"].as_f64().unwrap();
            assert!((19.0..21.0).contains(&r), "a pick-up's step pays about +20: {e}");
        }
    }
    assert!(log.iter().any(|e| e["event"]["type"] == "small_picked_up"), "{log:?}");
    pg.watch(-1);
    pg.step(200);
    assert_eq!(pg.event_log(), "[]");
}

#[test]
fn the_decision_period_can_be_overridden_and_restored() {
    let mut pg = Playground::try_new(PAGE_WORLD, 3).unwrap();
    let file = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../www/policies/maac.safetensors")).unwrap();
    pg.try_load_policy(&file).unwrap();
    let trained = pg.decision_period();
    assert!(trained > 1, "the bundled MAAC file was trained with a decision period");
    pg.try_set_decision_period(1).unwrap();
    assert_eq!(pg.decision_period(), 1);
    // An override outlives a change of policy; 0 goes back to as trained.
    pg.try_set_policy("planner").unwrap();
    assert_eq!(pg.decision_period(), 1);
    pg.try_load_policy(&file).unwrap();
    assert_eq!(pg.decision_period(), 1);
    pg.try_set_decision_period(0).unwrap();
    assert_eq!(pg.decision_period(), trained);
    let err = pg.try_set_decision_period(1001).unwrap_err().to_string();
    assert!(err.contains("from 0 (as trained) to 1000"), "{err}");
    assert_eq!(pg.decision_period(), trained, "a refused period changes nothing");
}
