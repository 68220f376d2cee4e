//! Rollouts: K environments stepped together by the current actors.
//!
//! The actors run as the plain-Rust networks of the policy file (exported
//! after every update cycle), one environment per rayon task; transitions
//! reach the replay buffer in environment order, so a run is the same
//! whatever the thread count.
//!
//! An environment can instead be *guided*: flown by the scripted planner
//! (sampling its action probabilities) for the episode. Its transitions
//! fill the buffer like any others; the off-policy critic and actors learn
//! from them what delivering looks like, which the learners' own
//! exploration almost never shows them early on.

use anyhow::Result;
use fmaac_core::nn::Actor;
use fmaac_core::sensors::Scale;
use fmaac_core::{ActMode, Action, Env, EnvConfig, EnvRng, HeuristicPolicy, NeuralPolicy, Policy};
use rayon::prelude::*;

use crate::replay::ReplayBuffer;

/// A seed for stream `stream` of episode `episode` (SplitMix64 of the mix),
/// so every episode's randomness follows from the run seed alone.
pub fn derive_seed(seed: u64, stream: u64, episode: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ episode.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Streams of [`derive_seed`].
pub mod stream {
    /// Environment layouts and cargo.
    pub const ENV: u64 = 1;
    /// Exploration by the actors.
    pub const ACT: u64 = 2;
    /// Minibatch sampling and the learner's own sampling.
    pub const LEARN: u64 = 3;
}

struct Slot {
    env: Env,
    rng: EnvRng,
    policy: NeuralPolicy,
    planner: HeuristicPolicy,
    /// Whether the planner flies this episode.
    guided: bool,
    obs: Vec<f32>,
    probs: Vec<f32>,
    actions: Vec<Action>,
    indices: Vec<u8>,
}

/// K environments and their exploring actors.
pub struct Rollouts {
    slots: Vec<Slot>,
}

impl Rollouts {
    /// `envs` environments of `cfg`.
    pub fn new(cfg: &EnvConfig, envs: usize, actors: Vec<Actor>) -> Result<Self> {
        let n = cfg.num_agents;
        let slots = (0..envs)
            .map(|_| {
                Ok(Slot {
                    env: Env::new(cfg.clone())?,
                    rng: EnvRng::new(0),
                    policy: NeuralPolicy::new(actors.clone()),
                    planner: HeuristicPolicy::new(Scale::for_config(cfg)),
                    guided: false,
                    obs: Vec::new(),
                    probs: vec![0.0; n * Action::COUNT],
                    actions: vec![Action::Hover; n],
                    indices: vec![0; n],
                })
            })
            .collect::<Result<_>>()?;
        Ok(Self { slots })
    }

    /// Starts episode `first + k` in environment k; the first `guided`
    /// environments are flown by the planner this episode.
    pub fn reset(&mut self, seed: u64, first: u64, guided: usize) {
        for (k, s) in self.slots.iter_mut().enumerate() {
            let e = first + k as u64;
            s.env.reset(derive_seed(seed, stream::ENV, e));
            s.rng = EnvRng::new(derive_seed(seed, stream::ACT, e));
            s.guided = k < guided;
        }
    }

    /// Swaps in new actors.
    pub fn set_actors(&mut self, actors: &[Actor]) {
        for s in &mut self.slots {
            s.policy = NeuralPolicy::new(actors.to_vec());
        }
    }

    /// One sampled step in every environment; transitions go to `buffer`.
    /// Returns whether the episodes are over.
    pub fn step(&mut self, buffer: &mut ReplayBuffer) -> Result<bool> {
        let results: Vec<Result<()>> = self
            .slots
            .par_iter_mut()
            .map(|s| {
                s.obs.clear();
                s.obs.extend_from_slice(s.env.observations());
                let layout = *s.env.layout();
                let policy: &mut dyn Policy = if s.guided { &mut s.planner } else { &mut s.policy };
                policy.act(&s.obs, &layout, ActMode::Sample, &mut s.rng, &mut s.probs, &mut s.actions);
                for (i, a) in s.indices.iter_mut().zip(&s.actions) {
                    *i = *a as u8;
                }
                s.env.step(&s.actions)?;
                Ok(())
            })
            .collect();
        for (s, r) in self.slots.iter().zip(results) {
            r?;
            // Time limits are not terminal states: bootstrap through them.
            buffer.push(&s.obs, &s.indices, s.env.rewards(), s.env.observations(), false);
        }
        Ok(self.slots.iter().all(|s| s.env.is_done()))
    }

    /// The environments, for their episode metrics, each with whether
    /// the planner flew its episode.
    pub fn envs(&self) -> impl Iterator<Item = (&Env, bool)> {
        self.slots.iter().map(|s| (&s.env, s.guided))
    }

    /// How many environments step together.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_differ_by_stream_and_episode_and_repeat() {
        assert_eq!(derive_seed(1, 2, 3), derive_seed(1, 2, 3));
        let all = [derive_seed(1, 1, 0), derive_seed(1, 2, 0), derive_seed(1, 1, 1), derive_seed(2, 1, 0)];
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }
}
