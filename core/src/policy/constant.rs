//! One action every step, whatever the UAV sees: the baseline a learner
//! must beat to show it reads its observations (pressing Down on a small
//! map already earns a positive return).

use super::{ActError, Policy, batch_size};
use crate::action::Action;
use crate::math::Real;
use crate::sensors::ObsLayout;

/// Always the same action, with probability 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ConstantPolicy(pub Action);

impl Policy for ConstantPolicy {
    fn probabilities(&mut self, obs: &[Real], layout: &ObsLayout, out: &mut [Real]) -> Result<(), ActError> {
        batch_size(obs, layout, out)?;
        for p in out.chunks_exact_mut(Action::COUNT) {
            p.fill(0.0);
            p[self.0 as usize] = 1.0;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ActMode, EnvRng};

    #[test]
    fn it_presses_its_action_greedy_or_sampled() {
        let layout = ObsLayout::new(4);
        let obs = alloc::vec![0.5; 3 * layout.len()];
        let (mut probs, mut actions) = (alloc::vec![0.0; 3 * Action::COUNT], [Action::Hover; 3]);
        for a in Action::ALL {
            for mode in [ActMode::Greedy, ActMode::Sample] {
                ConstantPolicy(a).act(&obs, &layout, mode, &mut EnvRng::new(2), &mut probs, &mut actions).unwrap();
                assert_eq!(actions, [a; 3]);
            }
        }
    }
}
