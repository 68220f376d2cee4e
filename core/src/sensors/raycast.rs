//! Ray-cast sensor: 9 horizontal sphere casts fixed in the world frame.

use core::f32::consts::FRAC_1_SQRT_2 as S;

use crate::geometry::{Aabb, sphere_cast_box, sphere_cast_sphere};
use crate::math::{Real, Vec3};
use crate::params::{RAY_LENGTH, RAY_RADIUS, UAV_RADIUS};
use crate::world::World;

/// Directions (cos a, 0, sin a) for the angles of
/// [`RAY_ANGLES_DEG`](crate::params::RAY_ANGLES_DEG): 90, 45, 135, 0, 180,
/// -45, 225, -90, 270 degrees. The last two coincide, as in the original.
pub const RAY_DIRECTIONS: [Vec3; 9] = [
    Vec3::new(0.0, 0.0, 1.0),
    Vec3::new(S, 0.0, S),
    Vec3::new(-S, 0.0, S),
    Vec3::new(1.0, 0.0, 0.0),
    Vec3::new(-1.0, 0.0, 0.0),
    Vec3::new(S, 0.0, -S),
    Vec3::new(-S, 0.0, -S),
    Vec3::new(0.0, 0.0, -1.0),
    Vec3::new(0.0, 0.0, -1.0),
];

/// Distinct directions: the ninth repeats the eighth.
const UNIQUE: usize = 8;

/// What stopped a ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayHit {
    /// A building.
    Building,
    /// Another UAV or a cargo cube.
    Other,
}

/// Horizontal distance from `p` to the footprint of `b`.
fn footprint_distance_squared(p: Vec3, b: &Aabb) -> Real {
    let dx = (b.min.x - p.x).max(p.x - b.max.x).max(0.0);
    let dz = (b.min.z - p.z).max(p.z - b.max.z).max(0.0);
    dx * dx + dz * dz
}

/// Calls `visit` with every obstacle UAV `u`'s rays could reach, as a
/// closure that casts one direction against it.
fn for_each_candidate(world: &World, u: usize, mut visit: impl FnMut(RayHit, &dyn Fn(Vec3) -> Option<Real>)) {
    let o = world.uavs[u].position;
    let reach = RAY_LENGTH + RAY_RADIUS;
    let boxes = world
        .buildings
        .iter()
        .map(|b| (RayHit::Building, b.aabb))
        .chain(world.cargo.iter().map(|c| (RayHit::Other, c.aabb())));
    for (kind, b) in boxes {
        let near_height = o.y > b.min.y - RAY_RADIUS && o.y < b.max.y + RAY_RADIUS;
        if near_height && footprint_distance_squared(o, &b) <= reach * reach {
            visit(kind, &|d| sphere_cast_box(o, d, RAY_RADIUS, RAY_LENGTH, &b));
        }
    }
    let sphere_reach = reach + UAV_RADIUS;
    for (j, other) in world.uavs.iter().enumerate() {
        let c = other.position;
        let (dx, dz) = (c.x - o.x, c.z - o.z);
        if j != u && (c.y - o.y).abs() < RAY_RADIUS + UAV_RADIUS && dx * dx + dz * dz <= sphere_reach * sphere_reach {
            visit(RayHit::Other, &|d| sphere_cast_sphere(o, d, RAY_RADIUS, RAY_LENGTH, c, UAV_RADIUS));
        }
    }
}

/// The first obstacle a ray of UAV `u` along `dir` meets, and how far its
/// sphere travels first (m).
pub fn cast_ray(world: &World, u: usize, dir: Vec3) -> Option<(RayHit, Real)> {
    let mut best: Option<(RayHit, Real)> = None;
    for_each_candidate(world, u, |kind, cast| {
        if let Some(t) = cast(dir)
            && best.is_none_or(|(_, bt)| t < bt)
        {
            best = Some((kind, t));
        }
    });
    best
}

/// Writes 27 floats: per ray [hit a building, hit nothing, distance / 3.25].
pub fn write(world: &World, u: usize, out: &mut [Real]) {
    let mut best: [Option<(RayHit, Real)>; UNIQUE] = [None; UNIQUE];
    for_each_candidate(world, u, |kind, cast| {
        for (slot, dir) in best.iter_mut().zip(&RAY_DIRECTIONS[..UNIQUE]) {
            if let Some(t) = cast(*dir)
                && slot.is_none_or(|(_, bt)| t < bt)
            {
                *slot = Some((kind, t));
            }
        }
    });
    for (r, chunk) in out.chunks_exact_mut(3).enumerate() {
        let hit = best[r.min(UNIQUE - 1)];
        chunk.copy_from_slice(&match hit {
            None => [0.0, 1.0, 1.0],
            Some((RayHit::Building, t)) => [1.0, 0.0, t / RAY_LENGTH],
            Some((RayHit::Other, t)) => [0.0, 0.0, t / RAY_LENGTH],
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::RAY_ANGLES_DEG;

    #[test]
    fn directions_match_the_angles() {
        for (d, a) in RAY_DIRECTIONS.iter().zip(RAY_ANGLES_DEG) {
            let rad = a.to_radians();
            assert!((d.x - libm::cosf(rad)).abs() < 1e-6 && (d.z - libm::sinf(rad)).abs() < 1e-6, "{a}");
        }
    }
}
