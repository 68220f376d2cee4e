//! Decentralised policies: each UAV's action from its own observation.
//!
//! A [`Policy`] maps a batch of observations (one row per UAV, laid out as
//! [`ObsLayout`] says) to action probabilities; [`Policy::act`] turns them
//! into actions, greedily or by sampling with the caller's RNG.

mod heuristic;
mod neural;
mod random;

pub use heuristic::HeuristicPolicy;
pub use neural::{NeuralPolicy, softmax};
pub use random::RandomPolicy;

use crate::action::Action;
use crate::math::Real;
use crate::rng::EnvRng;
use crate::sensors::ObsLayout;

/// How probabilities become actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ActMode {
    /// The most probable action (evaluation).
    #[default]
    Greedy,
    /// A draw from the probabilities (exploration, stochastic play).
    Sample,
}

/// A decentralised policy over a batch of UAVs.
pub trait Policy {
    /// Writes each UAV's action probabilities (`Action::COUNT` per UAV,
    /// summing to 1) for the observations `obs` (`layout.len()` per UAV).
    fn probabilities(&mut self, obs: &[Real], layout: &ObsLayout, out: &mut [Real]);

    /// Chooses one action per UAV; `probs` is scratch space of
    /// `Action::COUNT` floats per UAV, left holding the probabilities.
    fn act(
        &mut self,
        obs: &[Real],
        layout: &ObsLayout,
        mode: ActMode,
        rng: &mut EnvRng,
        probs: &mut [Real],
        actions: &mut [Action],
    ) {
        self.probabilities(obs, layout, probs);
        for (a, p) in actions.iter_mut().zip(probs.chunks_exact(Action::COUNT)) {
            *a = choose(p, mode, rng);
        }
    }
}

/// Whether a policy that decides every `period` physics steps chooses anew
/// at episode step `step`: at steps 0, k, 2k, ...; in between it holds its
/// action. A period of 0 reads as 1.
pub fn decides_at(step: u32, period: u32) -> bool {
    step % period.max(1) == 0
}

/// Plays `policy` in `env` from its current state until the episode ends or
/// `steps` steps have passed, whichever is first. The policy decides every
/// `period` steps of the episode ([`decides_at`]) and its actions are held
/// in between; `steps` counts physics steps.
pub fn play(
    env: &mut crate::Env,
    policy: &mut dyn Policy,
    mode: ActMode,
    rng: &mut EnvRng,
    steps: u32,
    period: u32,
) -> Result<(), crate::StepError> {
    let n = env.config().num_agents;
    let layout = *env.layout();
    let (mut actions, mut probs) = (alloc::vec![Action::Hover; n], alloc::vec![0.0; n * Action::COUNT]);
    for t in 0..steps {
        if env.is_done() {
            break;
        }
        // A fresh decision at the first step played, whatever the clock says.
        if t == 0 || decides_at(env.steps(), period) {
            policy.act(env.observations(), &layout, mode, rng, &mut probs, &mut actions);
        }
        env.step(&actions)?;
    }
    Ok(())
}

/// The action that `mode` picks from one UAV's probabilities.
pub fn choose(p: &[Real], mode: ActMode, rng: &mut EnvRng) -> Action {
    let index = match mode {
        ActMode::Greedy => {
            let mut best = 0;
            for (i, &x) in p.iter().enumerate() {
                if x > p[best] {
                    best = i;
                }
            }
            best
        }
        ActMode::Sample => {
            let mut u = rng.unit() * p.iter().sum::<Real>();
            let mut pick = p.len() - 1;
            for (i, &x) in p.iter().enumerate() {
                if u < x {
                    pick = i;
                    break;
                }
                u -= x;
            }
            pick
        }
    };
    Action::from_index(index).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn greedy_takes_the_first_maximum_and_sampling_follows_the_weights() {
        let p = [0.1, 0.3, 0.3, 0.0, 0.0, 0.2, 0.1];
        let mut rng = EnvRng::new(5);
        assert_eq!(choose(&p, ActMode::Greedy, &mut rng), Action::Forward);
        let mut counts = [0usize; 7];
        for _ in 0..20_000 {
            counts[choose(&p, ActMode::Sample, &mut rng) as usize] += 1;
        }
        assert_eq!((counts[3], counts[4]), (0, 0));
        for (c, want) in counts.iter().zip(p) {
            assert!((*c as f32 / 20_000.0 - want).abs() < 0.015, "{counts:?}");
        }
    }
}
