//! INS: own position, own velocity and the held-cargo one-hot.

use super::{Scale, cargo_one_hot};
use crate::math::Real;
use crate::world::World;

/// Writes 9 floats: position (3), velocity (3), one-hot none/small/big (3).
pub fn write(world: &World, u: usize, scale: &Scale, out: &mut [Real]) {
    let uav = &world.uavs[u];
    let p = uav.position / scale.position;
    let v = uav.velocity / scale.velocity;
    out[..6].copy_from_slice(&[p.x, p.y, p.z, v.x, v.y, v.z]);
    out[6..9].copy_from_slice(&cargo_one_hot(uav.holding.map(|h| h.kind)));
}
