//! What the training loop needs of a learner, whatever the algorithm:
//! updates on replay minibatches, actors to export, and a state to
//! checkpoint and restore.

use anyhow::{Result, anyhow};
use burn::optim::ModuleOptimizer;
use burn::tensor::Bytes;
use fmaac_core::EnvRng;
use fmaac_core::nn::Actor;

use crate::nets::snapshot::SavedParam;
use crate::replay::Batch;

/// A learner of decentralised actors (MAAC, F-MAAC, MADDPG, DDPG).
pub trait Learner {
    /// One update on `batch`; all sampling draws from `rng`.
    fn update(&mut self, batch: &Batch, rng: &mut EnvRng) -> UpdateStats;
    /// The actors in plain Rust, for a policy file or for rollouts.
    fn export_actors(&self) -> Result<Vec<Actor>>;
    /// A snapshot of every network and optimiser.
    fn state(&self) -> Result<LearnerState>;
    /// Puts a snapshot back; on error the learner is left as it was.
    fn restore(&mut self, state: &LearnerState) -> Result<()>;
}

/// What one update measured, for the training log.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UpdateStats {
    /// The critic's loss (MSE summed over agents, with MAAC's regulariser).
    pub critic_loss: f64,
    /// The actors' loss, averaged over agents.
    pub actor_loss: f64,
    /// Mean entropy of the actors' policies on the batch (nats).
    pub policy_entropy: f64,
    /// Mean entropy of the critic's attention over the other agents (nats;
    /// attention critics only).
    pub attention_entropy: Option<f64>,
    /// Fraction of non-zero dissimilarity weights (F-MAAC only).
    pub dissimilarity_nonzero: Option<f64>,
    /// The critic's gradient norm before clipping.
    pub critic_grad_norm: f64,
}

/// Everything a checkpoint holds of a learner: named parameter sets and
/// named optimiser states (burn's own byte format).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LearnerState {
    /// Parameters of each network, by name.
    pub modules: Vec<(String, Vec<SavedParam>)>,
    /// Optimiser states, by name.
    pub optimizers: Vec<(String, Vec<u8>)>,
}

impl LearnerState {
    /// A state of named networks and optimisers, sorted by name (the order
    /// a checkpoint file reads them back in).
    pub fn new(modules: Vec<(&str, Vec<SavedParam>)>, optimizers: &[(&str, &ModuleOptimizer)]) -> Result<Self> {
        let mut modules: Vec<_> = modules.into_iter().map(|(n, p)| (n.to_string(), p)).collect();
        let mut optimizers = optimizers
            .iter()
            .map(|(name, o)| {
                let b = o.into_bytes().map_err(|e| anyhow!("cannot serialise optimiser {name}: {e:?}"))?;
                Ok((name.to_string(), b.to_vec()))
            })
            .collect::<Result<Vec<_>>>()?;
        modules.sort_by(|a, b| a.0.cmp(&b.0));
        optimizers.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(Self { modules, optimizers })
    }

    /// The parameters of network `name`.
    pub fn module(&self, name: &str) -> Result<&[SavedParam]> {
        self.modules
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| &p[..])
            .ok_or_else(|| anyhow!("the checkpoint has no network {name}"))
    }

    /// `like` with the saved state of optimiser `name`.
    pub fn optimizer(&self, like: &ModuleOptimizer, name: &str) -> Result<ModuleOptimizer> {
        let bytes = self
            .optimizers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, b)| Bytes::from_bytes_vec(b.clone()))
            .ok_or_else(|| anyhow!("the checkpoint has no optimiser state {name}"))?;
        like.clone().from_bytes(bytes).map_err(|e| anyhow!("optimiser state {name}: {e:?}"))
    }
}
