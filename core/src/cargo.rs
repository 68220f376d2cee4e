//! The cargo rules: spawning, hanging, pick-ups, deliveries and drops, with
//! their rewards (the paper's Table 3).

use alloc::vec::Vec;

use crate::config::EnvConfig;
use crate::event::Event;
use crate::geometry::Aabb;
use crate::math::{Real, Vec3, distance};
use crate::params::{
    BIG_TETHER, CONTACT_SKIN, HANG_DEPTH, HANG_MIN_Y, PAD_TRIGGER_HEIGHT, R_BIG_DELIVERY, R_BIG_FIRST, R_BIG_LONE_DROP,
    R_BIG_PAIR_DROP, R_BIG_PARTNER_JOINED, R_BIG_SECOND, R_SMALL_DELIVERY, R_SMALL_PICKUP, UAV_RADIUS,
};
use crate::rng::EnvRng;
use crate::world::{Cargo, CargoId, CargoKind, Carrier, Hold, World};

/// Puts a new cargo of `kind` on its hub with a random destination cell
/// (any cell without hub or building; destinations may repeat).
pub fn spawn_cargo(world: &mut World, kind: CargoKind, rng: &mut EnvRng) {
    let hub = world.hub(kind).cell;
    let cell = world.free_cells.get(rng.below(world.free_cells.len())).copied().unwrap_or(hub);
    let id = CargoId(world.next_cargo_id);
    world.next_cargo_id += 1;
    match kind {
        CargoKind::Small => world.counts.spawned_small += 1,
        CargoKind::Big => world.counts.spawned_big += 1,
    }
    let position = world.resting_position(kind);
    world.cargo.push(Cargo { id, kind, position, destination: cell.center(world.map_size), carrier: Carrier::Waiting });
}

/// Where a held cube hangs below the point `above`.
fn hang_below(above: Vec3) -> Vec3 {
    Vec3::new(above.x, (above.y - HANG_DEPTH).max(HANG_MIN_Y), above.z)
}

/// Whether a hanging cube touches the trigger volume of its destination pad.
fn touches_pad(c: &Cargo) -> bool {
    let half_pad = c.kind.pad_side() * 0.5;
    let pad = Aabb {
        min: Vec3::new(c.destination.x - half_pad, 0.0, c.destination.z - half_pad),
        max: Vec3::new(c.destination.x + half_pad, PAD_TRIGGER_HEIGHT, c.destination.z + half_pad),
    };
    c.aabb().intersects(&pad)
}

/// Runs the cargo rules for one step, after the UAVs have moved.
///
/// Order: held cubes follow their carriers; stray holders and separated
/// pairs drop; hanging cubes on their pads are delivered; then each UAV
/// that holds nothing, in index order, takes hold of the first available
/// cargo it touches. Rewards are added to `rewards` (one per UAV).
pub fn step(world: &mut World, cfg: &EnvConfig, rng: &mut EnvRng, rewards: &mut [Real], events: &mut Vec<Event>) {
    follow_carriers(world);
    drops(world, rewards, events);
    deliveries(world, rewards, events);
    pickups(world, cfg, rng, rewards, events);
}

fn follow_carriers(world: &mut World) {
    for c in world.cargo.iter_mut() {
        match c.carrier {
            Carrier::One(a) if c.kind == CargoKind::Small => c.position = hang_below(world.uavs[a].position),
            Carrier::Pair(a, b) => c.position = hang_below((world.uavs[a].position + world.uavs[b].position) * 0.5),
            _ => {}
        }
    }
}

fn drops(world: &mut World, rewards: &mut [Real], events: &mut Vec<Event>) {
    let big_rest = world.resting_position(CargoKind::Big);
    for c in world.cargo.iter_mut().filter(|c| c.kind == CargoKind::Big) {
        match c.carrier {
            Carrier::One(a) if distance(world.uavs[a].position, c.position) > BIG_TETHER => {
                c.carrier = Carrier::Waiting;
                world.uavs[a].holding = None;
                rewards[a] += R_BIG_LONE_DROP;
                events.push(Event::LoneDrop { uav: a, cargo: c.id });
            }
            Carrier::Pair(a, b) if distance(world.uavs[a].position, world.uavs[b].position) > BIG_TETHER => {
                c.carrier = Carrier::Waiting;
                c.position = big_rest;
                world.uavs[a].holding = None;
                world.uavs[b].holding = None;
                rewards[a] += R_BIG_PAIR_DROP;
                rewards[b] += R_BIG_PAIR_DROP;
                events.push(Event::PairDrop { first: a, second: b, cargo: c.id });
            }
            _ => {}
        }
    }
}

fn deliveries(world: &mut World, rewards: &mut [Real], events: &mut Vec<Event>) {
    let (uavs, counts) = (&mut world.uavs, &mut world.counts);
    world.cargo.retain(|c| {
        let delivered = match (c.kind, c.carrier) {
            (CargoKind::Small, Carrier::One(a)) if touches_pad(c) => {
                uavs[a].holding = None;
                rewards[a] += R_SMALL_DELIVERY;
                counts.delivered_small += 1;
                events.push(Event::SmallDelivered { uav: a, cargo: c.id });
                true
            }
            (CargoKind::Big, Carrier::Pair(a, b)) if touches_pad(c) => {
                uavs[a].holding = None;
                uavs[b].holding = None;
                rewards[a] += R_BIG_DELIVERY;
                rewards[b] += R_BIG_DELIVERY;
                counts.delivered_big += 1;
                events.push(Event::BigDelivered { first: a, second: b, cargo: c.id });
                true
            }
            _ => false,
        };
        !delivered
    });
}

fn pickups(world: &mut World, cfg: &EnvConfig, rng: &mut EnvRng, rewards: &mut [Real], events: &mut Vec<Event>) {
    let reach = UAV_RADIUS + CONTACT_SKIN;
    for u in 0..world.uavs.len() {
        if world.uavs[u].holding.is_some() {
            continue;
        }
        let p = world.uavs[u].position;
        let touched = world.cargo.iter().position(|c| {
            c.is_available() && c.carrier != Carrier::One(u) && c.aabb().distance_squared(p) <= reach * reach
        });
        let Some(i) = touched else { continue };
        let (id, kind, carrier) = (world.cargo[i].id, world.cargo[i].kind, world.cargo[i].carrier);
        world.uavs[u].holding = Some(Hold { kind, cargo: id });
        match (kind, carrier) {
            (CargoKind::Small, _) => {
                world.cargo[i].carrier = Carrier::One(u);
                rewards[u] += R_SMALL_PICKUP;
                events.push(Event::SmallPickedUp { uav: u, cargo: id });
                if world.counts.spawned_small < cfg.max_small {
                    spawn_cargo(world, CargoKind::Small, rng);
                }
            }
            (CargoKind::Big, Carrier::One(first)) => {
                world.cargo[i].carrier = Carrier::Pair(first, u);
                rewards[u] += R_BIG_SECOND;
                rewards[first] += R_BIG_PARTNER_JOINED;
                events.push(Event::BigPaired { first, second: u, cargo: id });
                if world.counts.spawned_big < cfg.max_big {
                    spawn_cargo(world, CargoKind::Big, rng);
                }
            }
            (CargoKind::Big, _) => {
                world.cargo[i].carrier = Carrier::One(u);
                rewards[u] += R_BIG_FIRST;
                events.push(Event::BigFirstHolder { uav: u, cargo: id });
            }
        }
    }
}
