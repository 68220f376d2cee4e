//! Physical contact: push UAVs out of buildings, each other and the floor,
//! and report the contacts that begin this step.

use alloc::vec::Vec;

use crate::geometry::sphere_box_push;
use crate::math::{Real, Vec3, sqrt};
use crate::params::{CARRY_MIN_HEIGHT, CONTACT_SKIN, UAV_RADIUS};
use crate::world::{Building, Uav};

/// What a UAV touched.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Obstacle {
    /// The building with this index.
    Building(usize),
    /// The UAV with this index.
    Uav(usize),
}

/// Removes the part of `v` that moves along `-n` (into the obstacle).
#[inline]
fn stop_into(v: &mut Vec3, n: Vec3) {
    let into = v.dot(n);
    if into < 0.0 {
        *v -= n * into;
    }
}

/// Resolves overlaps in one pass: UAV pairs, then buildings, then the floor
/// and the optional arena square `[-bound, bound]` on x and z.
///
/// Each overlap is removed by moving the UAV out along the contact normal,
/// and the velocity component into the obstacle is removed.
pub fn resolve(uavs: &mut [Uav], buildings: &[Building], arena: Option<(Real, Real)>) {
    let n = uavs.len();
    let min_gap = 2.0 * UAV_RADIUS;
    for a in 0..n {
        for b in a + 1..n {
            let d = uavs[b].position - uavs[a].position;
            let d2 = d.dot(d);
            if d2 >= min_gap * min_gap {
                continue;
            }
            let dist = sqrt(d2);
            // Coincident centres: separate along +x, a fixed and fair choice.
            let normal = if dist > 0.0 { d / dist } else { Vec3::X };
            let half = (min_gap - dist) * 0.5;
            uavs[a].position -= normal * half;
            uavs[b].position += normal * half;
            stop_into(&mut uavs[a].velocity, -normal);
            stop_into(&mut uavs[b].velocity, normal);
        }
    }
    for uav in uavs.iter_mut() {
        for b in buildings {
            if let Some((normal, depth)) = sphere_box_push(uav.position, UAV_RADIUS, &b.aabb) {
                uav.position += normal * depth;
                stop_into(&mut uav.velocity, normal);
            }
        }
        let floor = if uav.holding.is_some() { CARRY_MIN_HEIGHT } else { UAV_RADIUS };
        if uav.position.y < floor {
            uav.position.y = floor;
            stop_into(&mut uav.velocity, Vec3::Y);
        }
        if let Some((lo, hi)) = arena {
            for (p, v) in [(&mut uav.position.x, &mut uav.velocity.x), (&mut uav.position.z, &mut uav.velocity.z)] {
                if *p < lo {
                    *p = lo;
                    *v = v.max(0.0);
                } else if *p > hi {
                    *p = hi;
                    *v = v.min(0.0);
                }
            }
        }
    }
}

/// Tracks which contacts exist, to charge each one once when it begins.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ContactTracker {
    previous: Vec<(usize, Obstacle)>,
    current: Vec<(usize, Obstacle)>,
}

impl ContactTracker {
    /// Every contact it remembers, of the previous step and this one.
    pub fn all(&self) -> impl Iterator<Item = &(usize, Obstacle)> {
        self.previous.iter().chain(&self.current)
    }

    /// Forgets all contacts (a new episode).
    pub fn clear(&mut self) {
        self.previous.clear();
        self.current.clear();
    }

    /// Finds the contacts of this step (gap under [`CONTACT_SKIN`]) and
    /// calls `begun(uav, obstacle)` for each one that did not exist in the
    /// previous step. A UAV-UAV contact is reported for both UAVs.
    pub fn update(&mut self, uavs: &[Uav], buildings: &[Building], mut begun: impl FnMut(usize, Obstacle)) {
        core::mem::swap(&mut self.previous, &mut self.current);
        self.current.clear();
        let reach = UAV_RADIUS + CONTACT_SKIN;
        let pair_reach = 2.0 * UAV_RADIUS + CONTACT_SKIN;
        for (a, ua) in uavs.iter().enumerate() {
            for (j, b) in buildings.iter().enumerate() {
                if b.aabb.distance_squared(ua.position) <= reach * reach {
                    self.current.push((a, Obstacle::Building(j)));
                }
            }
            for (b, ub) in uavs.iter().enumerate() {
                if a != b && ua.position.distance_squared(ub.position) <= pair_reach * pair_reach {
                    self.current.push((a, Obstacle::Uav(b)));
                }
            }
        }
        // Both lists are built in sorted order, so a merge finds new ones.
        let mut p = 0;
        for &c in &self.current {
            while p < self.previous.len() && self.previous[p] < c {
                p += 1;
            }
            if self.previous.get(p) != Some(&c) {
                begun(c.0, c.1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Aabb;
    use crate::world::Cell;

    fn uav(x: Real, y: Real, z: Real, vx: Real) -> Uav {
        Uav { position: Vec3::new(x, y, z), velocity: Vec3::new(vx, 0.0, 0.0), holding: None, motor_off: false }
    }

    fn building() -> Building {
        let aabb = Aabb::from_center(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.5, 1.0, 0.5));
        Building { cell: Cell { i: 6, k: 6 }, aabb }
    }

    #[test]
    fn pushed_out_of_a_building_and_stopped() {
        let mut uavs = [uav(-0.8, 1.0, 0.0, 3.0)];
        resolve(&mut uavs, &[building()], None);
        assert!((uavs[0].position.x + 0.92).abs() < 1e-6);
        assert_eq!(uavs[0].velocity.x, 0.0);
    }

    #[test]
    fn overlapping_uavs_split_the_overlap() {
        let mut uavs = [uav(0.0, 3.0, 0.0, 1.0), uav(0.5, 3.0, 0.0, -1.0)];
        resolve(&mut uavs, &[], None);
        assert!((uavs[0].position.x + 0.17).abs() < 1e-6 && (uavs[1].position.x - 0.67).abs() < 1e-6);
        assert_eq!((uavs[0].velocity.x, uavs[1].velocity.x), (0.0, 0.0));
    }

    #[test]
    fn floor_and_carry_height() {
        let mut uavs = [uav(0.0, 0.1, 0.0, 0.0), uav(3.0, 0.5, 0.0, 0.0)];
        uavs[1].holding =
            Some(crate::world::Hold { kind: crate::world::CargoKind::Small, cargo: crate::world::CargoId(0) });
        resolve(&mut uavs, &[], Some((-1.0, 1.0)));
        assert_eq!(uavs[0].position.y, UAV_RADIUS);
        assert_eq!(uavs[1].position.y, CARRY_MIN_HEIGHT);
        assert_eq!(uavs[1].position.x, 1.0);
    }

    #[test]
    fn a_contact_is_reported_once() {
        let mut t = ContactTracker::default();
        let uavs = [uav(-0.92, 1.0, 0.0, 0.0), uav(5.0, 3.0, 0.0, 0.0), uav(5.84, 3.0, 0.0, 0.0)];
        let mut seen = Vec::new();
        for _ in 0..3 {
            t.update(&uavs, &[building()], |u, o| seen.push((u, o)));
        }
        assert_eq!(seen, [(0, Obstacle::Building(0)), (1, Obstacle::Uav(2)), (2, Obstacle::Uav(1))]);
        // Leaving and coming back counts again.
        t.update(&[uav(-3.0, 1.0, 0.0, 0.0)], &[building()], |_, _| panic!("no contact"));
        t.update(&uavs[..1], &[building()], |u, o| seen.push((u, o)));
        assert_eq!(seen.len(), 4);
    }
}
