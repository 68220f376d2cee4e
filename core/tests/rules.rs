//! Scripted scenarios that pin each rule of the environment to a number
//! computed by hand.

#![allow(clippy::unwrap_used)]

use fmaac_core::math::{Vec3, distance};
use fmaac_core::params::RAY_LENGTH;
use fmaac_core::world::{Building, Carrier};
use fmaac_core::{Action, CargoKind, Env, EnvConfig, Event, Obstacle};

const H: Action = Action::Hover;

fn env(agents: usize, buildings: usize) -> Env {
    let cfg = EnvConfig { num_agents: agents, num_buildings: buildings, ..EnvConfig::default() };
    let mut env = Env::new(cfg).expect("valid config");
    env.reset(3);
    env
}

/// Puts UAV `u` at `p` at rest and re-reads targets so no driving reward is
/// paid for the teleport.
fn place(env: &mut Env, u: usize, p: Vec3) {
    let w = env.world_mut_for_tests();
    w.uavs[u].position = p;
    w.uavs[u].velocity = Vec3::ZERO;
    env.refresh_for_tests();
}

fn cargo_pos(env: &Env, kind: CargoKind) -> Vec3 {
    env.world().cargo.iter().find(|c| c.kind == kind && c.carrier == Carrier::Waiting).expect("waiting cargo").position
}

fn step(env: &mut Env, actions: &[Action]) -> (Vec<f32>, Vec<Event>) {
    let s = env.step(actions).expect("step");
    (s.rewards.to_vec(), s.events.to_vec())
}

/// The horizontal action that flies most directly from `from` toward `to`.
fn heading(from: Vec3, to: Vec3) -> Action {
    let d = to - from;
    if d.x.abs() > d.z.abs() {
        if d.x > 0.0 { Action::Right } else { Action::Left }
    } else if d.z > 0.0 {
        Action::Forward
    } else {
        Action::Backward
    }
}

/// Parks UAV `u` high above a far corner so it takes part in nothing.
fn park(env: &mut Env, u: usize) {
    place(env, u, Vec3::new(-6.0 + u as f32, 9.0, -6.0));
}

#[test]
fn small_cargo_pick_up_then_delivery_pays_20_and_20() {
    let mut env = env(1, 0);
    let cube = cargo_pos(&env, CargoKind::Small);
    // Resting on the cube's top face (0.25 above its centre) plus the radius.
    place(&mut env, 0, cube + Vec3::new(0.0, 0.25 + 0.42, 0.0));
    let (r, ev) = step(&mut env, &[H]);
    assert_eq!(r, [20.0], "pick-up reward, events {ev:?}");
    assert!(matches!(ev[..], [Event::SmallPickedUp { uav: 0, .. }]), "{ev:?}");
    assert_eq!(env.world().counts.spawned_small, 2, "a new small cargo spawns at the hub");
    let held = env.world().uavs[0].holding.expect("holding");
    let dest = env.world().cargo.iter().find(|c| c.id == held.cargo).unwrap().destination;

    // Over the pad at 1.2 m: the cube hangs at max(0.3, 0.0) = 0.3 m.
    place(&mut env, 0, dest + Vec3::new(0.3, 1.2, 0.0));
    let (r, ev) = step(&mut env, &[H]);
    assert_eq!(r, [20.0], "delivery reward, events {ev:?}");
    assert!(matches!(ev[..], [Event::SmallDelivered { uav: 0, .. }]), "{ev:?}");
    let m = env.metrics();
    assert_eq!((m.small_delivered, m.big_delivered, m.score()), (1, 0, 1.0));
    assert!(env.world().uavs[0].holding.is_none() && env.world().cargo_conserved());
}

#[test]
fn small_cargo_is_not_delivered_beside_the_pad_or_too_high() {
    let mut env = env(1, 0);
    let cube = cargo_pos(&env, CargoKind::Small);
    place(&mut env, 0, cube + Vec3::new(0.0, 0.67, 0.0));
    step(&mut env, &[H]);
    let held = env.world().uavs[0].holding.unwrap();
    let dest = env.world().cargo.iter().find(|c| c.id == held.cargo).unwrap().destination;
    // 0.6 m is the horizontal reach (pad 0.35 + cube 0.25); 1.6 m is too high.
    for offset in [Vec3::new(0.62, 1.2, 0.0), Vec3::new(0.0, 1.7, 0.0)] {
        place(&mut env, 0, dest + offset);
        let (_, ev) = step(&mut env, &[H]);
        assert!(ev.is_empty(), "offset {offset}: {ev:?}");
    }
}

/// Two UAVs take hold of the big cargo one after the other.
fn pair_up(env: &mut Env) -> Vec3 {
    let cube = cargo_pos(env, CargoKind::Big);
    park(env, 1);
    place(env, 0, cube + Vec3::new(0.0, 0.5 + 0.42, 0.0));
    let (r, ev) = step(env, &[H, H]);
    assert_eq!(r, [10.0, 0.0], "first holder, events {ev:?}");
    assert!(matches!(ev[..], [Event::BigFirstHolder { uav: 0, .. }]), "{ev:?}");
    assert_eq!(env.world().counts.spawned_big, 1, "no new big cargo before the pair forms");

    place(env, 1, cube + Vec3::new(0.5 + 0.42, 0.0, 0.0));
    let (r, ev) = step(env, &[H, H]);
    assert_eq!(r, [10.0, 20.0], "second holder, events {ev:?}");
    assert!(matches!(ev[..], [Event::BigPaired { first: 0, second: 1, .. }]), "{ev:?}");
    assert_eq!(env.world().counts.spawned_big, 2, "a new big cargo spawns at the hub");
    cube
}

#[test]
fn big_cargo_needs_two_and_pays_30_each() {
    let mut env = env(2, 0);
    pair_up(&mut env);
    let held = env.world().uavs[0].holding.unwrap();
    assert_eq!(env.world().uavs[1].holding, Some(held));
    let dest = env.world().cargo.iter().find(|c| c.id == held.cargo).unwrap().destination;
    place(&mut env, 0, dest + Vec3::new(-0.5, 1.5, 0.0));
    place(&mut env, 1, dest + Vec3::new(0.5, 1.5, 0.0));
    let (r, ev) = step(&mut env, &[H, H]);
    assert_eq!(r, [30.0, 30.0], "delivery, events {ev:?}");
    assert!(matches!(ev[..], [Event::BigDelivered { first: 0, second: 1, .. }]), "{ev:?}");
    assert_eq!(env.metrics().score(), 1.5);
    assert!(env.world().cargo_conserved());
}

#[test]
fn lone_holder_straying_past_5_m_drops_it_for_minus_8() {
    let mut env = env(2, 0);
    let cube = cargo_pos(&env, CargoKind::Big);
    park(&mut env, 1);
    place(&mut env, 0, cube + Vec3::new(0.0, 0.92, 0.0));
    step(&mut env, &[H, H]);
    // At 1 m (the carry height) so the floor does not move it.
    place(&mut env, 0, cube + Vec3::new(4.9, 0.5, 0.0));
    let (r, ev) = step(&mut env, &[H, H]);
    assert!(ev.is_empty() && r == [0.0, 0.0], "4.9 m is still within the tether: {ev:?}");
    place(&mut env, 0, cube + Vec3::new(5.1, 0.5, 0.0));
    let (r, ev) = step(&mut env, &[H, H]);
    assert_eq!(r, [-8.0, 0.0], "{ev:?}");
    assert!(matches!(ev[..], [Event::LoneDrop { uav: 0, .. }]));
    assert_eq!(cargo_pos(&env, CargoKind::Big), cube, "the cube stays put");
}

#[test]
fn separated_pair_drops_for_minus_15_each_and_the_cube_returns() {
    let mut env = env(2, 0);
    let rest = pair_up(&mut env);
    let p0 = env.world().uavs[0].position;
    place(&mut env, 0, p0 + Vec3::new(0.0, 3.0, 0.0));
    place(&mut env, 1, p0 + Vec3::new(5.5, 3.0, 0.0));
    let (r, ev) = step(&mut env, &[H, H]);
    assert_eq!(r, [-15.0, -15.0], "{ev:?}");
    assert!(matches!(ev[..], [Event::PairDrop { first: 0, second: 1, .. }]));
    let back: Vec<_> = env.world().cargo.iter().filter(|c| c.kind == CargoKind::Big).map(|c| c.position).collect();
    assert_eq!(back, [rest, rest], "the dropped cube is back on the hub beside the new one");
    assert_eq!(env.metrics().drops, [1, 1]);
    assert!(env.world().cargo_conserved());
}

#[test]
fn collision_costs_10_once_per_contact() {
    let cfg = EnvConfig { num_agents: 1, num_buildings: 1, max_small: 0, max_big: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    let b: Building = env.world().buildings[0];
    let face = b.aabb.min.z;
    let y = b.aabb.center().y;
    place(&mut env, 0, Vec3::new(b.aabb.center().x, y, face - 1.0));
    let mut charged = Vec::new();
    for t in 0..60 {
        let (r, ev) = step(&mut env, &[Action::Forward]);
        if !ev.is_empty() {
            charged.push((t, r[0], ev));
        }
    }
    assert_eq!(charged.len(), 1, "pressing against the wall is one contact: {charged:?}");
    assert_eq!(charged[0].1, -10.0);
    assert_eq!(charged[0].2, [Event::Collision { uav: 0, with: Obstacle::Building(0) }]);
    let p = env.world().uavs[0].position;
    assert!((p.z - (face - 0.42)).abs() < 1e-5 && env.world().uavs[0].velocity.z == 0.0, "{p}");
    // Back off and hit it again: a second contact.
    for _ in 0..20 {
        step(&mut env, &[Action::Backward]);
    }
    let hits = (0..60).filter(|_| !step(&mut env, &[Action::Forward]).1.is_empty()).count();
    assert_eq!(hits, 1);
    assert_eq!(env.metrics().collisions, 2);
}

#[test]
fn uav_uav_contact_charges_both() {
    let mut env = env(2, 0);
    place(&mut env, 0, Vec3::new(0.0, 8.0, 0.0));
    place(&mut env, 1, Vec3::new(1.2, 8.0, 0.0));
    // Closing at 2.1, 3.57, then 5.0 m/s each: the gap is 1.116, 0.973,
    // then 0.773 m, under the 0.84 m of two radii on the third step.
    for t in 0..2 {
        let (r, ev) = step(&mut env, &[Action::Right, Action::Left]);
        assert!(ev.is_empty() && r.iter().all(|&x| x > -1.0), "step {t}: {ev:?}");
    }
    let (r, ev) = step(&mut env, &[Action::Right, Action::Left]);
    assert_eq!(
        ev,
        [Event::Collision { uav: 0, with: Obstacle::Uav(1) }, Event::Collision { uav: 1, with: Obstacle::Uav(0) }]
    );
    assert!(r.iter().all(|&x| (x + 10.0).abs() < 1.0), "{r:?}");
    assert!(distance(env.world().uavs[0].position, env.world().uavs[1].position) >= 0.84 - 1e-5);
    assert_eq!(env.metrics().collisions, 2);
}

#[test]
fn ray_cast_reads_a_building_at_a_known_distance() {
    let cfg = EnvConfig { num_agents: 1, num_buildings: 1, max_small: 0, max_big: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    let c = env.world().buildings[0].aabb.center();
    // 2 m in front (-z side) of the building's centre: its face is 1.5 m away.
    place(&mut env, 0, c - Vec3::new(0.0, 0.0, 2.0));
    let obs = env.observation(0).unwrap();
    let expected = (1.5 - 0.195) / RAY_LENGTH;
    // Ray 0 points along +z (90 degrees).
    assert_eq!(obs[0], 1.0);
    assert_eq!(obs[1], 0.0);
    assert!((obs[2] - expected).abs() < 1e-6, "{} vs {expected}", obs[2]);
    // Every other ray passes beside the building.
    for r in 1..9 {
        assert_eq!(&obs[3 * r..3 * r + 3], &[0.0, 1.0, 1.0], "ray {r}");
    }
    // From 2 m back on both axes the 45-degree ray meets the corner head-on:
    // 1.5 sqrt(2) m to the corner, less the cast radius.
    place(&mut env, 0, c - Vec3::new(2.0, 0.0, 2.0));
    let obs = env.observation(0).unwrap();
    let expected = (1.5 * std::f32::consts::SQRT_2 - 0.195) / RAY_LENGTH;
    assert_eq!(obs[3], 1.0);
    assert!((obs[5] - expected).abs() < 1e-6, "{} vs {expected}", obs[5]);
}

#[test]
fn driving_reward_is_half_the_approach() {
    let cfg = EnvConfig { num_agents: 1, num_buildings: 0, max_big: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    let cube = cargo_pos(&env, CargoKind::Small);
    place(&mut env, 0, cube + Vec3::new(3.0, 2.75, 0.0));
    // One step of "left" from rest: v = -2.1 m/s, so the UAV moves 0.042 m.
    let (r, _) = step(&mut env, &[Action::Left]);
    let d0 = (3.0f32 * 3.0 + 2.75 * 2.75).sqrt();
    let d1 = (2.958f32 * 2.958 + 2.75 * 2.75).sqrt();
    assert!((r[0] - 0.5 * (d0 - d1)).abs() < 1e-5, "{} vs {}", r[0], 0.5 * (d0 - d1));
    // Moving away pays the same, negative.
    let p = env.world().uavs[0].position;
    let (r, _) = step(&mut env, &[Action::Hover]);
    let p1 = env.world().uavs[0].position;
    let expect = 0.5 * (distance(p, cube) - distance(p1, cube));
    assert!((r[0] - expect).abs() < 1e-6 && r[0] > 0.0, "still drifting toward it");
}

#[test]
fn observation_sizes_for_2_5_and_8_uavs() {
    for (agents, len) in [(2, 63), (5, 84), (8, 105)] {
        let e = env(agents, 3);
        assert_eq!(e.layout().len(), len, "{agents} UAVs");
        assert_eq!(e.observations().len(), agents * len);
        let [(n0, ray), (n1, ins), (n2, radar)] = e.layout().sensors();
        assert_eq!((n0, n1, n2), ("raycast", "ins", "radar"));
        assert_eq!((ray.len, ins.len, radar.len), (27, 9, 7 * (agents - 1) + 20));
    }
}

#[test]
fn radar_lists_other_uavs_nearest_first_and_pads_empty_slots() {
    let cfg = EnvConfig { num_agents: 3, radar_slots: Some(4), ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    place(&mut env, 0, Vec3::new(0.0, 5.0, 0.0));
    place(&mut env, 1, Vec3::new(3.0, 5.0, 0.0));
    place(&mut env, 2, Vec3::new(0.0, 5.0, -1.5));
    let l = *env.layout();
    let radar = &env.observation(0).unwrap()[l.radar.range()];
    assert_eq!(&radar[0..7], &[0.0, 5.0, -1.5, 1.5, 1.0, 0.0, 0.0], "nearest: UAV 2");
    assert_eq!(&radar[7..14], &[3.0, 5.0, 0.0, 3.0, 1.0, 0.0, 0.0], "then UAV 1");
    assert!(radar[14..28].iter().all(|&x| x == 0.0), "two empty slots");
    let hubs = &radar[28..34];
    let w = env.world();
    assert_eq!(
        hubs,
        &[w.big_hub.position.x, 0.0, w.big_hub.position.z, w.small_hub.position.x, 0.0, w.small_hub.position.z]
    );
    assert!(radar[radar.len() - 4..].iter().all(|&x| x == 0.0), "holding nothing: no destination");
}

#[test]
fn scaled_observations_divide_by_half_map_and_top_speed() {
    let cfg = EnvConfig { obs_scaling: fmaac_core::ObsScaling::Scaled, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    place(&mut env, 0, Vec3::new(3.25, 6.5, -6.5));
    env.world_mut_for_tests().uavs[0].velocity = Vec3::new(7.0, 0.0, -3.5);
    env.refresh_for_tests();
    let ins = &env.observation(0).unwrap()[27..36];
    assert_eq!(&ins[..6], &[0.5, 1.0, -1.0, 1.0, 0.0, -0.5]);
}

// Rules a review found no test pinned: each test below fails if its rule
// is changed as the comment says.

/// A UAV pressed against a building that is then touched by another UAV is
/// charged for the second contact too (not only for its first obstacle).
#[test]
fn a_second_obstacle_touched_during_a_contact_is_charged_too() {
    let cfg = EnvConfig { num_agents: 2, num_buildings: 1, max_small: 0, max_big: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    let b: Building = env.world().buildings[0];
    let (x, y, face) = (b.aabb.center().x, b.aabb.center().y, b.aabb.min.z);
    // UAV 0 already touches the face; UAV 1 flies at it from 1.2 m aside.
    place(&mut env, 0, Vec3::new(x, y, face - 0.42));
    place(&mut env, 1, Vec3::new(x + 1.2, y, face - 0.42));
    let mut charged = Vec::new();
    for t in 0..30 {
        let (r, ev) = step(&mut env, &[Action::Forward, Action::Left]);
        for e in ev {
            charged.push((t, e, r.clone()));
        }
    }
    let of =
        |u: usize| charged.iter().filter(|(_, e, _)| matches!(e, Event::Collision { uav, .. } if *uav == u)).count();
    assert_eq!((of(0), of(1)), (1, 1), "{charged:?}");
    let (_, e, r) = &charged[0];
    assert!(matches!(e, Event::Collision { uav: 0, with: Obstacle::Uav(1) }), "{charged:?}");
    assert!(r[0] < -9.0, "UAV 0 pays -10 for it: {r:?}");
    assert!(b.aabb.distance_squared(env.world().uavs[0].position) <= 0.44 * 0.44, "still at the wall");
}

/// `max_small` small cargo are spawned, not one more.
#[test]
fn exactly_max_small_small_cargo_spawn() {
    let cfg = EnvConfig { num_agents: 2, num_buildings: 0, max_small: 2, max_big: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    env.reset(5);
    assert_eq!(env.world().counts.spawned_small, 1);
    for u in 0..2 {
        let cube = cargo_pos(&env, CargoKind::Small);
        place(&mut env, u, cube + Vec3::new(0.0, 0.25 + 0.42, 0.0));
        let acts = if u == 0 { [H, Action::Up] } else { [Action::Up, H] };
        let (_, ev) = step(&mut env, &acts);
        assert!(ev.iter().any(|e| matches!(e, Event::SmallPickedUp { uav, .. } if *uav == u)), "{ev:?}");
        // The carrier climbs away so the next pick-up is the other UAV's.
        for _ in 0..40 {
            step(&mut env, &[Action::Up, Action::Up]);
        }
    }
    assert_eq!(env.world().counts.spawned_small, 2, "the second pick-up spawns no third");
    assert!(env.world().cargo.iter().all(|c| c.carrier != Carrier::Waiting), "nothing waits");
}

/// Rays stopped by cargo or by another UAV read [0, 0, fraction], never
/// "building".
#[test]
fn rays_tell_cargo_and_uavs_from_buildings() {
    let cfg = EnvConfig { num_agents: 2, num_buildings: 0, max_big: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    let cube = cargo_pos(&env, CargoKind::Small);
    // 2 m behind (-z of) the small cube, at its height; UAV 1 2 m to the +x.
    let me = Vec3::new(cube.x, 0.45, cube.z - 2.0);
    place(&mut env, 0, me);
    place(&mut env, 1, me + Vec3::new(2.0, 0.0, 0.0));
    let obs = env.observation(0).unwrap();
    let to_cube = (2.0 - 0.25 - 0.195) / RAY_LENGTH;
    assert_eq!(obs[0..2], [0.0, 0.0], "ray 0 (+z) meets the cube");
    assert!((obs[2] - to_cube).abs() < 1e-6, "{} vs {to_cube}", obs[2]);
    let to_uav = (2.0 - 0.42 - 0.195) / RAY_LENGTH;
    assert_eq!(obs[9..11], [0.0, 0.0], "ray 3 (+x) meets UAV 1");
    assert!((obs[11] - to_uav).abs() < 1e-5, "{} vs {to_uav}", obs[11]);
}

/// A UAV flying 0.1 m above a roof still sees the building: the cast
/// sphere (radius 0.195) clips the roof's edge.
#[test]
fn rays_see_a_building_from_just_above_its_roof() {
    let cfg = EnvConfig { num_agents: 1, num_buildings: 1, max_small: 0, max_big: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    let b = env.world().buildings[0].aabb;
    place(&mut env, 0, Vec3::new(b.center().x, b.max.y + 0.1, b.min.z - 1.5));
    let obs = env.observation(0).unwrap();
    // The sphere touches the edge when sqrt(dz^2 + 0.1^2) = 0.195.
    let expected = (1.5 - (0.195f32 * 0.195 - 0.01).sqrt()) / RAY_LENGTH;
    assert_eq!(obs[0..2], [1.0, 0.0]);
    assert!((obs[2] - expected).abs() < 1e-5, "{} vs {expected}", obs[2]);
    place(&mut env, 0, Vec3::new(b.center().x, b.max.y + 0.2, b.min.z - 1.5));
    assert_eq!(env.observation(0).unwrap()[0..3], [0.0, 1.0, 1.0], "0.2 m above, it passes over");
}

/// In the scaled view RADAR distances are divided by the map diagonal,
/// positions by half the map side.
#[test]
fn scaled_radar_divides_distances_by_the_diagonal() {
    let cfg = EnvConfig { num_agents: 2, obs_scaling: fmaac_core::ObsScaling::Scaled, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    place(&mut env, 0, Vec3::new(0.0, 5.0, 0.0));
    place(&mut env, 1, Vec3::new(3.0, 5.0, 0.0));
    let l = *env.layout();
    let radar = &env.observation(0).unwrap()[l.radar.range()];
    let diagonal = 13.0 * std::f32::consts::SQRT_2;
    assert_eq!(&radar[0..3], &[3.0 / 6.5, 5.0 / 6.5, 0.0]);
    assert!((radar[3] - 3.0 / diagonal).abs() < 1e-6, "{} vs {}", radar[3], 3.0 / diagonal);
    let w = env.world();
    let hub = (distance(w.big_hub.position, Vec3::new(0.0, 5.0, 0.0)) / diagonal, radar[7 + 6]);
    assert!((hub.0 - hub.1).abs() < 1e-6, "big hub distance {hub:?}");
}

/// RADAR's fixed part: the big hub's distance, then the small hub's, and
/// the nearest waiting cube only within 15 m.
#[test]
fn radar_reads_hub_distances_in_order_and_cargo_within_15_m() {
    let cfg = EnvConfig { num_agents: 1, num_buildings: 0, max_big: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    let cube = cargo_pos(&env, CargoKind::Small);
    let at = |env: &mut Env, p: Vec3| {
        place(env, 0, p);
        let l = *env.layout();
        env.observation(0).unwrap()[l.radar.range()].to_vec()
    };
    let me = cube + Vec3::new(0.0, 2.0, 12.0);
    let radar = at(&mut env, me);
    let w = env.world();
    let (big, small) = (distance(me, w.big_hub.position), distance(me, w.small_hub.position));
    assert!((big - small).abs() > 0.5, "the hubs are at different distances: {big} {small}");
    assert!((radar[6] - big).abs() < 1e-5 && (radar[7] - small).abs() < 1e-5, "{:?}", &radar[6..8]);
    // Floats 8-10 the nearest big cube (none), 11-13 the small one, then
    // their distances.
    assert_eq!(&radar[8..11], &[0.0; 3]);
    assert_eq!(&radar[11..14], &[cube.x, cube.y, cube.z], "12 m away: in range");
    assert!((radar[15] - distance(me, cube)).abs() < 1e-5);
    let radar = at(&mut env, cube + Vec3::new(0.0, 2.0, 15.5));
    assert_eq!(&radar[11..14], &[0.0; 3], "15.6 m away: out of range");
    assert_eq!(radar[15], 0.0);
}

/// The driving target: the nearest available cube when holding nothing,
/// the held cube's destination when carrying.
#[test]
fn the_driving_target_is_the_nearest_cube_then_the_destination() {
    let cfg = EnvConfig { num_agents: 1, num_buildings: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    let (small, big) = (cargo_pos(&env, CargoKind::Small), cargo_pos(&env, CargoKind::Big));
    let target = |env: &Env| fmaac_core::driving::target(env.world(), 0).unwrap().1;
    place(&mut env, 0, big + Vec3::new(0.0, 3.0, 0.0));
    assert_eq!(target(&env), big, "over the big cube");
    place(&mut env, 0, small + Vec3::new(0.0, 3.0, 0.0));
    assert_eq!(target(&env), small, "over the small cube");
    place(&mut env, 0, small + Vec3::new(0.0, 0.25 + 0.42, 0.0));
    let (_, ev) = step(&mut env, &[H]);
    assert!(matches!(ev[..], [Event::SmallPickedUp { .. }]), "{ev:?}");
    let held = env.world().uavs[0].holding.unwrap();
    let dest = env.world().cargo.iter().find(|c| c.id == held.cargo).unwrap().destination;
    assert_eq!(target(&env), dest, "carrying: the destination, not the cube");
}

/// `pair_drives_cube`: once paired, both holders are paid for the cube's
/// approach to its destination, so a step in which UAV 1 alone flies
/// toward the destination pays the two the same (half the approach of the
/// cube, which hangs at their midpoint); under the paper's rule UAV 1 is
/// paid for its own approach and the hovering UAV 0 for nothing.
#[test]
fn a_pair_is_paid_for_its_cubes_approach_when_the_option_is_on() {
    for on in [false, true] {
        let cfg = EnvConfig { num_agents: 2, num_buildings: 0, pair_drives_cube: on, ..EnvConfig::default() };
        let mut env = Env::new(cfg).unwrap();
        env.reset(3);
        pair_up(&mut env);
        let id = env.world().uavs[0].holding.unwrap().cargo;
        let cube = |env: &Env| *env.world().cargo.iter().find(|c| c.id == id).unwrap();
        let at = |env: &Env| (cube(env).position, env.world().uavs[0].position, env.world().uavs[1].position);
        let dest = cube(&env).destination;
        // One settling step: the holders rise to the carrying height.
        step(&mut env, &[H, H]);
        let (c0, p0, q0) = at(&env);
        let (r, ev) = step(&mut env, &[H, heading(q0, dest)]);
        assert!(ev.is_empty(), "{ev:?}");
        let (c1, p1, q1) = at(&env);
        let paid = |a: Vec3, b: Vec3| 0.5 * (distance(a, dest) - distance(b, dest));
        let expect = if on { [paid(c0, c1), paid(c0, c1)] } else { [paid(p0, p1), paid(q0, q1)] };
        for u in 0..2 {
            assert!((r[u] - expect[u]).abs() < 1e-6, "on {on}, UAV {u}: {} vs {}", r[u], expect[u]);
        }
        assert!(expect[1] > 0.0, "on {on}: UAV 1 flew toward the destination");
        if on {
            assert!(c1 != c0, "the cube follows the pair's midpoint");
        }
    }
}

/// The motor cut-off (when enabled) trips on a contact's relative speed
/// above 10 m/s: two UAVs meeting head-on at 7 m/s each (14 m/s) lose their
/// motors and sink until they choose "up"; one UAV at 7 m/s into a
/// building (7 m/s) keeps flying; with the option off nothing trips.
#[test]
fn the_motor_cut_off_trips_on_the_relative_speed_of_a_contact() {
    for cutoff in [true, false] {
        let cfg = EnvConfig {
            num_agents: 3,
            num_buildings: 1,
            max_small: 0,
            max_big: 0,
            motor_cutoff: cutoff,
            ..EnvConfig::default()
        };
        let mut env = Env::new(cfg).unwrap();
        let b = env.world().buildings[0].aabb;
        let w = env.world_mut_for_tests();
        // UAVs 0 and 1 3 m apart high above everything, at full speed
        // toward each other; UAV 2 at full speed toward the building's face.
        w.uavs[0].position = Vec3::new(-1.5, 9.0, 8.0);
        w.uavs[1].position = Vec3::new(1.5, 9.0, 8.0);
        w.uavs[0].velocity = Vec3::new(7.0, 0.0, 0.0);
        w.uavs[1].velocity = Vec3::new(-7.0, 0.0, 0.0);
        w.uavs[2].position = Vec3::new(b.center().x, b.center().y, b.min.z - 1.5);
        w.uavs[2].velocity = Vec3::new(0.0, 0.0, 7.0);
        env.refresh_for_tests();
        let mut hits = [false; 3];
        for _ in 0..40 {
            let (_, ev) = step(&mut env, &[Action::Right, Action::Left, Action::Forward]);
            for e in ev {
                if let Event::Collision { uav, .. } = e {
                    hits[uav] = true;
                }
            }
        }
        assert_eq!(hits, [true; 3], "every UAV made contact");
        let off: Vec<bool> = env.world().uavs.iter().map(|u| u.motor_off).collect();
        assert_eq!(off, [cutoff, cutoff, false], "cutoff {cutoff}");
        if cutoff {
            let y = env.world().uavs[0].position.y;
            step(&mut env, &[Action::Right, Action::Left, H]);
            assert!(env.world().uavs[0].position.y < y, "a cut motor sinks");
            step(&mut env, &[Action::Up, Action::Up, H]);
            assert!(!env.world().uavs[0].motor_off && !env.world().uavs[1].motor_off, "until up");
        }
    }
}

/// A waiting cube is not an obstacle: a UAV that already holds cargo flies
/// through the big cube on its hub, with no contact charged and no pick-up.
#[test]
fn a_holder_flies_through_a_waiting_cube() {
    let cfg = EnvConfig { num_agents: 1, num_buildings: 0, ..EnvConfig::default() };
    let mut env = Env::new(cfg).unwrap();
    let small = cargo_pos(&env, CargoKind::Small);
    place(&mut env, 0, small + Vec3::new(0.0, 0.25 + 0.42, 0.0));
    step(&mut env, &[H]);
    assert!(env.world().uavs[0].holding.is_some());
    let big = cargo_pos(&env, CargoKind::Big);
    // Level with the cube's centre, 2 m on its -x side, flying +x through it.
    place(&mut env, 0, Vec3::new(big.x - 2.0, 1.0, big.z));
    let mut events = Vec::new();
    for _ in 0..40 {
        events.extend(step(&mut env, &[Action::Right]).1);
    }
    assert!(env.world().uavs[0].position.x > big.x + 1.0, "through and past it");
    let touched = |e: &Event| matches!(e, Event::Collision { .. } | Event::BigFirstHolder { .. });
    assert!(!events.iter().any(touched), "{events:?}");
    assert_eq!(cargo_pos(&env, CargoKind::Big), big);
}
