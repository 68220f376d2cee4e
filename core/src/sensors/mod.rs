//! The three sensors of a UAV and the layout of its observation vector.

mod bounds;
mod ins;
mod layout;
mod radar;
mod raycast;
mod view;

pub use bounds::bounds;
pub use layout::{INS_LEN, ObsLayout, RADAR_FIXED_LEN, RADAR_SLOT_LEN, RAYCAST_LEN, Span};
pub use raycast::{RAY_DIRECTIONS, RayHit, cast_ray};
pub use view::{Neighbour, ObsLengthError, ObsView, Ray};

use alloc::vec::Vec;

use crate::config::{EnvConfig, ObsScaling};
use crate::math::{Real, SQRT_2};
use crate::world::CargoKind;

/// Divisors of the scaled view (all 1 for raw world units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scale {
    /// Positions are divided by this (half the map side when scaled).
    pub position: Real,
    /// Velocities are divided by this (top speed when scaled).
    pub velocity: Real,
    /// Distances are divided by this (the map diagonal when scaled).
    pub distance: Real,
}

impl Scale {
    /// The divisors a config asks for.
    pub fn for_config(cfg: &EnvConfig) -> Self {
        match cfg.obs_scaling {
            ObsScaling::Raw => Self { position: 1.0, velocity: 1.0, distance: 1.0 },
            ObsScaling::Scaled => {
                let side = cfg.map_size as Real;
                Self { position: side * 0.5, velocity: crate::params::TOP_SPEED, distance: side * SQRT_2 }
            }
        }
    }
}

/// One-hot of what a UAV holds: [nothing, small, big].
pub fn cargo_one_hot(kind: Option<CargoKind>) -> [Real; 3] {
    match kind {
        None => [1.0, 0.0, 0.0],
        Some(CargoKind::Small) => [0.0, 1.0, 0.0],
        Some(CargoKind::Big) => [0.0, 0.0, 1.0],
    }
}

/// Reusable buffers of the observation builder, so a step allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    neighbours: Vec<(Real, usize)>,
}

/// Writes the observation of UAV `u` into `out` (`layout.len()` floats);
/// `targets` is the driving rule when the config changes what the RADAR shows
/// ([`Rule::shown`](crate::driving::Rule::shown)).
pub fn observe(
    world: &crate::world::World,
    layout: &ObsLayout,
    targets: Option<crate::driving::Rule>,
    scale: &Scale,
    u: usize,
    out: &mut [Real],
    scratch: &mut Scratch,
) {
    raycast::write(world, u, &mut out[layout.raycast.range()]);
    ins::write(world, u, scale, &mut out[layout.ins.range()]);
    radar::write(world, layout.radar_slots, targets, u, scale, &mut out[layout.radar.range()], &mut scratch.neighbours);
}
