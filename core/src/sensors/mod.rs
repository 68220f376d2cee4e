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
    frame: Frame,
}

/// What every UAV's INS and RADAR read of the world, computed once per step
/// instead of once per reader: the UAVs', hubs' and cargo's positions in the
/// observation's units and the distances between UAVs (with 5 UAVs, 10
/// square roots instead of 20 and under half of the divisions). The values
/// are the same operations on the same inputs, so observations are
/// bit-identical to computing them per reader.
#[derive(Clone, Debug, Default)]
struct Frame {
    /// Each UAV's position, divided by the scale.
    positions: Vec<[Real; 3]>,
    /// Distance between UAVs i and j at `i * n + j`: in metres, and divided
    /// by the scale. A distance is symmetric bit for bit (a - b is exactly
    /// -(b - a)), so each pair's is computed once.
    distances: Vec<(Real, Real)>,
    /// The big and the small hub's positions, divided by the scale.
    hubs: [[Real; 3]; 2],
    /// Each cargo's position (in `World::cargo`'s order), divided by the
    /// scale.
    cargo: Vec<[Real; 3]>,
}

impl Frame {
    fn update(&mut self, world: &crate::world::World, scale: &Scale) {
        let n = world.uavs.len();
        self.positions.clear();
        self.positions.extend(world.uavs.iter().map(|o| radar::point(o.position, scale)));
        self.distances.clear();
        self.distances.resize(n * n, (0.0, 0.0));
        for i in 0..n {
            for j in i + 1..n {
                let d = crate::math::distance(world.uavs[i].position, world.uavs[j].position);
                let both = (d, d / scale.distance);
                self.distances[i * n + j] = both;
                self.distances[j * n + i] = both;
            }
        }
        self.hubs = [radar::point(world.big_hub.position, scale), radar::point(world.small_hub.position, scale)];
        self.cargo.clear();
        self.cargo.extend(world.cargo.iter().map(|c| radar::point(c.position, scale)));
    }
}

/// Writes the observations of every UAV into `out` (`layout.len()` floats
/// each, UAV-major).
pub fn observe_all(
    world: &crate::world::World,
    layout: &ObsLayout,
    scale: &Scale,
    out: &mut [Real],
    scratch: &mut Scratch,
) {
    scratch.frame.update(world, scale);
    let Scratch { neighbours, frame } = scratch;
    for (u, out) in out.chunks_exact_mut(layout.len()).enumerate() {
        raycast::write(world, u, &mut out[layout.raycast.range()]);
        ins::write(world, u, frame.positions[u], scale, &mut out[layout.ins.range()]);
        radar::write(world, frame, layout.radar_slots, u, scale, &mut out[layout.radar.range()], neighbours);
    }
}
