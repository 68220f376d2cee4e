//! Uniformly random actions: the floor any learner must beat.

use super::{ActMode, Policy};
use crate::action::Action;
use crate::math::Real;
use crate::rng::EnvRng;
use crate::sensors::ObsLayout;

/// Every action equally likely, always sampled (greedy play of a uniform
/// distribution would only ever hover).
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomPolicy;

impl Policy for RandomPolicy {
    fn probabilities(&mut self, _obs: &[Real], _layout: &ObsLayout, out: &mut [Real]) {
        out.fill(1.0 / Action::COUNT as Real);
    }

    fn act(
        &mut self,
        obs: &[Real],
        layout: &ObsLayout,
        _mode: ActMode,
        rng: &mut EnvRng,
        probs: &mut [Real],
        actions: &mut [Action],
    ) {
        self.probabilities(obs, layout, probs);
        for a in actions {
            *a = Action::ALL[rng.below(Action::COUNT)];
        }
    }
}
