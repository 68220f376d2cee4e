//! A top-down picture of the world, for `render_mode="rgb_array"`: the map
//! plus a margin of 1.5 m, x to the right and z up, as the playground's
//! camera looks down on it.

use fmaac_core::math::Vec3;
use fmaac_core::world::World;
use fmaac_core::{CargoKind, Carrier};

/// An RGB picture, row-major, 3 bytes per pixel.
pub struct Picture {
    /// Rows.
    pub height: usize,
    /// Columns.
    pub width: usize,
    /// `height * width * 3` bytes.
    pub rgb: Vec<u8>,
}

const GROUND: [u8; 3] = [236, 236, 228];
const GRID: [u8; 3] = [214, 214, 204];
const OUTSIDE: [u8; 3] = [200, 204, 196];
const BUILDING: [u8; 3] = [84, 88, 100];
const SMALL: [u8; 3] = [52, 120, 214];
const BIG: [u8; 3] = [226, 128, 32];
const OUTLINE: [u8; 3] = [30, 30, 30];
/// UAV colours by index (cycled), the playground's palette.
const UAVS: [[u8; 3]; 6] =
    [[220, 60, 60], [60, 170, 90], [150, 90, 200], [230, 190, 40], [40, 180, 190], [200, 100, 160]];
/// Metres of margin around the map.
const MARGIN: f32 = 1.5;

struct Canvas {
    pic: Picture,
    /// World x and z of the picture's left and top edges.
    left: f32,
    top: f32,
    ppm: f32,
}

impl Canvas {
    fn pixel(&self, x: f32, z: f32) -> (f32, f32) {
        ((x - self.left) * self.ppm, (self.top - z) * self.ppm)
    }

    fn put(&mut self, col: i64, row: i64, c: [u8; 3]) {
        if col >= 0 && row >= 0 && (col as usize) < self.pic.width && (row as usize) < self.pic.height {
            let i = (row as usize * self.pic.width + col as usize) * 3;
            self.pic.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// Fills the world-frame square of side `side` centred on (x, z); only
    /// its border `width` pixels thick when `width` is set.
    fn square(&mut self, x: f32, z: f32, side: f32, c: [u8; 3], width: Option<f32>) {
        let (cx, cy) = self.pixel(x, z);
        let h = side * 0.5 * self.ppm;
        let (r0, r1) = ((cy - h).round() as i64, (cy + h).round() as i64);
        let (c0, c1) = ((cx - h).round() as i64, (cx + h).round() as i64);
        for row in r0..r1 {
            for col in c0..c1 {
                let edge = (row - r0).min(r1 - 1 - row).min(col - c0).min(c1 - 1 - col) as f32;
                if width.is_none_or(|w| edge < w) {
                    self.put(col, row, c);
                }
            }
        }
    }

    fn disc(&mut self, x: f32, z: f32, radius: f32, c: [u8; 3]) {
        let (cx, cy) = self.pixel(x, z);
        let r = radius * self.ppm;
        for row in (cy - r).floor() as i64..=(cy + r).ceil() as i64 {
            for col in (cx - r).floor() as i64..=(cx + r).ceil() as i64 {
                let (dx, dy) = (col as f32 + 0.5 - cx, row as f32 + 0.5 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.put(col, row, c);
                }
            }
        }
    }
}

fn colour(kind: CargoKind) -> [u8; 3] {
    match kind {
        CargoKind::Small => SMALL,
        CargoKind::Big => BIG,
    }
}

/// The world seen from above at `ppm` pixels per metre.
pub fn top_down(world: &World, ppm: usize) -> Picture {
    let n = world.map_size as f32;
    let half = (world.map_size / 2) as f32;
    // Cells are centred on i - half, so the map spans [-half - 0.5, n - half - 0.5].
    let (lo, hi) = (-half - 0.5, n - half - 0.5);
    let side = ((hi - lo + 2.0 * MARGIN) * ppm as f32).round() as usize;
    let mut cv = Canvas {
        pic: Picture { height: side, width: side, rgb: OUTSIDE.repeat(side * side) },
        left: lo - MARGIN,
        top: hi + MARGIN,
        ppm: ppm as f32,
    };
    let mid = (lo + hi) * 0.5;
    cv.square(mid, mid, hi - lo, GROUND, None);
    // Map sides are at most 128 cells (`MAX_MAP_SIZE`).
    let cells = world.map_size.min(u16::MAX as usize) as u16;
    for i in 0..cells {
        for k in 0..cells {
            let c = fmaac_core::Cell { i, k }.center(world.map_size);
            cv.square(c.x, c.z, 1.0, GRID, Some(1.0));
        }
    }
    for hub in [&world.small_hub, &world.big_hub] {
        cv.square(hub.position.x, hub.position.z, 0.9, colour(hub.kind), Some((ppm as f32 / 10.0).max(1.0)));
    }
    for b in &world.buildings {
        let c = b.aabb.center();
        cv.square(c.x, c.z, b.aabb.max.x - b.aabb.min.x, BUILDING, None);
    }
    for cargo in &world.cargo {
        if cargo.carrier != Carrier::Waiting {
            let pad = cargo.destination;
            cv.square(pad.x, pad.z, cargo.kind.pad_side(), colour(cargo.kind), Some((ppm as f32 / 12.0).max(1.0)));
        }
    }
    for cargo in &world.cargo {
        let p = cargo.position;
        cv.square(p.x, p.z, cargo.kind.cube_side() + 2.0 / ppm as f32, OUTLINE, None);
        cv.square(p.x, p.z, cargo.kind.cube_side(), colour(cargo.kind), None);
    }
    for (u, uav) in world.uavs.iter().enumerate() {
        let p: Vec3 = uav.position;
        cv.disc(p.x, p.z, fmaac_core::params::UAV_RADIUS, OUTLINE);
        cv.disc(p.x, p.z, fmaac_core::params::UAV_RADIUS - 1.5 / ppm as f32, UAVS[u % UAVS.len()]);
        if let Some(h) = uav.holding {
            cv.disc(p.x, p.z, 0.15, colour(h.kind));
        }
    }
    cv.pic
}
