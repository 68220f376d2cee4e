//! Policies that choose each UAV's action.

use crate::action::Action;
use crate::rng::EnvRng;

/// Uniformly random actions: the floor any learner must beat.
#[derive(Clone, Debug)]
pub struct RandomPolicy {
    rng: EnvRng,
}

impl RandomPolicy {
    /// A random policy with its own seeded stream.
    pub fn new(seed: u64) -> Self {
        Self { rng: EnvRng::new(seed) }
    }

    /// Fills `actions` with uniform random actions.
    pub fn act(&mut self, actions: &mut [Action]) {
        for a in actions {
            *a = Action::ALL[self.rng.below(Action::COUNT)];
        }
    }
}
