//! RADAR: other UAVs nearest first, the hubs, the nearest waiting cargo and
//! the destination of the held cargo.

use alloc::vec::Vec;

use super::{Scale, cargo_one_hot};
use crate::math::{Real, Vec3, distance};
use crate::params::RADAR_CARGO_RANGE;
use crate::world::{CargoKind, World};

fn put(out: &mut [Real], at: &mut usize, values: &[Real]) {
    out[*at..*at + values.len()].copy_from_slice(values);
    *at += values.len();
}

/// A point in the observation's units.
pub(super) fn point(p: Vec3, scale: &Scale) -> [Real; 3] {
    let p = p / scale.position;
    [p.x, p.y, p.z]
}

/// Writes `7 slots + 20` floats:
/// - per slot, nearest other UAV first: position (3), distance (1), cargo
///   one-hot (3); empty slots are zeros (**deviation**: the original used a
///   fixed tag order; nearest-first lets one actor drive any team size);
/// - big hub position (3), small hub position (3), distances to both (2);
/// - nearest available big and small cargo positions (6) and distances (2),
///   zeros for a kind with none within 15 m (**deviation**: the original
///   compared the small distance against the big one);
/// - holding: destination position (3) and distance (1), else zeros.
pub(super) fn write(
    world: &World,
    frame: &super::Frame,
    slots: usize,
    u: usize,
    scale: &Scale,
    out: &mut [Real],
    neighbours: &mut Vec<(Real, usize)>,
) {
    out.fill(0.0);
    let me = world.uavs[u].position;
    neighbours.clear();
    let n = world.uavs.len();
    let row = &frame.distances[u * n..(u + 1) * n];
    neighbours.extend(row.iter().enumerate().filter(|&(j, _)| j != u).map(|(j, &(d, _))| (d, j)));
    neighbours.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut at = 0;
    for slot in 0..slots {
        match neighbours.get(slot) {
            Some(&(_, j)) => {
                put(out, &mut at, &frame.positions[j]);
                put(out, &mut at, &[row[j].1]);
                put(out, &mut at, &cargo_one_hot(world.uavs[j].holding.map(|h| h.kind)));
            }
            None => at += super::RADAR_SLOT_LEN,
        }
    }
    let (big_hub, small_hub) = (world.big_hub.position, world.small_hub.position);
    put(out, &mut at, &frame.hubs[0]);
    put(out, &mut at, &frame.hubs[1]);
    put(out, &mut at, &[distance(me, big_hub) / scale.distance, distance(me, small_hub) / scale.distance]);

    let nearest = |kind| {
        world
            .cargo
            .iter()
            .zip(&frame.cargo)
            .filter(|(c, _)| c.kind == kind && c.is_available())
            .map(|(c, p)| (distance(me, c.position), p))
            .filter(|&(d, _)| d <= RADAR_CARGO_RANGE)
            .min_by(|a, b| a.0.total_cmp(&b.0))
    };
    let (big, small) = (nearest(CargoKind::Big), nearest(CargoKind::Small));
    for found in [big, small] {
        match found {
            Some((_, p)) => put(out, &mut at, p),
            None => at += 3,
        }
    }
    for found in [big, small] {
        put(out, &mut at, &[found.map_or(0.0, |(d, _)| d / scale.distance)]);
    }
    let shown = world.uavs[u].holding.and_then(|h| world.cargo_index(h.cargo)).map(|i| world.cargo[i].destination);
    if let Some(p) = shown {
        put(out, &mut at, &point(p, scale));
        put(out, &mut at, &[distance(me, p) / scale.distance]);
    }
}
