//! The plain data of one episode: UAVs, buildings, hubs, cargo.
//!
//! Rules live in their own modules and borrow this state explicitly; this
//! file holds no behaviour beyond small lookups.

use alloc::vec::Vec;

use crate::geometry::Aabb;
use crate::math::{Real, Vec3};
use crate::params::{BIG_CARGO, BIG_PAD, SMALL_CARGO, SMALL_PAD};

/// A cell of the city grid; `i` runs along x, `k` along z.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
pub struct Cell {
    /// Column, along x.
    pub i: u16,
    /// Row, along z.
    pub k: u16,
}

impl Cell {
    /// Centre of the cell on the floor (y = 0), world frame. Cell (i, k) of
    /// a map of side `n` sits at x = i - n/2, z = k - n/2 (integer division).
    pub fn center(self, map_size: usize) -> Vec3 {
        let half = (map_size / 2) as Real;
        Vec3::new(self.i as Real - half, 0.0, self.k as Real - half)
    }
}

/// The two kinds of cargo.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum CargoKind {
    /// A 0.5 m cube one UAV carries.
    Small = 0,
    /// A 1.0 m cube that needs two UAVs.
    Big = 1,
}

impl CargoKind {
    /// Side of the cube (m).
    pub fn cube_side(self) -> Real {
        match self {
            Self::Small => SMALL_CARGO,
            Self::Big => BIG_CARGO,
        }
    }

    /// Side of its hub pad and destination pads (m).
    pub fn pad_side(self) -> Real {
        match self {
            Self::Small => SMALL_PAD,
            Self::Big => BIG_PAD,
        }
    }
}

/// Identifier of a spawned cargo, unique within an episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize)]
pub struct CargoId(pub u32);

/// Who holds a cargo.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Carrier {
    /// Waiting on its hub (or where a lone holder left it).
    Waiting,
    /// Held by one UAV: a small cargo in flight, or a big cargo whose first
    /// holder waits for a partner (the cube stays put).
    One(usize),
    /// A big cargo carried by two UAVs (first holder, second holder).
    Pair(usize, usize),
}

/// One cargo cube that is waiting or held (delivered cargo leaves the world).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Cargo {
    /// Its identifier.
    pub id: CargoId,
    /// Small or big.
    pub kind: CargoKind,
    /// Centre of the cube, world frame.
    pub position: Vec3,
    /// Centre of its destination pad, on the floor.
    pub destination: Vec3,
    /// Who holds it.
    pub carrier: Carrier,
}

impl Cargo {
    /// The cube as a box.
    pub fn aabb(&self) -> Aabb {
        Aabb::from_center(self.position, Vec3::splat(self.kind.cube_side() * 0.5))
    }

    /// Whether a UAV that holds nothing can take hold of it now: waiting, or
    /// a big cargo with a first holder waiting for a partner.
    pub fn is_available(&self) -> bool {
        match self.carrier {
            Carrier::Waiting => true,
            Carrier::One(_) => self.kind == CargoKind::Big,
            Carrier::Pair(..) => false,
        }
    }
}

/// What a UAV holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Hold {
    /// Kind of the held cargo.
    pub kind: CargoKind,
    /// The held cargo.
    pub cargo: CargoId,
}

/// One UAV.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Uav {
    /// Centre, world frame (m).
    pub position: Vec3,
    /// Velocity, world frame (m/s).
    pub velocity: Vec3,
    /// The cargo it holds, if any.
    pub holding: Option<Hold>,
    /// Motor cut by a hard collision (only with `motor_cutoff`).
    pub motor_off: bool,
}

/// A building: a 1 x 2 x 1 box on one cell.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Building {
    /// The cell it stands on.
    pub cell: Cell,
    /// Its box, world frame.
    pub aabb: Aabb,
}

/// A cargo hub: the pad where cargo of one kind waits.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Hub {
    /// The kind of cargo it serves.
    pub kind: CargoKind,
    /// The cell it occupies.
    pub cell: Cell,
    /// Centre of the pad, on the floor.
    pub position: Vec3,
}

/// Cargo counts of the episode, per kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CargoCounts {
    /// Small cargo spawned so far.
    pub spawned_small: u32,
    /// Big cargo spawned so far.
    pub spawned_big: u32,
    /// Small cargo delivered so far.
    pub delivered_small: u32,
    /// Big cargo delivered so far.
    pub delivered_big: u32,
}

/// The whole state of an episode.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct World {
    /// Side of the grid in cells.
    pub map_size: usize,
    /// UAVs, in agent order.
    pub uavs: Vec<Uav>,
    /// Buildings of this episode.
    pub buildings: Vec<Building>,
    /// The small-cargo hub.
    pub small_hub: Hub,
    /// The big-cargo hub.
    pub big_hub: Hub,
    /// Cells that may hold destinations (no hub, no building).
    pub free_cells: Vec<Cell>,
    /// Cargo waiting or held, in spawn order.
    pub cargo: Vec<Cargo>,
    /// Spawn and delivery counts.
    pub counts: CargoCounts,
    /// The id the next spawned cargo gets.
    pub next_cargo_id: u32,
}

impl World {
    /// The hub of a cargo kind.
    pub fn hub(&self, kind: CargoKind) -> &Hub {
        match kind {
            CargoKind::Small => &self.small_hub,
            CargoKind::Big => &self.big_hub,
        }
    }

    /// Index in [`World::cargo`] of the cargo with this id.
    pub fn cargo_index(&self, id: CargoId) -> Option<usize> {
        self.cargo.iter().position(|c| c.id == id)
    }

    /// Where a cube of `kind` rests on its hub.
    pub fn resting_position(&self, kind: CargoKind) -> Vec3 {
        self.hub(kind).position + Vec3::new(0.0, kind.cube_side() * 0.5, 0.0)
    }

    /// Whether the bookkeeping is consistent: spawned = waiting + held +
    /// delivered for both kinds, and every hold matches its cargo's carrier.
    pub fn cargo_conserved(&self) -> bool {
        let active = |k| self.cargo.iter().filter(|c| c.kind == k).count() as u32;
        let counts_ok = self.counts.spawned_small == active(CargoKind::Small) + self.counts.delivered_small
            && self.counts.spawned_big == active(CargoKind::Big) + self.counts.delivered_big;
        let holds_ok = self.uavs.iter().enumerate().all(|(u, uav)| match uav.holding {
            None => self.cargo.iter().all(|c| !carried_by(c, u)),
            Some(h) => {
                self.cargo_index(h.cargo).is_some_and(|i| self.cargo[i].kind == h.kind && carried_by(&self.cargo[i], u))
            }
        });
        let carriers_ok = self.cargo.iter().all(|c| match c.carrier {
            Carrier::Waiting => true,
            Carrier::One(a) => self.holds(a, c.id),
            Carrier::Pair(a, b) => a != b && self.holds(a, c.id) && self.holds(b, c.id),
        });
        counts_ok && holds_ok && carriers_ok
    }

    fn holds(&self, uav: usize, id: CargoId) -> bool {
        self.uavs.get(uav).and_then(|u| u.holding).is_some_and(|h| h.cargo == id)
    }
}

fn carried_by(c: &Cargo, uav: usize) -> bool {
    match c.carrier {
        Carrier::Waiting => false,
        Carrier::One(a) => a == uav,
        Carrier::Pair(a, b) => a == uav || b == uav,
    }
}
