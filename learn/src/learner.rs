//! What the training loop needs of a learner, whatever the algorithm:
//! updates on replay minibatches, actors to export, and a state to
//! checkpoint and restore.

use anyhow::{Result, anyhow};
use burn::module::Module;
use burn::optim::ModuleOptimizer;
use burn::tensor::Bytes;
use fmaac_core::EnvRng;
use fmaac_core::nn::Actor;

use crate::nets::actor::ActorBank;
use crate::nets::snapshot::{self, SavedParam};
use crate::nets::soft_update::soft_update;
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
    /// The critic's value of every action of every agent, `[agents, batch,
    /// 7]` agent-major, for joint observations and actions given
    /// agent-major (`[agents, batch, obs]`, `[agents, batch]`), with the
    /// others' actions as given: what `trainer diagnose` compares with
    /// Monte-Carlo returns. Learners whose critic values only the joint
    /// action (MADDPG, DDPG) say so.
    fn critic_values(&self, _obs: &[f32], _actions: &[u8], _batch: usize) -> Result<Vec<f32>> {
        Err(anyhow!("only the attention critics (MAAC, F-MAAC) value every action of an agent"))
    }
    /// The entropy weight alpha of a soft learner (fixed or learned).
    fn entropy_weight(&self) -> Option<f64> {
        None
    }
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
    /// The entropy weight used (MAAC: `1 / reward_scale`, or learned).
    #[serde(default)]
    pub alpha: Option<f64>,
    /// Mean critic value of the batch's taken actions, Q(o, a).
    #[serde(default)]
    pub q_mean: Option<f64>,
    /// Mean of the critic's targets y.
    #[serde(default)]
    pub target_mean: Option<f64>,
    /// Standard deviation of the actors' advantages over the batch.
    #[serde(default)]
    pub advantage_std: Option<f64>,
    /// PPO: the share of samples whose probability ratio left the clip
    /// range.
    #[serde(default)]
    pub clip_fraction: Option<f64>,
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

/// What every learner here holds: the actors, a critic of type `C`, their
/// target copies and one optimiser each. It saves, restores and
/// soft-updates them in one place; the learners add their update.
pub struct ActorCritic<C: Module> {
    /// The current actors (autodiff).
    pub actors: ActorBank,
    /// Their targets (no autodiff).
    pub target_actors: ActorBank,
    /// The current critic (autodiff).
    pub critic: C,
    /// Its target.
    pub target_critic: C,
    /// One Adam over every actor: Adam works per element, so this is N
    /// separate optimisers with the same settings.
    pub actor_optim: ModuleOptimizer,
    /// The critic's Adam.
    pub critic_optim: ModuleOptimizer,
}

impl<C: Module> ActorCritic<C> {
    /// Fresh networks; the targets start as copies.
    pub fn new(actors: ActorBank, critic: C, actor_optim: ModuleOptimizer, critic_optim: ModuleOptimizer) -> Self {
        let (target_actors, target_critic) = (actors.valid(), critic.valid());
        Self { target_actors, target_critic, actors, critic, actor_optim, critic_optim }
    }

    /// The actors in plain Rust.
    pub fn export_actors(&self) -> Result<Vec<Actor>> {
        self.actors.to_core()
    }

    /// A snapshot of every network and optimiser.
    pub fn state(&self) -> Result<LearnerState> {
        self.state_with(vec![], &[])
    }

    /// A snapshot of every network and optimiser, and of a learner's own
    /// extra ones (named apart from `actors`, `critic` and their targets).
    pub fn state_with(
        &self,
        mut modules: Vec<(&str, Vec<SavedParam>)>,
        optimizers: &[(&str, &ModuleOptimizer)],
    ) -> Result<LearnerState> {
        modules.extend([
            ("actors", snapshot::save(&self.actors)),
            ("critic", snapshot::save(&self.critic)),
            ("target_actors", snapshot::save(&self.target_actors)),
            ("target_critic", snapshot::save(&self.target_critic)),
        ]);
        let mut optims = vec![("actors", &self.actor_optim), ("critic", &self.critic_optim)];
        optims.extend_from_slice(optimizers);
        LearnerState::new(modules, &optims)
    }

    /// Puts a snapshot back; on error nothing changes.
    pub fn restore(&mut self, state: &LearnerState) -> Result<()> {
        let critic = snapshot::load(self.critic.clone(), state.module("critic")?)?;
        let target_critic = snapshot::load(self.target_critic.clone(), state.module("target_critic")?)?;
        let critic_optim = state.optimizer(&self.critic_optim, "critic")?;
        let actors = snapshot::load(self.actors.clone(), state.module("actors")?)?;
        let target_actors = snapshot::load(self.target_actors.clone(), state.module("target_actors")?)?;
        let actor_optim = state.optimizer(&self.actor_optim, "actors")?;
        (self.critic, self.target_critic, self.critic_optim) = (critic, target_critic, critic_optim);
        (self.actors, self.target_actors, self.actor_optim) = (actors, target_actors, actor_optim);
        Ok(())
    }

    /// `theta' <- (1 - tau) theta' + tau theta` for the critic and every
    /// actor.
    pub fn soft_update_targets(&mut self, tau: f64) {
        self.target_critic = soft_update(self.target_critic.clone(), &self.critic, tau);
        self.target_actors = soft_update(self.target_actors.clone(), &self.actors, tau);
    }
}
