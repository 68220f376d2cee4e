//! The driving reward: 0.5 x (d_prev - d_now) toward the current target.
//!
//! The target is the destination of the held cargo or, holding nothing, the
//! nearest cargo available for pick-up (the paper's rule). **Deviations**:
//! the distance is measured after this step's move, so the reward pays for
//! this step's motion; and when the target changes (pick-up, delivery, drop,
//! another cargo becoming nearer) the step pays nothing and `d_prev`
//! restarts, so no spurious jump is paid. Four training levers, all off by
//! default, change what it measures ([`Rule`]): with
//! [`EnvConfig::lone_holder_waits`] a big cube's lone first holder is drawn
//! to the cube, not its destination, until a partner joins; with
//! [`EnvConfig::partner_call`] the free UAV nearest to such a cube is drawn
//! to it, whatever cargo is nearer; with [`EnvConfig::assigned_targets`]
//! each cube that wants a UAV draws one free UAV, matched greedily nearest
//! pair first, and the free UAVs left over have no target; with
//! [`EnvConfig::pair_drives_cube`] the two holders of a big cube are paid
//! for the cube's distance to the destination, not their own.

use alloc::vec::Vec;

use crate::config::EnvConfig;
use crate::math::{Real, Vec3, distance};
use crate::params::DRIVING_GAIN;
use crate::world::{CargoId, CargoKind, Carrier, World};

/// Which targets the driving reward uses: the paper's, or with the two
/// training levers of [`EnvConfig`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Rule {
    /// [`EnvConfig::lone_holder_waits`].
    pub lone_holder_waits: bool,
    /// [`EnvConfig::partner_call`].
    pub partner_call: bool,
    /// [`EnvConfig::assigned_targets`].
    pub assigned: bool,
    /// [`EnvConfig::pair_drives_cube`].
    pub pair_drives_cube: bool,
}

impl Rule {
    /// The rule a config asks for.
    pub fn for_config(cfg: &EnvConfig) -> Self {
        Self {
            lone_holder_waits: cfg.lone_holder_waits,
            partner_call: cfg.partner_call,
            assigned: cfg.assigned_targets,
            pair_drives_cube: cfg.pair_drives_cube,
        }
    }

    /// The rule the RADAR's destination slot shows, for a config with a
    /// lever that changes that slot (the call or the assignment); `None`
    /// under the paper's RADAR.
    pub fn shown(cfg: &EnvConfig) -> Option<Self> {
        cfg.shows_driving_target().then(|| Self::for_config(cfg))
    }

    /// Whether the destination slot shows a target of this role: every
    /// role but a plain pick-up under the call, every role under the
    /// assignment (where a free UAV's target says that it is the one to go).
    pub fn shows(&self, role: Role) -> bool {
        self.assigned || role != Role::PickUp
    }
}

/// Why a UAV flies to its target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Role {
    /// Holding nothing: the nearest cargo it can take hold of (or, with
    /// [`EnvConfig::assigned_targets`], the waiting cube it is matched to).
    PickUp,
    /// Holding nothing, called ([`EnvConfig::partner_call`]) or matched
    /// ([`EnvConfig::assigned_targets`]): a lone holder's big cube, to join
    /// it.
    Join,
    /// A lone big holder that waits by its cube
    /// ([`EnvConfig::lone_holder_waits`]).
    Wait,
    /// Holding: the cargo's destination.
    Deliver,
}

/// Identity of a target: which cargo, and why.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
struct TargetKey {
    cargo: CargoId,
    role: Role,
}

/// The target point of UAV `u` under `rule`, if it has one, and why.
pub fn target(world: &World, u: usize, rule: Rule) -> Option<(Role, Vec3)> {
    target_of(world, u, rule).map(|(k, p)| (k.role, p))
}

fn target_of(world: &World, u: usize, rule: Rule) -> Option<(TargetKey, Vec3)> {
    let uav = &world.uavs[u];
    if let Some(h) = uav.holding {
        let c = &world.cargo[world.cargo_index(h.cargo)?];
        // A lone holder cannot move the cube: with the option it stays by
        // it. The key's role changes on pairing, so d_prev restarts.
        if rule.lone_holder_waits && matches!(c.carrier, Carrier::One(_)) && h.kind == CargoKind::Big {
            return Some((TargetKey { cargo: c.id, role: Role::Wait }, c.position));
        }
        return Some((TargetKey { cargo: c.id, role: Role::Deliver }, c.destination));
    }
    if rule.assigned {
        return assigned_cube(world, u);
    }
    if rule.partner_call
        && let Some(call) = called_cube(world, u)
    {
        return Some(call);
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

/// The lone-held big cube that calls free UAV `u`, if any: each such cube
/// calls the free UAV nearest to it (the lower index on a tie), so one
/// partner answers each lone holder; a UAV called by several goes to the
/// nearest.
fn called_cube(world: &World, u: usize) -> Option<(TargetKey, Vec3)> {
    let me = world.uavs[u].position;
    let mut best: Option<(Real, TargetKey, Vec3)> = None;
    for c in world.cargo.iter().filter(|c| c.kind == CargoKind::Big && matches!(c.carrier, Carrier::One(_))) {
        let nearest_free = world
            .uavs
            .iter()
            .enumerate()
            .filter(|(_, o)| o.holding.is_none())
            .map(|(j, o)| (distance(o.position, c.position), j))
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        if nearest_free.map(|(_, j)| j) != Some(u) {
            continue;
        }
        let d = distance(me, c.position);
        if best.is_none_or(|(bd, ..)| d < bd) {
            best = Some((d, TargetKey { cargo: c.id, role: Role::Join }, c.position));
        }
    }
    best.map(|(_, k, p)| (k, p))
}

/// The cube free UAV `u` is matched to under
/// [`EnvConfig::assigned_targets`], if any.
///
/// Every cube that wants a UAV (a waiting one, to pick up; a lone-held big
/// one, to join) takes one free UAV, nearest pair first (the lower UAV
/// index, then the earlier cube, on a tie), as the scripted planner assigns
/// fetches; every UAV computes the same matching. The greedy matching stops
/// at `u`'s pair, so it costs a few rounds of (free UAVs x cubes) distances
/// and allocates nothing.
fn assigned_cube(world: &World, u: usize) -> Option<(TargetKey, Vec3)> {
    // UAVs and cubes already matched. A UAV index is below MAX_AGENTS (64),
    // and each round takes one cube, so at most 64 cubes are ever taken.
    let mut uav_taken: u64 = 0;
    let mut cargo_taken = [usize::MAX; crate::config::MAX_AGENTS];
    let mut rounds = 0;
    loop {
        let taken = &cargo_taken[..rounds];
        let mut best: Option<(Real, usize, usize, Role)> = None;
        for (j, o) in world.uavs.iter().enumerate() {
            if o.holding.is_some() || uav_taken & (1 << j) != 0 {
                continue;
            }
            for (i, c) in world.cargo.iter().enumerate() {
                if !c.is_available() || taken.contains(&i) {
                    continue;
                }
                // Available and held: a lone holder's big cube.
                let role = if c.carrier == Carrier::Waiting { Role::PickUp } else { Role::Join };
                let d = distance(o.position, c.position);
                if best.is_none_or(|(bd, ..)| d < bd) {
                    best = Some((d, j, i, role));
                }
            }
        }
        let (_, j, i, role) = best?;
        if j == u {
            let c = &world.cargo[i];
            return Some((TargetKey { cargo: c.id, role }, c.position));
        }
        uav_taken |= 1 << j;
        cargo_taken[rounds] = i;
        rounds += 1;
    }
}

/// What the driving reward measures for UAV `u`: its target, whether the
/// distance is the pair's cube's (under [`Rule::pair_drives_cube`]) rather
/// than the UAV's own, and that distance. The flag is part of the target's
/// identity, so pairing restarts `d_prev` instead of paying the jump from
/// the holder's distance to the cube's.
fn measured(world: &World, u: usize, rule: Rule) -> Option<(TargetKey, bool, Real)> {
    let (key, point) = target_of(world, u, rule)?;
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
