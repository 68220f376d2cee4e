//! The baselines: MADDPG (Lowe et al., 2017) and independent DDPG, with
//! discrete actions through the hard straight-through Gumbel-softmax, as in
//! the PyTorch MADDPG port the paper's authors used.
//!
//! One [`Ddpg::update`]:
//! 1. critics: `MSE(Q_i(x, a), r_i + discount Q'_i(x', a'))`, the
//!    transition's discount being gamma (gamma^m for an m-step return), with
//!    a'_j the argmax of target actor j; each critic's gradient norm clipped
//!    at 0.5; Adam.
//! 2. actors: `-mean Q_i(x, a)` where agent i's own action is its Gumbel
//!    sample (straight-through) and, for MADDPG, every other agent's is the
//!    argmax of its current actor; plus 1e-3 mean(logits^2); each actor
//!    clipped at 0.5; Adam.
//! 3. soft target updates of all networks.
//!
//! x is agent i's own observation (DDPG) or all of them (MADDPG); see
//! [`crate::nets::mlp_critic`]. Rollouts explore with categorical samples,
//! which is what a hard Gumbel-softmax draws forward.
//!
//! **Deviation.** The port updates the agents one after another, each on
//! its own minibatch, so agent i's actor step sees the actors of agents
//! updated before it. Here all agents update at once on one minibatch, as
//! one batched step (every agent's loss still reaches only its own
//! networks); that is what makes an update cost one pass instead of N.

use anyhow::{Result, bail};
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor, TensorData};
use fmaac_core::nn::{Activation, ActorArch};
use fmaac_core::{Action, EnvRng, ObsLayout};

use crate::learner::{ActorCritic, Learner, LearnerState, UpdateStats};
use crate::nets::actor::ActorBank;
use crate::nets::gumbel::{gumbel_noise, gumbel_softmax_hard, one_hot_argmax};
use crate::nets::mlp_critic::{MlpCritic, joint_input, joint_input_with_own, own_input};
use crate::nets::{agent_major, grads, one_hot, to_vec};
use crate::replay::Batch;

/// The hyperparameters of MADDPG and DDPG (spec: algorithms.md; paper
/// Table 5).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DdpgHyper {
    /// The actors' architecture (MLP 128 -> 128, ReLU).
    pub actor: ActorArch,
    /// Critic width (128).
    pub hidden: usize,
    /// Discount (0.95).
    pub gamma: f64,
    /// Soft-update rate (0.01).
    pub tau: f64,
    /// Critic learning rate (0.01).
    pub lr_critic: f64,
    /// Actor learning rate (0.01).
    pub lr_actor: f64,
    /// Gumbel-softmax temperature of the actor update (1).
    pub temperature: f64,
    /// Weight of the actors' logit regulariser (0.001).
    pub logit_reg: f64,
    /// Gradient norm limit of each critic and each actor (0.5).
    pub clip: f64,
}

impl DdpgHyper {
    /// The port's settings, as the paper trains both baselines.
    pub fn paper() -> Self {
        Self {
            actor: ActorArch::Mlp { hidden: vec![128, 128], activation: Activation::Relu },
            hidden: 128,
            gamma: 0.95,
            tau: 0.01,
            lr_critic: 0.01,
            lr_actor: 0.01,
            temperature: 1.0,
            logit_reg: 0.001,
            clip: 0.5,
        }
    }

    /// Rejects settings that cannot train, naming the field.
    pub fn validate(&self) -> Result<()> {
        if self.hidden == 0 {
            bail!("hidden must be at least 1");
        }
        for (name, v) in [("gamma", self.gamma), ("tau", self.tau)] {
            if !(0.0..=1.0).contains(&v) {
                bail!("{name} must be in [0, 1], got {v}");
            }
        }
        for (name, v) in [
            ("lr_critic", self.lr_critic),
            ("lr_actor", self.lr_actor),
            ("temperature", self.temperature),
            ("clip", self.clip),
        ] {
            if !(v.is_finite() && v > 0.0) {
                bail!("{name} must be positive, got {v}");
            }
        }
        if !(self.logit_reg.is_finite() && self.logit_reg >= 0.0) {
            bail!("logit_reg must be zero or positive, got {}", self.logit_reg);
        }
        Ok(())
    }
}

/// MADDPG (`centralised`) or DDPG: actors, critics, targets, optimisers.
pub struct Ddpg {
    hyper: DdpgHyper,
    centralised: bool,
    agents: usize,
    obs_dim: usize,
    device: Device,
    nets: ActorCritic<MlpCritic>,
}

impl Ddpg {
    /// Fresh networks for `agents` agents observing `layout`, initialised
    /// from `seed` on `device`; `centralised` picks MADDPG's critic.
    pub fn new(
        hyper: DdpgHyper,
        centralised: bool,
        layout: ObsLayout,
        agents: usize,
        seed: u64,
        device: &Device,
    ) -> Result<Self> {
        hyper.validate()?;
        if agents == 0 {
            bail!("{} needs at least one agent", if centralised { "MADDPG" } else { "DDPG" });
        }
        let device = device.clone().autodiff();
        let obs_dim = layout.len();
        let per_agent = obs_dim + Action::COUNT;
        let inputs = if centralised { agents * per_agent } else { per_agent };
        let (actors, critic) = crate::nets::seeded(&device, seed, || {
            let actors = ActorBank::init(hyper.actor.clone(), layout, agents, &device);
            (actors, MlpCritic::init(agents, inputs, hyper.hidden, &device))
        });
        Ok(Self {
            nets: ActorCritic::new(
                actors,
                critic,
                AdamConfig::new().with_epsilon(1e-8).init(),
                AdamConfig::new().with_epsilon(1e-8).init(),
            ),
            hyper,
            centralised,
            agents,
            obs_dim,
            device,
        })
    }

    /// The critics' input rows for these observations and actions.
    fn critic_input(&self, obs: Tensor<3>, actions: Tensor<3>) -> Tensor<3> {
        if self.centralised { joint_input(obs, actions) } else { own_input(obs, actions) }
    }
}

impl Learner for Ddpg {
    fn update(&mut self, batch: &Batch, rng: &mut EnvRng) -> UpdateStats {
        let (n, b, d) = (self.agents, batch.size, self.obs_dim);
        let plain = self.device.clone().inner();
        let obs = agent_major(&batch.obs, n, b, d, &plain);
        let next_obs = agent_major(&batch.next_obs, n, b, d, &plain);
        let taken = one_hot(&batch.actions, n, &plain);

        // Targets, off the graph: the target actors' greedy actions.
        let next_actions = one_hot_argmax(self.nets.target_actors.forward(next_obs.clone()).inner());
        let next_q = to_vec(self.nets.target_critic.forward(self.critic_input(next_obs, next_actions).inner()));
        let y: Vec<f32> = (0..n * b)
            .map(|k| {
                let (r, discount) = (batch.rewards[k] as f64, batch.discounts[k] as f64);
                (r + discount * next_q[k] as f64) as f32
            })
            .collect();
        let y = Tensor::<3>::from_data(TensorData::new(y, [n, b, 1]), &self.device);

        // Critic step: each agent's MSE, summed, so each critic gets its own.
        let q = self.nets.critic.forward(self.critic_input(obs.clone(), taken).autodiff());
        let loss = (q - y).square().sum().div_scalar(b as f64);
        let critic_loss = to_vec(loss.clone())[0] as f64;
        let mut g = GradientsParams::from_grads(loss.backward(), &self.nets.critic);
        let norms = grads::clip_per_agent(&mut g, &self.nets.critic, n, self.hyper.clip);
        let critic_grad_norm = norms.iter().map(|x| x * x).sum::<f64>().sqrt();
        let critic = std::mem::replace(&mut self.nets.critic, self.nets.target_critic.clone());
        self.nets.critic = self.nets.critic_optim.step(self.hyper.lr_critic, critic, g);

        // Actor step: own action by Gumbel-softmax, the others greedy.
        let logits = self.nets.actors.forward(obs.clone().autodiff());
        let noise = gumbel_noise([n, b, Action::COUNT], rng, &self.device);
        let own = gumbel_softmax_hard(logits.clone(), noise, self.hyper.temperature);
        let input = if self.centralised {
            let others = one_hot_argmax(logits.clone().inner());
            joint_input_with_own(obs.autodiff(), own, others.autodiff())
        } else {
            own_input(obs.autodiff(), own)
        };
        let value = self.nets.critic.forward(input).sum().div_scalar(b as f64);
        let logit_term = logits.clone().square().sum().div_scalar((b * Action::COUNT) as f64);
        let actor_total = logit_term.mul_scalar(self.hyper.logit_reg) - value;
        let actor_loss = to_vec(actor_total.clone())[0] as f64;
        let mut g = GradientsParams::from_grads(actor_total.backward(), &self.nets.actors);
        grads::clip_per_agent(&mut g, &self.nets.actors, n, self.hyper.clip);
        let lr = self.hyper.lr_actor;
        let actors = std::mem::replace(&mut self.nets.actors, self.nets.target_actors.clone());
        self.nets.actors = self.nets.actor_optim.step(lr, actors, g);

        self.nets.soft_update_targets(self.hyper.tau);

        let log_pi = log_softmax(logits.inner(), 2);
        let entropy = -to_vec((log_pi.clone().exp() * log_pi).sum_dim(2).mean())[0] as f64;
        UpdateStats {
            critic_loss,
            actor_loss: actor_loss / n as f64,
            policy_entropy: entropy,
            attention_entropy: None,
            dissimilarity_nonzero: None,
            critic_grad_norm,
            ..UpdateStats::default()
        }
    }

    fn export_actors(&self) -> Result<Vec<fmaac_core::nn::Actor>> {
        self.nets.export_actors()
    }

    fn state(&self) -> Result<LearnerState> {
        self.nets.state()
    }

    fn restore(&mut self, state: &LearnerState) -> Result<()> {
        self.nets.restore(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::ReplayBuffer;

    /// A one-step game: agent i is paid 1 for action `2 + i`, 0 otherwise.
    /// From random play both baselines must make every actor prefer its
    /// paying action: critic fit, Gumbel straight-through gradient and
    /// actor step all pointing the right way.
    fn learns_a_bandit(centralised: bool) {
        let agents = 3;
        let layout = ObsLayout::new(4);
        let d = layout.len();
        let mut buffer = ReplayBuffer::new(agents, d, 4096);
        let mut rng = EnvRng::new(3);
        for _ in 0..2048 {
            let obs: Vec<f32> = (0..agents * d).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let acts: Vec<u8> = (0..agents).map(|_| rng.below(7) as u8).collect();
            let rewards: Vec<f32> =
                acts.iter().enumerate().map(|(i, &a)| if a as usize == 2 + i { 1.0 } else { 0.0 }).collect();
            buffer.push(&obs, &acts, &rewards, &obs, 0.0);
        }
        let hyper = DdpgHyper { hidden: 32, lr_actor: 0.003, lr_critic: 0.003, ..DdpgHyper::paper() };
        let mut learner = Ddpg::new(hyper, centralised, layout, agents, 1, &Device::flex()).unwrap();
        let mut batch = Batch::default();
        for _ in 0..300 {
            buffer.sample(128, false, &mut rng, &mut batch);
            learner.update(&batch, &mut rng);
        }
        let actors = learner.export_actors().unwrap();
        let obs: Vec<f32> = (0..d).map(|_| rng.uniform(-1.0, 1.0)).collect();
        for (i, actor) in actors.iter().enumerate() {
            let mut p = [0.0; 7];
            actor.logits(&obs, &mut p, &mut fmaac_core::nn::ActorScratch::default());
            let best = (0..7).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
            assert_eq!(best, 2 + i, "centralised {centralised}, agent {i}: {p:?}");
        }
    }

    #[test]
    fn ddpg_learns_a_bandit_from_random_play() {
        learns_a_bandit(false);
    }

    #[test]
    fn maddpg_learns_a_bandit_from_random_play() {
        learns_a_bandit(true);
    }

    #[test]
    fn a_restored_learner_updates_exactly_like_the_original() {
        let layout = ObsLayout::new(2);
        let d = layout.len();
        let mut buffer = ReplayBuffer::new(3, d, 256);
        let mut rng = EnvRng::new(5);
        for _ in 0..256 {
            let obs: Vec<f32> = (0..3 * d).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let acts: Vec<u8> = (0..3).map(|_| rng.below(7) as u8).collect();
            buffer.push(&obs, &acts, &[0.5, -1.0, 0.0], &obs, 0.95);
        }
        let mut batch = Batch::default();
        let mut a = Ddpg::new(DdpgHyper::paper(), true, layout, 3, 1, &Device::flex()).unwrap();
        for _ in 0..3 {
            buffer.sample(32, true, &mut rng, &mut batch);
            a.update(&batch, &mut rng);
        }
        let mut b = Ddpg::new(DdpgHyper::paper(), true, layout, 3, 9, &Device::flex()).unwrap();
        b.restore(&a.state().unwrap()).unwrap();
        buffer.sample(32, true, &mut rng, &mut batch);
        let (mut ra, mut rb) = (rng.clone(), rng);
        a.update(&batch, &mut ra);
        b.update(&batch, &mut rb);
        assert!(a.state().unwrap().modules == b.state().unwrap().modules, "the two learners diverged");
        // DDPG's critics have other shapes: refused, nothing changed.
        let mut c = Ddpg::new(DdpgHyper::paper(), false, layout, 3, 1, &Device::flex()).unwrap();
        let before = c.state().unwrap().modules;
        assert!(c.restore(&a.state().unwrap()).is_err());
        assert!(c.state().unwrap().modules == before);
    }
}
