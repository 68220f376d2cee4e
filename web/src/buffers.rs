//! Flat f32 render buffers that JS reads in place.

use fmaac_core::Env;
use fmaac_core::sensors::Ray;
use fmaac_core::world::{CargoKind, Carrier};

/// Floats per UAV: position (3), velocity (3), holding, motor cut.
pub const UAV_STRIDE: usize = 8;
/// Floats per cargo: position (3), kind, carrier, destination x, z, id.
pub const CARGO_STRIDE: usize = 8;
/// Floats per building: min corner (3), max corner (3).
pub const BUILDING_STRIDE: usize = 6;
/// Floats per UAV of ray data: 9 distances, 9 kinds.
pub const RAY_STRIDE: usize = 18;

/// The render buffers, refreshed after each batch of steps.
#[derive(Debug, Default)]
pub struct Buffers {
    pub uavs: Vec<f32>,
    pub cargo: Vec<f32>,
    pub buildings: Vec<f32>,
    pub hubs: [f32; 6],
    pub rays: Vec<f32>,
}

impl Buffers {
    /// Copies the world and the ray-cast sensor readings into the buffers.
    pub fn refresh(&mut self, env: &Env) {
        let w = env.world();
        self.uavs.clear();
        for u in &w.uavs {
            let holding = match u.holding.map(|h| h.kind) {
                None => 0.0,
                Some(CargoKind::Small) => 1.0,
                Some(CargoKind::Big) => 2.0,
            };
            let (p, v) = (u.position, u.velocity);
            self.uavs.extend_from_slice(&[p.x, p.y, p.z, v.x, v.y, v.z, holding, u.motor_off as u8 as f32]);
        }
        self.cargo.clear();
        for c in &w.cargo {
            let carrier = match c.carrier {
                Carrier::Waiting => 0.0,
                Carrier::One(_) => 1.0,
                Carrier::Pair(..) => 2.0,
            };
            let p = c.position;
            self.cargo.extend_from_slice(&[
                p.x,
                p.y,
                p.z,
                c.kind as u8 as f32,
                carrier,
                c.destination.x,
                c.destination.z,
                c.id.0 as f32,
            ]);
        }
        self.buildings.clear();
        for b in &w.buildings {
            let (lo, hi) = (b.aabb.min, b.aabb.max);
            self.buildings.extend_from_slice(&[lo.x, lo.y, lo.z, hi.x, hi.y, hi.z]);
        }
        let (s, b) = (w.small_hub.position, w.big_hub.position);
        self.hubs = [s.x, s.z, b.x, b.z, CargoKind::Small.pad_side(), CargoKind::Big.pad_side()];
        self.rays.clear();
        let layout = env.layout();
        for u in 0..w.uavs.len() {
            let slice = env.observation(u).map(|o| &o[layout.raycast.range()]).unwrap_or(&[]);
            let mut kinds = [0.0; 9];
            for (k, r) in kinds.iter_mut().zip(Ray::decode(slice)) {
                self.rays.push(r.distance);
                *k = if r.building {
                    1.0
                } else if r.clear {
                    0.0
                } else {
                    2.0
                };
            }
            self.rays.extend_from_slice(&kinds);
        }
    }
}
