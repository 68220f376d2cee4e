//! INS: own position, own velocity and the held-cargo one-hot.

use super::{Scale, cargo_one_hot};
use crate::math::Real;
use crate::world::World;

/// Writes 9 floats: position (3, already divided by the scale: `position`),
/// velocity (3), one-hot none/small/big (3).
pub fn write(world: &World, u: usize, position: [Real; 3], scale: &Scale, out: &mut [Real]) {
    let uav = &world.uavs[u];
    let v = uav.velocity / scale.velocity;
    out[..6].copy_from_slice(&[position[0], position[1], position[2], v.x, v.y, v.z]);
    out[6..9].copy_from_slice(&cargo_one_hot(uav.holding.map(|h| h.kind)));
}
