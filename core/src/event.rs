//! What can happen in a step, reported to the caller.

use crate::collision::Obstacle;
use crate::world::CargoId;

/// One event of a step. UAVs are named by index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Event {
    /// A contact with a building or another UAV began (-10).
    Collision {
        /// The UAV charged.
        uav: usize,
        /// What it touched.
        with: Obstacle,
    },
    /// A UAV picked up a small cargo (+20).
    SmallPickedUp {
        /// The UAV.
        uav: usize,
        /// The cargo.
        cargo: CargoId,
    },
    /// A UAV became the first holder of a big cargo (+10).
    BigFirstHolder {
        /// The UAV.
        uav: usize,
        /// The cargo.
        cargo: CargoId,
    },
    /// A second UAV joined a big cargo (+20 to it, +10 to the first).
    BigPaired {
        /// The first holder.
        first: usize,
        /// The UAV that joined.
        second: usize,
        /// The cargo.
        cargo: CargoId,
    },
    /// A small cargo reached its pad (+20).
    SmallDelivered {
        /// The carrier.
        uav: usize,
        /// The cargo.
        cargo: CargoId,
    },
    /// A big cargo reached its pad (+30 each).
    BigDelivered {
        /// The first holder.
        first: usize,
        /// The second holder.
        second: usize,
        /// The cargo.
        cargo: CargoId,
    },
    /// A lone big-cargo holder strayed too far and let go (-8).
    LoneDrop {
        /// The UAV.
        uav: usize,
        /// The cargo, which stays where it was.
        cargo: CargoId,
    },
    /// A pair separated and dropped its big cargo (-15 each); the cube goes
    /// back to the big hub.
    PairDrop {
        /// The first holder.
        first: usize,
        /// The second holder.
        second: usize,
        /// The cargo.
        cargo: CargoId,
    },
}
