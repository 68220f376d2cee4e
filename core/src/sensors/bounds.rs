//! The range of every observation float, for spaces that must hold every
//! value the environment can produce (Gymnasium's `Box`).
//!
//! Positions are unbounded horizontally (the default arena has no walls)
//! but never below the floor; distances are non-negative; each velocity
//! axis stays within the top speed, because an input moves it a fraction of
//! the way toward ±7 m/s and everything else only slows it.

use alloc::vec;
use alloc::vec::Vec;

use super::{ObsLayout, RADAR_SLOT_LEN, Scale};
use crate::math::Real;
use crate::params::TOP_SPEED;

/// Lower and upper bounds of each float of an observation (`layout.len()`
/// each), in the units `scale` gives them.
pub fn bounds(layout: &ObsLayout, scale: &Scale) -> (Vec<Real>, Vec<Real>) {
    let inf = Real::INFINITY;
    let mut low = vec![0.0; layout.len()];
    let mut high = vec![1.0; layout.len()];
    // A position: x and z anywhere, y on or above the floor.
    let mut position = |at: usize| {
        (low[at], high[at]) = (-inf, inf);
        high[at + 1] = inf;
        (low[at + 2], high[at + 2]) = (-inf, inf);
    };
    // Ray-cast: flags and hit fractions, all in [0, 1].
    let ins = layout.ins.start;
    position(ins);
    let radar = layout.radar.start;
    for slot in 0..layout.radar_slots {
        position(radar + slot * RADAR_SLOT_LEN);
    }
    let fixed = radar + layout.radar_slots * RADAR_SLOT_LEN;
    // Hubs (2 positions), waiting cargo (2), destination (1).
    for at in [fixed, fixed + 3, fixed + 8, fixed + 11, fixed + 16] {
        position(at);
    }
    let top = TOP_SPEED / scale.velocity;
    for v in &mut low[ins + 3..ins + 6] {
        *v = -top;
    }
    for v in &mut high[ins + 3..ins + 6] {
        *v = top;
    }
    // Distances: to each neighbour, the hubs, the cargo, the destination.
    let distances = (0..layout.radar_slots).map(|slot| radar + slot * RADAR_SLOT_LEN + 3).chain([
        fixed + 6,
        fixed + 7,
        fixed + 14,
        fixed + 15,
        fixed + 19,
    ]);
    for at in distances {
        high[at] = inf;
    }
    (low, high)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{EnvConfig, ObsScaling};
    use crate::{Action, Env};

    #[test]
    fn every_float_has_a_range_and_the_one_hots_are_unit() {
        let layout = ObsLayout::new(4);
        let scale = Scale::for_config(&EnvConfig { obs_scaling: ObsScaling::Scaled, ..EnvConfig::default() });
        let (low, high) = bounds(&layout, &scale);
        assert_eq!((low.len(), high.len()), (84, 84));
        assert!(low.iter().zip(&high).all(|(l, h)| l < h));
        // The INS: x unbounded, y from the floor, velocity within ±1 (scaled).
        let ins = layout.ins.start;
        assert_eq!((low[ins], high[ins], low[ins + 1]), (-Real::INFINITY, Real::INFINITY, 0.0));
        assert_eq!((low[ins + 3], high[ins + 5]), (-1.0, 1.0));
        assert_eq!((&low[ins + 6..ins + 9], &high[ins + 6..ins + 9]), (&[0.0; 3][..], &[1.0; 3][..]));
        // The last float is the distance to the destination.
        assert_eq!((low[83], high[83]), (0.0, Real::INFINITY));
    }

    #[test]
    fn a_long_episode_stays_inside() {
        for scaling in [ObsScaling::Raw, ObsScaling::Scaled] {
            let cfg = EnvConfig { obs_scaling: scaling, num_agents: 4, radar_slots: Some(5), ..EnvConfig::default() };
            let mut env = Env::new(cfg.clone()).unwrap();
            env.reset(3);
            let (low, high) = bounds(env.layout(), &Scale::for_config(&cfg));
            let n = env.layout().len();
            for t in 0..1000usize {
                let acts: Vec<Action> = (0..4).map(|u| Action::ALL[(t / 40 + u * 3) % 7]).collect();
                let obs = env.step(&acts).unwrap().observations;
                for (i, x) in obs.iter().enumerate() {
                    let j = i % n;
                    assert!(low[j] <= *x && *x <= high[j], "float {j} = {x} at step {t}");
                }
            }
        }
    }
}
