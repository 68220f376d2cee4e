//! The driving reward: 0.5 x (d_prev - d_now) toward the current target.
//!
//! The target is the destination of the held cargo or, holding nothing, the
//! nearest cargo available for pick-up (the paper's rule). **Deviations**:
//! the distance is measured after this step's move, so the reward pays for
//! this step's motion; and when the target changes (pick-up, delivery, drop,
//! another cargo becoming nearer) the step pays nothing and `d_prev`
//! restarts, so no spurious jump is paid. One training lever, off by
//! default, changes what it measures ([`Rule`]): with
//! [`EnvConfig::pair_drives_cube`] the two holders of a big cube are paid
//! for the cube's distance to the destination, not their own.

use alloc::vec::Vec;

use crate::config::EnvConfig;
use crate::math::{Real, Vec3, distance};
use crate::params::DRIVING_GAIN;
use crate::world::{CargoId, Carrier, World};

/// What the driving reward measures: the paper's, or with the training
/// lever of [`EnvConfig`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Rule {
    /// [`EnvConfig::pair_drives_cube`].
    pub pair_drives_cube: bool,
}

impl Rule {
    /// The rule a config asks for.
    pub fn for_config(cfg: &EnvConfig) -> Self {
        Self { pair_drives_cube: cfg.pair_drives_cube }
    }
}

/// Why a UAV flies to its target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Role {
    /// Holding nothing: the nearest cargo it can take hold of.
    PickUp,
    /// Holding: the cargo's destination.
    Deliver,
}

/// Identity of a target: which cargo, and why.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
struct TargetKey {
    cargo: CargoId,
    role: Role,
}

/// The target point of UAV `u`, if it has one, and why.
pub fn target(world: &World, u: usize) -> Option<(Role, Vec3)> {
    target_of(world, u).map(|(k, p)| (k.role, p))
}

fn target_of(world: &World, u: usize) -> Option<(TargetKey, Vec3)> {
    let uav = &world.uavs[u];
    if let Some(h) = uav.holding {
        let c = &world.cargo[world.cargo_index(h.cargo)?];
        return Some((TargetKey { cargo: c.id, role: Role::Deliver }, c.destination));
    }
    let mut best: Option<(Real, TargetKey, Vec3)> = None;
    for c in world.cargo.iter().filter(|c| c.is_available()) {
        let d = distance(uav.position, c.position);
        if best.is_none_or(|(bd, ..)| d < bd) {
            best = Some((d, TargetKey { cargo: c.id, role: Role::PickUp }, c.position));
        }
    }
    best.map(|(_, k, p)| (k, p))
}

/// What the driving reward measures for UAV `u`: its target, whether the
/// distance is the pair's cube's (under [`Rule::pair_drives_cube`]) rather
/// than the UAV's own, and that distance. The flag is part of the target's
/// identity, so pairing restarts `d_prev` instead of paying the jump from
/// the holder's distance to the cube's.
fn measured(world: &World, u: usize, rule: Rule) -> Option<(TargetKey, bool, Real)> {
    let (key, point) = target_of(world, u)?;
    let pair_cube = if rule.pair_drives_cube && key.role == Role::Deliver {
        world
            .cargo_index(key.cargo)
            .map(|i| &world.cargo[i])
            .filter(|c| matches!(c.carrier, Carrier::Pair(..)))
            .map(|c| c.position)
    } else {
        None
    };
    let from = pair_cube.unwrap_or(world.uavs[u].position);
    Some((key, pair_cube.is_some(), distance(from, point)))
}

/// Per-UAV memory of the previous target and distance.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct DrivingReward {
    previous: Vec<Option<(TargetKey, bool, Real)>>,
    rule: Rule,
}

impl DrivingReward {
    /// How many UAVs' targets it remembers.
    pub fn previous_len(&self) -> usize {
        self.previous.len()
    }

    /// The rule it follows.
    pub fn rule(&self) -> Rule {
        self.rule
    }

    /// Remembers every UAV's current target and distance (episode start).
    pub fn reset(&mut self, world: &World, rule: Rule) {
        self.rule = rule;
        self.previous.clear();
        for u in 0..world.uavs.len() {
            self.previous.push(measured(world, u, rule));
        }
    }

    /// Adds this step's driving reward to `rewards` and remembers the new
    /// targets.
    pub fn step(&mut self, world: &World, rewards: &mut [Real]) {
        for (u, prev) in self.previous.iter_mut().enumerate() {
            let now = measured(world, u, self.rule);
            if let (Some((k0, c0, d0)), Some((k1, c1, d1))) = (*prev, now)
                && (k0, c0) == (k1, c1)
            {
                rewards[u] += DRIVING_GAIN * (d0 - d1);
            }
            *prev = now;
        }
    }
}
