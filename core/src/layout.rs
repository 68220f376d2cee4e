//! A fresh random city for each episode: hubs, buildings, UAV spawns and
//! the first cargo.

use alloc::vec::Vec;

use crate::cargo::spawn_cargo;
use crate::config::EnvConfig;
use crate::geometry::Aabb;
use crate::math::{Real, Vec3, distance};
use crate::params::{
    BUILDING_HALF_HEIGHT, BUILDING_HALF_WIDTH, SPAWN_HALF_WIDTH, SPAWN_MAX_Y, SPAWN_MIN_Y, SPAWN_TRIES, UAV_RADIUS,
};
use crate::rng::EnvRng;
use crate::world::{Building, CargoCounts, CargoKind, Cell, Hub, Uav, World};

/// Draws the layout of an episode. `cfg` must be valid.
///
/// Cells are shuffled once: the first two become the hubs (**deviation**:
/// always distinct cells), the next `num_buildings` the buildings, the rest
/// the possible destinations.
pub fn generate(cfg: &EnvConfig, rng: &mut EnvRng) -> World {
    let n = cfg.map_size;
    let mut cells: Vec<Cell> = (0..n * n).map(|c| Cell { i: (c % n) as u16, k: (c / n) as u16 }).collect();
    for j in (1..cells.len()).rev() {
        cells.swap(j, rng.below(j + 1));
    }
    let hub = |kind, cell: Cell| Hub { kind, cell, position: cell.center(n) };
    let small_hub = hub(CargoKind::Small, cells[0]);
    let big_hub = hub(CargoKind::Big, cells[1]);
    let buildings = cells[2..2 + cfg.num_buildings]
        .iter()
        .map(|&cell| {
            let y = rng.uniform(0.0, 1.0);
            let c = cell.center(n) + Vec3::new(0.0, y, 0.0);
            let half = Vec3::new(BUILDING_HALF_WIDTH, BUILDING_HALF_HEIGHT, BUILDING_HALF_WIDTH);
            Building { cell, aabb: Aabb::from_center(c, half) }
        })
        .collect();
    let mut free_cells = cells[2 + cfg.num_buildings..].to_vec();
    free_cells.sort_unstable();
    let uavs = spawn_uavs(cfg.num_agents, rng);
    let mut world = World {
        map_size: n,
        uavs,
        buildings,
        small_hub,
        big_hub,
        free_cells,
        cargo: Vec::new(),
        counts: CargoCounts::default(),
        next_cargo_id: 0,
    };
    if cfg.max_small > 0 {
        spawn_cargo(&mut world, CargoKind::Small, rng);
    }
    if cfg.max_big > 0 {
        spawn_cargo(&mut world, CargoKind::Big, rng);
    }
    world
}

/// Spawn points uniform in the spawn box, redrawn while they overlap an
/// earlier UAV (**deviation**: the original lets UAVs spawn overlapping).
///
/// After [`SPAWN_TRIES`] failed draws a UAV takes the first free point of a
/// 0.85 m lattice in the box, and if even that is full, a point stacked above
/// the box, so `reset` never fails.
fn spawn_uavs(count: usize, rng: &mut EnvRng) -> Vec<Uav> {
    const SPACING: Real = 0.85;
    let mut points: Vec<Vec3> = Vec::with_capacity(count);
    let free = |p: Vec3, placed: &[Vec3]| placed.iter().all(|&q| distance(p, q) >= 2.0 * UAV_RADIUS);
    let mut stacked = 0;
    for _ in 0..count {
        let mut chosen = None;
        for _ in 0..SPAWN_TRIES {
            let p = Vec3::new(
                rng.uniform(-SPAWN_HALF_WIDTH, SPAWN_HALF_WIDTH),
                rng.uniform(SPAWN_MIN_Y, SPAWN_MAX_Y),
                rng.uniform(-SPAWN_HALF_WIDTH, SPAWN_HALF_WIDTH),
            );
            if free(p, &points) {
                chosen = Some(p);
                break;
            }
        }
        let chosen = chosen.or_else(|| lattice(SPACING).find(|&p| free(p, &points))).unwrap_or_else(|| {
            stacked += 1;
            Vec3::new(0.0, SPAWN_MAX_Y + SPACING * stacked as Real, 0.0)
        });
        points.push(chosen);
    }
    points.into_iter().map(|position| Uav { position, velocity: Vec3::ZERO, holding: None, motor_off: false }).collect()
}

/// Points of a cubic lattice with the given spacing inside the spawn box.
fn lattice(spacing: Real) -> impl Iterator<Item = Vec3> {
    let across = (2.0 * SPAWN_HALF_WIDTH / spacing) as usize + 1;
    let up = ((SPAWN_MAX_Y - SPAWN_MIN_Y) / spacing) as usize + 1;
    (0..across * across * up).map(move |j| {
        let (a, b, c) = (j % across, (j / across) % across, j / (across * across));
        Vec3::new(
            -SPAWN_HALF_WIDTH + a as Real * spacing,
            SPAWN_MIN_Y + c as Real * spacing,
            -SPAWN_HALF_WIDTH + b as Real * spacing,
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::MAX_AGENTS;

    #[test]
    fn hubs_buildings_and_destinations_use_distinct_cells() {
        let cfg = EnvConfig { map_size: 3, num_buildings: 6, ..EnvConfig::default() };
        for seed in 0..50 {
            let w = generate(&cfg, &mut EnvRng::new(seed));
            let mut used: Vec<Cell> = w.buildings.iter().map(|b| b.cell).collect();
            used.extend([w.small_hub.cell, w.big_hub.cell]);
            used.extend(&w.free_cells);
            used.sort_unstable();
            used.dedup();
            assert_eq!(used.len(), 9, "seed {seed}");
            assert_eq!(w.free_cells.len(), 1);
            for b in &w.buildings {
                let top = b.aabb.max.y;
                assert!((1.0..=2.0).contains(&top), "seed {seed}: top {top}");
            }
        }
    }

    #[test]
    fn spawns_never_overlap_even_when_crowded() {
        for seed in 0..5 {
            let w = generate(&EnvConfig { num_agents: MAX_AGENTS, ..EnvConfig::default() }, &mut EnvRng::new(seed));
            for (a, ua) in w.uavs.iter().enumerate() {
                for ub in &w.uavs[a + 1..] {
                    assert!(distance(ua.position, ub.position) >= 0.84, "seed {seed}");
                }
            }
        }
    }
}
