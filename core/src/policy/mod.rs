//! Decentralised policies: each UAV's action from its own observation.
//!
//! A [`Policy`] maps a batch of observations (one row per UAV, laid out as
//! [`ObsLayout`] says) to action probabilities; [`Policy::act`] turns them
//! into actions, greedily or by sampling with the caller's RNG.

mod constant;
mod heuristic;
mod neural;
mod random;

pub use constant::ConstantPolicy;
pub use heuristic::HeuristicPolicy;
pub use neural::{NeuralPolicy, softmax};
pub use random::RandomPolicy;

use crate::action::Action;
use crate::math::Real;
use crate::rng::EnvRng;
use crate::sensors::ObsLayout;

/// Why a policy could not choose actions. Nothing was chosen.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ActError {
    /// The buffers do not describe one batch of UAVs.
    Batch {
        /// What does not fit: "observations", "probabilities" or "actions".
        buffer: &'static str,
        /// Its length.
        got: usize,
        /// The length the observations' layout asks for.
        expected: usize,
    },
    /// A UAV's action probabilities are not numbers (NaN, infinite, or all
    /// zero): a diverged network or a corrupted observation.
    NotANumber {
        /// The UAV (row of the batch).
        uav: usize,
        /// The actor that drives it, for neural policies.
        actor: Option<usize>,
    },
}

impl core::fmt::Display for ActError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Batch { buffer, got, expected } => {
                write!(f, "{buffer} hold {got} values where the batch needs {expected}")
            }
            Self::NotANumber { uav, actor: Some(actor) } => {
                write!(f, "actor {actor} gave UAV {uav} action probabilities that are not numbers")
            }
            Self::NotANumber { uav, actor: None } => {
                write!(f, "UAV {uav}'s action probabilities are not numbers")
            }
        }
    }
}

impl core::error::Error for ActError {}

/// The number of UAVs in a batch of observations, checked against the
/// probability buffer: `obs` holds whole rows of `layout.len()` and `probs`
/// `Action::COUNT` per row.
pub fn batch_size(obs: &[Real], layout: &ObsLayout, probs: &[Real]) -> Result<usize, ActError> {
    let len = layout.len();
    if len == 0 || obs.len() % len != 0 {
        let expected = len * obs.len().div_ceil(len.max(1)).max(1);
        return Err(ActError::Batch { buffer: "observations", got: obs.len(), expected });
    }
    let uavs = obs.len() / len;
    if probs.len() != uavs * Action::COUNT {
        return Err(ActError::Batch { buffer: "probabilities", got: probs.len(), expected: uavs * Action::COUNT });
    }
    Ok(uavs)
}

/// [`batch_size`] for a whole [`Policy::act`] call: `actions` must hold one
/// action per UAV too.
pub fn act_batch_size(obs: &[Real], layout: &ObsLayout, probs: &[Real], actions: &[Action]) -> Result<usize, ActError> {
    let uavs = batch_size(obs, layout, probs)?;
    if actions.len() != uavs {
        return Err(ActError::Batch { buffer: "actions", got: actions.len(), expected: uavs });
    }
    Ok(uavs)
}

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
    /// Buffers that are not one batch ([`batch_size`]) are an error.
    fn probabilities(&mut self, obs: &[Real], layout: &ObsLayout, out: &mut [Real]) -> Result<(), ActError>;

    /// Chooses one action per UAV; `probs` is scratch space of
    /// `Action::COUNT` floats per UAV, left holding the probabilities.
    /// On an error no action has changed.
    fn act(
        &mut self,
        obs: &[Real],
        layout: &ObsLayout,
        mode: ActMode,
        rng: &mut EnvRng,
        probs: &mut [Real],
        actions: &mut [Action],
    ) -> Result<(), ActError> {
        act_batch_size(obs, layout, probs, actions)?;
        self.probabilities(obs, layout, probs)?;
        for (uav, p) in probs.chunks_exact(Action::COUNT).enumerate() {
            if !valid_probabilities(p) {
                return Err(ActError::NotANumber { uav, actor: self.actor_of(uav) });
            }
        }
        for (a, p) in actions.iter_mut().zip(probs.chunks_exact(Action::COUNT)) {
            *a = choose(p, mode, rng).unwrap_or_default();
        }
        Ok(())
    }

    /// Which of the policy's actors drives UAV `uav`, for error messages
    /// (`None` for policies without actors).
    fn actor_of(&self, _uav: usize) -> Option<usize> {
        None
    }
}

/// Whether `p` can be chosen from: finite, non-negative, with a positive sum.
fn valid_probabilities(p: &[Real]) -> bool {
    let sum: Real = p.iter().sum();
    p.iter().all(|x| x.is_finite() && *x >= 0.0) && sum.is_finite() && sum > 0.0
}

/// Whether a policy that decides every `period` physics steps chooses anew
/// at episode step `step`: at steps 0, k, 2k, ...; in between it holds its
/// action. A period of 0 reads as 1.
pub fn decides_at(step: u32, period: u32) -> bool {
    step % period.max(1) == 0
}

/// Why [`play`] stopped early.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PlayError {
    /// The policy could not act.
    Act(ActError),
    /// The environment refused the step.
    Step(crate::StepError),
}

impl core::fmt::Display for PlayError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Act(e) => e.fmt(f),
            Self::Step(e) => e.fmt(f),
        }
    }
}

impl core::error::Error for PlayError {}

impl From<ActError> for PlayError {
    fn from(e: ActError) -> Self {
        Self::Act(e)
    }
}

impl From<crate::StepError> for PlayError {
    fn from(e: crate::StepError) -> Self {
        Self::Step(e)
    }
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
) -> Result<(), PlayError> {
    play_watched(env, policy, mode, rng, steps, period, &mut |_| {})
}

/// [`play`], showing `watch` the environment before every step and once
/// after the last (so each call sees the events of the step before it and
/// the state the next step starts from): how diagnostics read an episode
/// without playing another one.
pub fn play_watched(
    env: &mut crate::Env,
    policy: &mut dyn Policy,
    mode: ActMode,
    rng: &mut EnvRng,
    steps: u32,
    period: u32,
    watch: &mut dyn FnMut(&crate::Env),
) -> Result<(), PlayError> {
    let n = env.config().num_agents;
    let layout = *env.layout();
    let (mut actions, mut probs) = (alloc::vec![Action::Hover; n], alloc::vec![0.0; n * Action::COUNT]);
    for t in 0..steps {
        if env.is_done() {
            break;
        }
        watch(env);
        // A fresh decision at the first step played, whatever the clock says.
        if t == 0 || decides_at(env.steps(), period) {
            policy.act(env.observations(), &layout, mode, rng, &mut probs, &mut actions)?;
        }
        env.step(&actions)?;
    }
    watch(env);
    Ok(())
}

/// Plays one whole evaluation episode in `env`: resets it from `seed` and
/// plays `policy` for the config's `episode_len` steps, deciding every
/// `period` steps, with the sampling stream that seed gives. Every
/// evaluation (`trainer eval`, the playground's, the learning tests) plays
/// episode `seed` this way, so the same policy and seed give the same
/// metrics everywhere.
pub fn play_episode(
    env: &mut crate::Env,
    policy: &mut dyn Policy,
    mode: ActMode,
    seed: u64,
    period: u32,
) -> Result<(), PlayError> {
    play_episode_watched(env, policy, mode, seed, period, &mut |_| {})
}

/// [`play_episode`] with a watcher, as [`play_watched`] calls it.
pub fn play_episode_watched(
    env: &mut crate::Env,
    policy: &mut dyn Policy,
    mode: ActMode,
    seed: u64,
    period: u32,
    watch: &mut dyn FnMut(&crate::Env),
) -> Result<(), PlayError> {
    env.reset(seed);
    let mut rng = EnvRng::new(seed ^ 0x9E37_79B9_7F4A_7C15);
    let steps = env.config().episode_len;
    play_watched(env, policy, mode, &mut rng, steps, period, watch)
}

/// The action that `mode` picks from one UAV's probabilities; `None` when
/// they are not probabilities (NaN, infinite, negative or all zero).
pub fn choose(p: &[Real], mode: ActMode, rng: &mut EnvRng) -> Option<Action> {
    if p.len() != Action::COUNT || !valid_probabilities(p) {
        return None;
    }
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
    Action::from_index(index)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn greedy_takes_the_first_maximum_and_sampling_follows_the_weights() {
        let p = [0.1, 0.3, 0.3, 0.0, 0.0, 0.2, 0.1];
        let mut rng = EnvRng::new(5);
        assert_eq!(choose(&p, ActMode::Greedy, &mut rng), Some(Action::Forward));
        let mut counts = [0usize; 7];
        for _ in 0..20_000 {
            counts[choose(&p, ActMode::Sample, &mut rng).unwrap() as usize] += 1;
        }
        assert_eq!((counts[3], counts[4]), (0, 0));
        for (c, want) in counts.iter().zip(p) {
            assert!((*c as f32 / 20_000.0 - want).abs() < 0.015, "{counts:?}");
        }
    }

    #[test]
    fn no_action_is_chosen_from_what_is_not_a_distribution() {
        let mut rng = EnvRng::new(5);
        let nan = [Real::NAN; 7];
        let mut one_nan = [0.1; 7];
        one_nan[3] = Real::NAN;
        let negative = [-0.5, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0];
        for bad in [&nan[..], &one_nan, &[0.0; 7], &[Real::INFINITY; 7], &negative, &[0.5; 3]] {
            for mode in [ActMode::Greedy, ActMode::Sample] {
                assert_eq!(choose(bad, mode, &mut rng), None, "{bad:?} {mode:?}");
            }
        }
    }

    /// A policy whose probabilities are whatever it is told.
    struct Fixed(Real);

    impl Policy for Fixed {
        fn probabilities(&mut self, obs: &[Real], layout: &ObsLayout, out: &mut [Real]) -> Result<(), ActError> {
            batch_size(obs, layout, out)?;
            out.fill(self.0);
            Ok(())
        }
    }

    #[test]
    fn act_checks_the_batch_and_the_probabilities_and_changes_nothing_on_error() {
        let layout = ObsLayout::new(4);
        let obs = alloc::vec![0.0; 3 * layout.len()];
        let mut probs = alloc::vec![0.0; 3 * Action::COUNT];
        let mut actions = [Action::Up; 3];
        let mut rng = EnvRng::new(1);
        let mut act = |p: &mut dyn Policy, obs: &[Real], probs: &mut [Real], actions: &mut [Action]| {
            p.act(obs, &layout, ActMode::Greedy, &mut rng, probs, actions)
        };
        let short = act(&mut Fixed(0.1), &obs[..obs.len() - 1], &mut probs, &mut actions);
        assert_eq!(
            short,
            Err(ActError::Batch { buffer: "observations", got: 3 * layout.len() - 1, expected: 3 * layout.len() })
        );
        let few = act(&mut Fixed(0.1), &obs, &mut probs[..7], &mut actions);
        assert!(matches!(few, Err(ActError::Batch { buffer: "probabilities", .. })), "{few:?}");
        let two = act(&mut Fixed(0.1), &obs, &mut probs, &mut actions[..2]);
        assert!(matches!(two, Err(ActError::Batch { buffer: "actions", got: 2, expected: 3 })), "{two:?}");
        let nan = act(&mut Fixed(Real::NAN), &obs, &mut probs, &mut actions);
        assert_eq!(nan, Err(ActError::NotANumber { uav: 0, actor: None }));
        assert_eq!(actions, [Action::Up; 3], "nothing was chosen");
        act(&mut Fixed(0.1), &obs, &mut probs, &mut actions).unwrap();
        assert_eq!(actions, [Action::Hover; 3]);
        assert!(alloc::format!("{}", nan.unwrap_err()).contains("UAV 0"));
    }
}
