//! Running metrics of an episode, including the paper's energy proxy.

use alloc::vec;
use alloc::vec::Vec;

use crate::event::Event;
use crate::math::Real;
use crate::params::BIG_SCORE_WEIGHT;

/// What an episode has achieved so far.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeMetrics {
    /// Steps taken.
    pub steps: u32,
    /// Small cargo delivered.
    pub small_delivered: u32,
    /// Big cargo delivered.
    pub big_delivered: u32,
    /// Total path length of all UAVs (m): the paper's energy proxy.
    pub movement: f64,
    /// Collision events, counted per UAV (a UAV-UAV contact counts twice).
    pub collisions: u32,
    /// Sum of rewards, per UAV.
    pub returns: Vec<f64>,
    /// Pick-ups per UAV (small, first big holder, second big holder).
    pub pickups: Vec<u32>,
    /// Drops per UAV (lone and pair).
    pub drops: Vec<u32>,
}

/// One finished evaluation episode in a few numbers: what `trainer eval
/// --json` lists per episode and the playground's evaluation returns.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeResult {
    /// Environment seed of the episode.
    pub seed: u64,
    /// Small cargo delivered.
    pub small: u32,
    /// Big cargo delivered.
    pub big: u32,
    /// small + 1.5 big.
    pub score: f64,
    /// Total path length of all UAVs (m).
    pub movement: f64,
    /// Collision events (per UAV).
    pub collisions: u32,
    /// Score per 1000 m.
    pub score_per_1000m: f64,
    /// Mean of the per-UAV returns.
    pub mean_return: f64,
}

impl EpisodeResult {
    /// The result of the episode `seed` that ended with `m`.
    pub fn of(seed: u64, m: &EpisodeMetrics) -> Self {
        Self {
            seed,
            small: m.small_delivered,
            big: m.big_delivered,
            score: m.score() as f64,
            movement: m.movement,
            collisions: m.collisions,
            score_per_1000m: m.score_per_1000m() as f64,
            mean_return: m.mean_return(),
        }
    }
}

impl EpisodeMetrics {
    /// Zeroed metrics for `agents` UAVs.
    pub fn new(agents: usize) -> Self {
        Self { returns: vec![0.0; agents], pickups: vec![0; agents], drops: vec![0; agents], ..Self::default() }
    }

    /// Score = small + 1.5 big (the paper's section 5.3).
    pub fn score(&self) -> Real {
        self.small_delivered as Real + BIG_SCORE_WEIGHT * self.big_delivered as Real
    }

    /// Score per 1000 m of movement; 0 before anything moved.
    pub fn score_per_1000m(&self) -> Real {
        if self.movement > 0.0 { (self.score() as f64 / self.movement * 1000.0) as Real } else { 0.0 }
    }

    /// Mean of the per-UAV returns: the "mean episode reward" of the paper's
    /// learning curves.
    pub fn mean_return(&self) -> f64 {
        if self.returns.is_empty() { 0.0 } else { self.returns.iter().sum::<f64>() / self.returns.len() as f64 }
    }

    /// Counts one step's rewards, events and path length.
    pub fn record(&mut self, rewards: &[Real], events: &[Event], path_length: f64) {
        self.steps += 1;
        self.movement += path_length;
        for (ret, r) in self.returns.iter_mut().zip(rewards) {
            *ret += *r as f64;
        }
        for e in events {
            match *e {
                Event::Collision { .. } => self.collisions += 1,
                Event::SmallPickedUp { uav, .. } | Event::BigFirstHolder { uav, .. } => self.pickups[uav] += 1,
                Event::BigPaired { second, .. } => self.pickups[second] += 1,
                Event::SmallDelivered { .. } => self.small_delivered += 1,
                Event::BigDelivered { .. } => self.big_delivered += 1,
                Event::LoneDrop { uav, .. } => self.drops[uav] += 1,
                Event::PairDrop { first, second, .. } => {
                    self.drops[first] += 1;
                    self.drops[second] += 1;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn score_and_efficiency() {
        let m = EpisodeMetrics { small_delivered: 10, big_delivered: 4, movement: 1600.0, ..EpisodeMetrics::new(5) };
        assert_eq!(m.score(), 16.0);
        assert!((m.score_per_1000m() - 10.0).abs() < 1e-6);
        assert_eq!(EpisodeMetrics::new(2).score_per_1000m(), 0.0);
    }
}
