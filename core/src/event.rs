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

impl Event {
    /// Whether UAV `u` takes part in this event (for a collision: is the
    /// UAV charged; each side of a UAV-UAV contact has its own event).
    pub fn involves(&self, u: usize) -> bool {
        match *self {
            Self::Collision { uav, .. }
            | Self::SmallPickedUp { uav, .. }
            | Self::BigFirstHolder { uav, .. }
            | Self::SmallDelivered { uav, .. }
            | Self::LoneDrop { uav, .. } => uav == u,
            Self::BigPaired { first, second, .. }
            | Self::BigDelivered { first, second, .. }
            | Self::PairDrop { first, second, .. } => first == u || second == u,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_event_involves_the_uavs_it_names() {
        let paired = Event::BigPaired { first: 2, second: 4, cargo: CargoId(1) };
        assert_eq!((0..6).filter(|&u| paired.involves(u)).collect::<alloc::vec::Vec<_>>(), [2, 4]);
        let hit = Event::Collision { uav: 3, with: Obstacle::Uav(1) };
        assert!(hit.involves(3) && !hit.involves(1), "the other side has its own event");
    }
}
