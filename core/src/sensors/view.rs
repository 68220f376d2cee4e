//! Reading an observation vector back into named, unscaled quantities.
//!
//! The inverse of the sensor writers: scripted policies and the playground
//! read observations through it, so no one else indexes the vector by hand.

use alloc::vec::Vec;

use super::{ObsLayout, RADAR_SLOT_LEN, Scale};
use crate::math::{Real, Vec3};
use crate::params::RAY_LENGTH;
use crate::world::CargoKind;

/// One ray of the ray-cast sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ray {
    /// It stopped at a building.
    pub building: bool,
    /// It stopped at nothing within its length.
    pub clear: bool,
    /// How far its sphere travelled (m); the full length when clear.
    pub distance: Real,
}

/// Another UAV seen by the RADAR.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour {
    /// Its position (m, world frame).
    pub position: Vec3,
    /// Distance to it (m).
    pub distance: Real,
    /// What it holds.
    pub holding: Option<CargoKind>,
}

/// One UAV's observation, decoded.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObsView {
    /// The 9 rays, in sensor order.
    pub rays: [Ray; 9],
    /// Own position (m).
    pub position: Vec3,
    /// Own velocity (m/s).
    pub velocity: Vec3,
    /// What it holds.
    pub holding: Option<CargoKind>,
    /// Other UAVs, nearest first (filled slots only).
    pub neighbours: Vec<Neighbour>,
    /// Big-cargo hub position.
    pub big_hub: Vec3,
    /// Small-cargo hub position.
    pub small_hub: Vec3,
    /// Nearest available big cargo within RADAR range.
    pub big_cargo: Option<Vec3>,
    /// Nearest available small cargo within RADAR range.
    pub small_cargo: Option<Vec3>,
    /// Destination of the held cargo.
    pub destination: Option<Vec3>,
}

impl Ray {
    /// Decodes the ray-cast slice of an observation (`[building, nothing,
    /// fraction]` per ray) into rays.
    pub fn decode(slice: &[Real]) -> impl Iterator<Item = Ray> + '_ {
        slice.chunks_exact(3).map(|r| Ray { building: r[0] > 0.5, clear: r[1] > 0.5, distance: r[2] * RAY_LENGTH })
    }
}

fn one_hot(x: &[Real]) -> Option<CargoKind> {
    if x[1] > 0.5 {
        Some(CargoKind::Small)
    } else if x[2] > 0.5 {
        Some(CargoKind::Big)
    } else {
        None
    }
}

/// An observation row whose length is not its layout's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ObsLengthError {
    /// The row's length.
    pub got: usize,
    /// The layout's.
    pub expected: usize,
}

impl core::fmt::Display for ObsLengthError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "an observation row holds {} values, its layout {}", self.got, self.expected)
    }
}

impl core::error::Error for ObsLengthError {}

impl ObsView {
    /// Decodes `obs` (one UAV's row) in place, reusing the neighbour list.
    /// `scale` must be the one the environment observed with. A row of
    /// another length than `layout`'s leaves the view as it was.
    pub fn read(&mut self, obs: &[Real], layout: &ObsLayout, scale: &Scale) -> Result<(), ObsLengthError> {
        if obs.len() != layout.len() {
            return Err(ObsLengthError { got: obs.len(), expected: layout.len() });
        }
        let p = |x: &[Real]| Vec3::new(x[0], x[1], x[2]) * scale.position;
        for (slot, r) in self.rays.iter_mut().zip(Ray::decode(&obs[layout.raycast.range()])) {
            *slot = r;
        }
        let ins = &obs[layout.ins.range()];
        self.position = p(&ins[0..3]);
        self.velocity = Vec3::new(ins[3], ins[4], ins[5]) * scale.velocity;
        self.holding = one_hot(&ins[6..9]);
        let radar = &obs[layout.radar.range()];
        self.neighbours.clear();
        for s in radar[..layout.radar_slots * RADAR_SLOT_LEN].chunks_exact(RADAR_SLOT_LEN) {
            // A filled slot always has a one-hot set; empty ones are zeros.
            if s[4..7].iter().any(|&x| x > 0.5) {
                self.neighbours.push(Neighbour {
                    position: p(&s[0..3]),
                    distance: s[3] * scale.distance,
                    holding: one_hot(&s[4..7]),
                });
            }
        }
        let f = &radar[layout.radar_slots * RADAR_SLOT_LEN..];
        self.big_hub = p(&f[0..3]);
        self.small_hub = p(&f[3..6]);
        let seen = |pos: &[Real], d: Real| (d > 0.0).then(|| p(pos));
        self.big_cargo = seen(&f[8..11], f[14]);
        self.small_cargo = seen(&f[11..14], f[15]);
        self.destination = self.holding.map(|_| p(&f[16..19]));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Env, EnvConfig, ObsScaling};

    #[test]
    fn decoding_recovers_the_world_in_both_scalings() {
        for scaling in [ObsScaling::Raw, ObsScaling::Scaled] {
            let cfg = EnvConfig { obs_scaling: scaling, ..EnvConfig::default() };
            let mut env = Env::new(cfg.clone()).unwrap();
            env.reset(4);
            for _ in 0..30 {
                env.step(&[crate::Action::Down; 5]).unwrap();
            }
            let scale = Scale::for_config(&cfg);
            let mut v = ObsView::default();
            v.read(env.observation(2).unwrap(), env.layout(), &scale).unwrap();
            let w = env.world();
            assert!((v.position - w.uavs[2].position).length() < 1e-5);
            assert!((v.velocity - w.uavs[2].velocity).length() < 1e-5);
            assert_eq!(v.neighbours.len(), 4);
            assert!(v.neighbours.windows(2).all(|p| p[0].distance <= p[1].distance));
            assert!((v.small_hub - w.small_hub.position).length() < 1e-5);
            assert!((v.big_hub - w.big_hub.position).length() < 1e-5);
            let small = w.cargo.iter().find(|c| c.kind == CargoKind::Small).unwrap().position;
            assert!((v.small_cargo.unwrap() - small).length() < 1e-4, "{scaling:?}");
            assert_eq!(v.destination, None);
        }
    }

    #[test]
    fn a_row_of_the_wrong_length_is_refused_and_changes_nothing() {
        let layout = ObsLayout::new(4);
        let scale = Scale::for_config(&EnvConfig::default());
        let mut v = ObsView::default();
        for len in [0, layout.len() - 1, layout.len() + 1] {
            let row = alloc::vec![1.0; len];
            assert_eq!(v.read(&row, &layout, &scale), Err(ObsLengthError { got: len, expected: layout.len() }));
            assert_eq!(v, ObsView::default());
        }
    }
}
