//! The driving reward: 0.5 x (d_prev - d_now) toward the current target.
//!
//! The target is the destination of the held cargo or, holding nothing, the
//! nearest cargo available for pick-up (the paper's rule). **Deviations**:
//! the distance is measured after this step's move, so the reward pays for
//! this step's motion; and when the target changes (pick-up, delivery, drop,
//! another cargo becoming nearer) the step pays nothing and `d_prev`
//! restarts, so no spurious jump is paid. With
//! [`EnvConfig::lone_holder_waits`](crate::EnvConfig::lone_holder_waits) a
//! big cube's lone first holder is drawn to the cube, not its destination,
//! until a partner joins.

use alloc::vec::Vec;

use crate::math::{Real, Vec3, distance};
use crate::params::DRIVING_GAIN;
use crate::world::{CargoId, CargoKind, Carrier, World};

/// Identity of a target: which cargo, and whether it is being delivered.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct TargetKey {
    cargo: CargoId,
    delivering: bool,
}

/// The target point of UAV `u`, if it has one; `lone_holder_waits` as in
/// [`EnvConfig`](crate::EnvConfig::lone_holder_waits).
pub fn target(world: &World, u: usize, lone_holder_waits: bool) -> Option<Vec3> {
    target_of(world, u, lone_holder_waits).map(|(_, p)| p)
}

fn target_of(world: &World, u: usize, lone_holder_waits: bool) -> Option<(TargetKey, Vec3)> {
    let uav = &world.uavs[u];
    if let Some(h) = uav.holding {
        let c = &world.cargo[world.cargo_index(h.cargo)?];
        // A lone holder cannot move the cube: with the option it stays by
        // it. The key says "not delivering", so pairing restarts d_prev.
        if lone_holder_waits && matches!(c.carrier, Carrier::One(_)) && h.kind == CargoKind::Big {
            return Some((TargetKey { cargo: c.id, delivering: false }, c.position));
        }
        return Some((TargetKey { cargo: c.id, delivering: true }, c.destination));
    }
    let mut best: Option<(Real, TargetKey, Vec3)> = None;
    for c in world.cargo.iter().filter(|c| c.is_available()) {
        let d = distance(uav.position, c.position);
        if best.is_none_or(|(bd, ..)| d < bd) {
            best = Some((d, TargetKey { cargo: c.id, delivering: false }, c.position));
        }
    }
    best.map(|(_, k, p)| (k, p))
}

/// Per-UAV memory of the previous target and distance.
#[derive(Clone, Debug, Default)]
pub struct DrivingReward {
    previous: Vec<Option<(TargetKey, Real)>>,
    lone_holder_waits: bool,
}

impl DrivingReward {
    /// Remembers every UAV's current target and distance (episode start).
    pub fn reset(&mut self, world: &World, lone_holder_waits: bool) {
        self.lone_holder_waits = lone_holder_waits;
        self.previous.clear();
        for u in 0..world.uavs.len() {
            self.previous
                .push(target_of(world, u, lone_holder_waits).map(|(k, p)| (k, distance(world.uavs[u].position, p))));
        }
    }

    /// Adds this step's driving reward to `rewards` and remembers the new
    /// targets.
    pub fn step(&mut self, world: &World, rewards: &mut [Real]) {
        for (u, prev) in self.previous.iter_mut().enumerate() {
            let now =
                target_of(world, u, self.lone_holder_waits).map(|(k, p)| (k, distance(world.uavs[u].position, p)));
            if let (Some((k0, d0)), Some((k1, d1))) = (*prev, now)
                && k0 == k1
            {
                rewards[u] += DRIVING_GAIN * (d0 - d1);
            }
            *prev = now;
        }
    }
}
