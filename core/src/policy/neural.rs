//! Trained actors as a [`Policy`]: softmax over each actor's logits.

use alloc::vec::Vec;

use super::{ActError, Policy, batch_size};
use crate::action::Action;
use crate::math::Real;
use crate::nn::{Actor, ActorScratch};
use crate::sensors::ObsLayout;

/// Decentralised neural actors. UAV `u` is driven by actor
/// `u % actors.len()`, so a file trained with 5 UAVs drives any number.
#[derive(Clone, Debug)]
pub struct NeuralPolicy {
    actors: Vec<Actor>,
    scratch: ActorScratch,
}

impl NeuralPolicy {
    /// A policy over these actors (at least one; they share one layout).
    pub fn new(actors: Vec<Actor>) -> Self {
        Self { actors, scratch: ActorScratch::default() }
    }

    /// The actors.
    pub fn actors(&self) -> &[Actor] {
        &self.actors
    }

    /// The raw logits of UAV `u`'s actor for its observation `obs`.
    pub fn logits(&mut self, u: usize, obs: &[Real], out: &mut [Real]) {
        if self.actors.is_empty() {
            out.fill(0.0);
            return;
        }
        self.actors[u % self.actors.len()].logits(obs, out, &mut self.scratch);
    }
}

/// Numerically stable softmax in place.
pub fn softmax(x: &mut [Real]) {
    let max = x.iter().copied().fold(Real::NEG_INFINITY, Real::max);
    let mut sum = 0.0;
    for v in x.iter_mut() {
        *v = libm::expf(*v - max);
        sum += *v;
    }
    for v in x.iter_mut() {
        *v /= sum;
    }
}

impl Policy for NeuralPolicy {
    /// NaN or infinite logits (a diverged network, or a file whose weights
    /// passed validation but overflow on this input) are an error naming
    /// the actor, not a silent Hover.
    fn probabilities(&mut self, obs: &[Real], layout: &ObsLayout, out: &mut [Real]) -> Result<(), ActError> {
        batch_size(obs, layout, out)?;
        for (u, (row, p)) in obs.chunks_exact(layout.len()).zip(out.chunks_exact_mut(Action::COUNT)).enumerate() {
            self.logits(u, row, p);
            if !p.iter().all(|x| x.is_finite()) {
                return Err(ActError::NotANumber { uav: u, actor: self.actor_of(u) });
            }
            softmax(p);
        }
        Ok(())
    }

    fn actor_of(&self, uav: usize) -> Option<usize> {
        (!self.actors.is_empty()).then(|| uav % self.actors.len())
    }
}
