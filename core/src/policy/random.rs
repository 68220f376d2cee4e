//! Uniformly random actions: the floor any learner must beat.

use super::{ActError, ActMode, Policy, act_batch_size, batch_size};
use crate::action::Action;
use crate::math::Real;
use crate::rng::EnvRng;
use crate::sensors::ObsLayout;

/// Every action equally likely, always sampled (greedy play of a uniform
/// distribution would only ever hover).
#[derive(Clone, Copy, Debug, Default)]
pub struct RandomPolicy;

impl Policy for RandomPolicy {
    fn probabilities(&mut self, obs: &[Real], layout: &ObsLayout, out: &mut [Real]) -> Result<(), ActError> {
        batch_size(obs, layout, out)?;
        out.fill(1.0 / Action::COUNT as Real);
        Ok(())
    }

    fn act(
        &mut self,
        obs: &[Real],
        layout: &ObsLayout,
        _mode: ActMode,
        rng: &mut EnvRng,
        probs: &mut [Real],
        actions: &mut [Action],
    ) -> Result<(), ActError> {
        act_batch_size(obs, layout, probs, actions)?;
        self.probabilities(obs, layout, probs)?;
        for a in actions {
            *a = Action::ALL[rng.below(Action::COUNT)];
        }
        Ok(())
    }
}
