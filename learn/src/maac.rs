//! The MAAC learner (Iqbal & Sha, 2019) and F-MAAC, which is MAAC with the
//! sensor-fusion actor and the critic's dissimilarity layer.
//!
//! One [`Maac::update`] is one minibatch step of the reference code:
//! 1. critic: `sum_i MSE(Q_i(o, a), y_i)` + attention regulariser, with
//!    `y_i = r_i + gamma Q'_i(o', a') - alpha log pi'_i(a'_i)`, a' sampled
//!    from the target actors, `alpha = 1 / reward_scale`; the shared parts'
//!    gradients scaled by 1/N, the total norm clipped at 10 N, Adam.
//! 2. actors: actions re-sampled from the current actors, the baseline
//!    `b_i = sum_a pi_i(a) Q_i(o, a)` from the updated critic, `loss_i =
//!    mean(log pi_i(a_i) stopgrad(alpha log pi_i(a_i) - A_i))` + 1e-3
//!    mean(logits^2); each actor's norm clipped at 0.5, Adam.
//! 3. with a target entropy, a step of the learned temperature alpha
//!    ([`Temperature`]); then soft target updates of the critic and every
//!    actor.
//!
//! With parameter sharing one actor drives every agent and the critic's
//! per-agent layers are one layer applied to every agent
//! ([`crate::nets::agent_linear::AgentLinear`] of one agent).
//!
//! Episodes end by their time limit only, which is not a terminal state,
//! so targets always bootstrap (the reference's particle tasks have no
//! terminal states either). Each transition carries the discount of its
//! bootstrap (gamma, gamma^m for an m-step return, 0 at a terminal state),
//! so `y_i = r_i + discount Q'_i(o', a') - alpha log pi'_i(a'_i)`.
//!
//! All sampling uses the caller's [`EnvRng`], so an update is a pure
//! function of the learner's state, the batch and that stream.

use anyhow::{Result, bail};
use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer, decay::WeightDecayConfig};
use burn::tensor::activation::log_softmax;
use burn::tensor::{Device, Tensor, TensorData};
use fmaac_core::nn::ActorArch;
use fmaac_core::{Action, EnvRng, ObsLayout};

use crate::learner::{ActorCritic, Learner, LearnerState, UpdateStats};
use crate::nets::actor::ActorBank;
use crate::nets::advantage::advantage;
use crate::nets::critic::{AttentionCritic, CriticShape, Dissimilarity, attention_regulariser};
use crate::nets::dissimilarity::nonzero_fraction;
use crate::nets::snapshot;
use crate::nets::temperature::Temperature;
use crate::nets::{agent_major, grads, one_hot, to_vec};
use crate::profile::{Phase, Span, time};
use crate::replay::Batch;

/// MAAC's hyperparameters (spec: algorithms.md; paper Table 5).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaacHyper {
    /// The actors' architecture (MAAC: MLP; F-MAAC: sensor fusion).
    pub actor: ActorArch,
    /// The critic's dissimilarity layer (MAAC: off).
    pub dissimilarity: Dissimilarity,
    /// Critic width (128).
    pub hidden: usize,
    /// Attention heads (4).
    pub heads: usize,
    /// Discount (0.99).
    pub gamma: f64,
    /// Soft-update rate (0.001).
    pub tau: f64,
    /// Critic learning rate (0.001).
    pub lr_critic: f64,
    /// Actor learning rate (0.001).
    pub lr_actor: f64,
    /// Reward scale; the entropy weight alpha is its inverse (100).
    pub reward_scale: f64,
    /// The critic's Adam weight decay (0.001).
    pub critic_weight_decay: f64,
    /// Weight of the attention regulariser (0.001).
    pub attention_reg: f64,
    /// Weight of the actors' logit regulariser (0.001).
    pub logit_reg: f64,
    /// The critic's gradient norm limit per agent (10, times N).
    pub critic_clip_per_agent: f64,
    /// Each actor's gradient norm limit (0.5).
    pub actor_clip: f64,
    /// Parameter sharing across the homogeneous UAVs: one actor drives
    /// every UAV (its policy file holds one actor, for any team size) and
    /// the critic's per-agent parts are shared too (off: the paper's one
    /// network per agent).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub shared: bool,
    /// Learn the entropy weight alpha toward this mean policy entropy
    /// (nats), as discrete soft actor-critic does, starting from
    /// `1 / reward_scale` (none: the paper's fixed `alpha = 1 /
    /// reward_scale`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_entropy: Option<f64>,
}

impl MaacHyper {
    /// MAAC as the paper trains it.
    pub fn maac() -> Self {
        Self {
            actor: ActorArch::maac(),
            dissimilarity: Dissimilarity::Off,
            hidden: 128,
            heads: 4,
            gamma: 0.99,
            tau: 0.001,
            lr_critic: 0.001,
            lr_actor: 0.001,
            reward_scale: 100.0,
            critic_weight_decay: 0.001,
            attention_reg: 0.001,
            logit_reg: 0.001,
            critic_clip_per_agent: 10.0,
            actor_clip: 0.5,
            shared: false,
            target_entropy: None,
        }
    }

    /// F-MAAC: the fusion actor and the dissimilarity layer (the variant on
    /// pre-activation encodings, since eq. 16 as written passes no signal).
    pub fn fmaac() -> Self {
        Self { actor: ActorArch::fusion(), dissimilarity: Dissimilarity::PreActivation, ..Self::maac() }
    }

    /// Rejects settings that cannot train, naming the field.
    pub fn validate(&self) -> Result<()> {
        if self.hidden == 0 || self.heads == 0 || self.hidden % self.heads != 0 {
            bail!("hidden ({}) must be a positive multiple of heads ({})", self.hidden, self.heads);
        }
        for (name, v) in [("gamma", self.gamma), ("tau", self.tau)] {
            if !(0.0..=1.0).contains(&v) {
                bail!("{name} must be in [0, 1], got {v}");
            }
        }
        for (name, v) in [
            ("lr_critic", self.lr_critic),
            ("lr_actor", self.lr_actor),
            ("reward_scale", self.reward_scale),
            ("critic_clip_per_agent", self.critic_clip_per_agent),
            ("actor_clip", self.actor_clip),
        ] {
            if !(v.is_finite() && v > 0.0) {
                bail!("{name} must be positive, got {v}");
            }
        }
        if let Some(h) = self.target_entropy {
            let most = (Action::COUNT as f64).ln();
            if !(h.is_finite() && (0.0..most).contains(&h)) {
                bail!("target_entropy must be in [0, ln 7 = {most:.3}) nats, got {h}");
            }
        }
        for (name, v) in [
            ("critic_weight_decay", self.critic_weight_decay),
            ("attention_reg", self.attention_reg),
            ("logit_reg", self.logit_reg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{name} must be zero or positive, got {v}");
            }
        }
        Ok(())
    }
}

/// Actors, critic, their targets and optimisers.
pub struct Maac {
    hyper: MaacHyper,
    agents: usize,
    obs_dim: usize,
    device: Device,
    nets: ActorCritic<AttentionCritic>,
    /// The learned entropy weight and its Adam, with `target_entropy`.
    temperature: Option<(Temperature, ModuleOptimizer)>,
}

/// The checkpoint name of the learned temperature and its optimiser.
const TEMPERATURE: &str = "temperature";

/// Samples one action per row of log-probabilities (with core's
/// [`fmaac_core::policy::choose`], as the rollouts do); returns the actions
/// and their log-probabilities.
fn sample_rows(log_probs: &[f32], rng: &mut EnvRng) -> (Vec<u8>, Vec<f32>) {
    log_probs
        .chunks_exact(Action::COUNT)
        .map(|lp| {
            let mut p = [0.0f32; Action::COUNT];
            for (p, l) in p.iter_mut().zip(lp) {
                *p = l.exp();
            }
            // NaN here means the actor diverged; the next rollout stops the
            // run with an error naming it (`ActError::NotANumber`), so any
            // index keeps this update's shapes until then.
            let pick = fmaac_core::policy::choose(&p, fmaac_core::ActMode::Sample, rng).map_or(0, |a| a as usize);
            (pick as u8, lp[pick])
        })
        .unzip()
}

impl Maac {
    /// Fresh networks for `agents` agents observing `layout`, initialised
    /// from `seed` on `device` (autodiff is added here).
    pub fn new(hyper: MaacHyper, layout: ObsLayout, agents: usize, seed: u64, device: &Device) -> Result<Self> {
        hyper.validate()?;
        if agents == 0 {
            bail!("MAAC needs at least one agent");
        }
        let device = device.clone().autodiff();
        let shape = CriticShape {
            agents,
            obs_dim: layout.len(),
            hidden: hyper.hidden,
            heads: hyper.heads,
            dissimilarity: hyper.dissimilarity,
            shared: hyper.shared,
        };
        let (actors, critic) = crate::nets::seeded(&device, seed, || {
            let actors = ActorBank::init(hyper.actor.clone(), layout, if hyper.shared { 1 } else { agents }, &device);
            (actors, AttentionCritic::init(shape, &device))
        });
        let critic_optim = AdamConfig::new()
            .with_epsilon(1e-8)
            .with_weight_decay(
                (hyper.critic_weight_decay > 0.0).then(|| WeightDecayConfig::new(hyper.critic_weight_decay as f32)),
            )
            .init();
        let actor_optim = AdamConfig::new().with_epsilon(1e-8).init();
        let temperature = hyper.target_entropy.map(|_| {
            (Temperature::new(1.0 / hyper.reward_scale, &device), AdamConfig::new().with_epsilon(1e-8).init())
        });
        Ok(Self {
            obs_dim: layout.len(),
            hyper,
            agents,
            device,
            nets: ActorCritic::new(actors, critic, actor_optim, critic_optim),
            temperature,
        })
    }

    /// The hyperparameters.
    pub fn hyper(&self) -> &MaacHyper {
        &self.hyper
    }

    /// The current actors (an autodiff module).
    pub fn actors(&self) -> &ActorBank {
        &self.nets.actors
    }
}

impl Learner for Maac {
    fn export_actors(&self) -> Result<Vec<fmaac_core::nn::Actor>> {
        self.nets.export_actors()
    }

    fn state(&self) -> Result<LearnerState> {
        match &self.temperature {
            Some((t, optim)) => self.nets.state_with(vec![(TEMPERATURE, snapshot::save(t))], &[(TEMPERATURE, optim)]),
            None => self.nets.state(),
        }
    }

    fn restore(&mut self, state: &LearnerState) -> Result<()> {
        let temperature = match &self.temperature {
            Some((t, optim)) => {
                Some((snapshot::load(t.clone(), state.module(TEMPERATURE)?)?, state.optimizer(optim, TEMPERATURE)?))
            }
            None => None,
        };
        self.nets.restore(state)?;
        self.temperature = temperature;
        Ok(())
    }

    fn critic_values(&self, obs: &[f32], actions: &[u8], batch: usize) -> Result<Vec<f32>> {
        let (n, d) = (self.agents, self.obs_dim);
        if obs.len() != n * batch * d || actions.len() != n * batch {
            bail!("critic_values: {} observations and {} actions for {n} agents x {batch}", obs.len(), actions.len());
        }
        let plain = self.device.clone().inner();
        let out = self.nets.critic.valid().forward(agent_major(obs, n, batch, d, &plain), one_hot(actions, n, &plain));
        Ok(to_vec(out.q))
    }

    fn entropy_weight(&self) -> Option<f64> {
        Some(match &self.temperature {
            Some((t, _)) => t.alpha(),
            None => 1.0 / self.hyper.reward_scale,
        })
    }

    /// One update on `batch` (see the module docs).
    fn update(&mut self, batch: &Batch, rng: &mut EnvRng) -> UpdateStats {
        let (n, b, d) = (self.agents, batch.size, self.obs_dim);
        let alpha = match &self.temperature {
            Some((t, _)) => t.alpha(),
            None => 1.0 / self.hyper.reward_scale,
        };
        let plain = self.device.clone().inner();
        let obs = agent_major(&batch.obs, n, b, d, &plain);
        let next_obs = agent_major(&batch.next_obs, n, b, d, &plain);
        let taken = one_hot(&batch.actions, n, &self.device);

        // Targets y_i, computed off the graph, while the critic's forward
        // pass builds its graph on the other core (the two are
        // independent until the loss; each alone keeps about 1.3 of 2
        // cores busy).
        let targets = || {
            let _targets = Span::new(Phase::Targets);
            let (next_actions, next_log_pi) =
                sample_rows(&to_vec(log_softmax(self.nets.target_actors.forward(next_obs.clone()), 2)), rng);
            let next_actions = one_hot(&next_actions, n, &plain);
            let next_q =
                to_vec((self.nets.target_critic.forward(next_obs, next_actions.clone()).q * next_actions).sum_dim(2));
            let y: Vec<f32> = (0..n * b)
                .map(|k| {
                    let (r, discount) = (batch.rewards[k] as f64, batch.discounts[k] as f64);
                    (r + discount * next_q[k] as f64 - alpha * next_log_pi[k] as f64) as f32
                })
                .collect();
            let mean = y.iter().map(|&v| v as f64).sum::<f64>() / y.len().max(1) as f64;
            (Tensor::<3>::from_data(TensorData::new(y, [n, b, 1]), &self.device), mean)
        };
        let ((y, target_mean), out) = crate::par::join(targets, || {
            time(Phase::CriticForward, || self.nets.critic.forward(obs.clone().autodiff(), taken.clone()))
        });

        // Critic step: sum over agents of each agent's MSE.
        let q_taken = (out.q * taken).sum_dim(2);
        let q_mean = to_vec(q_taken.clone().inner().mean())[0] as f64;
        let mse = (q_taken - y).square().sum().div_scalar(b as f64);
        let loss = mse + attention_regulariser(out.logits, b).mul_scalar(self.hyper.attention_reg);
        let critic_loss = to_vec(loss.clone())[0] as f64;
        let critic_step = || {
            let mut g = time(Phase::CriticBackward, || GradientsParams::from_grads(loss.backward(), &self.nets.critic));
            let _optimiser = Span::new(Phase::CriticOptimiser);
            let (k, q, v, sae_obs, sae_action) = self.nets.critic.shared_parts();
            let share = 1.0 / n as f64;
            grads::scale(&mut g, k, share);
            grads::scale(&mut g, q, share);
            grads::scale(&mut g, v, share);
            grads::scale(&mut g, sae_obs, share);
            grads::scale(&mut g, sae_action, share);
            let norm = grads::clip_total_norm(&mut g, &self.nets.critic, self.hyper.critic_clip_per_agent * n as f64);
            let critic = std::mem::replace(&mut self.nets.critic, self.nets.target_critic.clone());
            self.nets.critic = self.nets.critic_optim.step(self.hyper.lr_critic, critic, g);
            norm
        };

        // Actor steps against the updated critic, all agents at once: the
        // loss is a sum of per-agent terms, each reaching only its actor.
        // The actors' forward pass and the re-sampled actions do not need
        // the critic, so they run beside its backward pass and step.
        let actor_forward = || {
            let _forward = Span::new(Phase::ActorForward);
            let logits = self.nets.actors.forward(obs.clone().autodiff());
            let log_pi = log_softmax(logits.clone(), 2);
            let sampled = one_hot(&sample_rows(&to_vec(log_pi.clone()), rng).0, n, &plain);
            (logits, log_pi, sampled)
        };
        let (critic_grad_norm, (logits, log_pi, sampled)) = crate::par::join(critic_step, actor_forward);
        let baseline = Span::new(Phase::Baseline);
        let judged = self.nets.critic.valid().forward(obs, sampled.clone());
        let lp_plain = log_pi.clone().inner();
        let probs = lp_plain.clone().exp();
        let entropy = -to_vec((probs.clone() * lp_plain.clone()).sum_dim(2).mean())[0] as f64;
        let adv = advantage(judged.q.clone(), probs, sampled.clone());
        let advantage_std = crate::stats::mean_std(to_vec(adv.clone()).into_iter().map(f64::from)).1;
        let weight = (lp_plain * sampled.clone()).sum_dim(2).mul_scalar(alpha) - adv;
        drop(baseline);
        let backward = Span::new(Phase::ActorBackward);
        let chosen = (log_pi * sampled.autodiff()).sum_dim(2);
        // Per agent: mean over the batch of each term, summed over agents.
        let policy_term = (chosen * weight.autodiff()).sum().div_scalar(b as f64);
        let logit_term = logits.square().sum().div_scalar((b * Action::COUNT) as f64).mul_scalar(self.hyper.logit_reg);
        let actor_total = policy_term + logit_term;
        let actor_loss = to_vec(actor_total.clone())[0] as f64;
        let mut g = GradientsParams::from_grads(actor_total.backward(), &self.nets.actors);
        drop(backward);
        let optimiser = Span::new(Phase::ActorOptimiser);
        grads::clip_per_agent(&mut g, &self.nets.actors, self.nets.actors.agents(), self.hyper.actor_clip);
        let lr = self.hyper.lr_actor;
        let actors = std::mem::replace(&mut self.nets.actors, self.nets.target_actors.clone());
        self.nets.actors = self.nets.actor_optim.step(lr, actors, g);

        // The temperature follows the policies' entropy toward its target.
        if let (Some((t, optim)), Some(target)) = (&mut self.temperature, self.hyper.target_entropy) {
            let g = GradientsParams::from_grads(t.loss(entropy, target).backward(), t);
            *t = optim.step(self.hyper.lr_actor, t.clone(), g);
        }

        drop(optimiser);

        // Targets follow.
        time(Phase::TargetUpdate, || self.nets.soft_update_targets(self.hyper.tau));

        UpdateStats {
            critic_loss,
            actor_loss: actor_loss / n as f64,
            policy_entropy: entropy,
            attention_entropy: Some(attention_entropy(&judged.weights)),
            dissimilarity_nonzero: judged.dissimilarity.map(|w| nonzero_fraction(w) as f64),
            critic_grad_norm,
            alpha: Some(alpha),
            q_mean: Some(q_mean),
            target_mean: Some(target_mean),
            advantage_std: Some(advantage_std),
            clip_fraction: None,
        }
    }
}

/// Mean entropy of the attention rows, over heads, samples and agents.
fn attention_entropy(weights: &Tensor<3>) -> f64 {
    let [_, n, _] = weights.dims();
    let (mut total, mut rows) = (0.0, 0usize);
    for row in to_vec(weights.clone()).chunks_exact(n.max(1)) {
        total -= row.iter().filter(|&&p| p > 0.0).map(|&p| p as f64 * (p as f64).ln()).sum::<f64>();
        rows += 1;
    }
    total / rows.max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmaac_core::{EnvConfig, ObsScaling};

    fn setup(hyper: MaacHyper) -> (Maac, crate::replay::ReplayBuffer, EnvConfig) {
        let cfg =
            EnvConfig { num_agents: 3, obs_scaling: ObsScaling::Scaled, episode_len: 200, ..EnvConfig::default() };
        let buffer = crate::replay::random_replay(&cfg, 400, 1).unwrap();
        let layout = ObsLayout::new(cfg.resolved_radar_slots());
        let learner = Maac::new(hyper, layout, 3, 5, &Device::flex()).unwrap();
        (learner, buffer, cfg)
    }

    #[test]
    fn fresh_actors_are_near_uniform_and_an_update_moves_every_network() {
        let (mut learner, buffer, _) = setup(MaacHyper { tau: 0.5, ..MaacHyper::fmaac() });
        let mut rng = EnvRng::new(1);
        let mut batch = Batch::default();
        buffer.sample(64, true, &mut rng, &mut batch);
        let before = learner.state().unwrap();
        let stats = learner.update(&batch, &mut rng);
        eprintln!("{stats:?}");
        assert!((stats.policy_entropy - 7f64.ln()).abs() < 0.1, "{stats:?}");
        assert!(stats.critic_loss.is_finite() && stats.actor_loss.is_finite());
        let after = learner.state().unwrap();
        for ((name, a), (_, b)) in before.modules.iter().zip(&after.modules) {
            assert_ne!(a, b, "{name} did not move");
        }
    }

    /// Restoring a snapshot into a learner built from another seed makes it
    /// the same learner: the next update (which reads Adam's moments) is
    /// identical in both.
    #[test]
    fn a_restored_learner_updates_exactly_like_the_original() {
        let (mut a, buffer, _) = setup(MaacHyper::fmaac());
        let mut rng = EnvRng::new(2);
        let mut batch = Batch::default();
        for _ in 0..3 {
            buffer.sample(32, true, &mut rng, &mut batch);
            a.update(&batch, &mut rng);
        }
        let layout = ObsLayout::new(EnvConfig { num_agents: 3, ..EnvConfig::default() }.resolved_radar_slots());
        let mut b = Maac::new(MaacHyper::fmaac(), layout, 3, 77, &Device::flex()).unwrap();
        b.restore(&a.state().unwrap()).unwrap();
        buffer.sample(32, true, &mut rng, &mut batch);
        let (mut ra, mut rb) = (rng.clone(), rng);
        a.update(&batch, &mut ra);
        b.update(&batch, &mut rb);
        assert!(a.state().unwrap().modules == b.state().unwrap().modules, "the two learners diverged");
        // A snapshot of another shape is refused and changes nothing.
        let (mut small, _, _) = setup(MaacHyper { hidden: 32, ..MaacHyper::fmaac() });
        let before = small.state().unwrap().modules;
        assert!(small.restore(&a.state().unwrap()).is_err());
        assert!(small.state().unwrap().modules == before);
    }

    /// A one-step game: agent i is paid 1 for action `2 + i`, 0 otherwise,
    /// whatever it observes. From uniformly random play in the buffer the
    /// critic must learn which action pays and every actor must come to
    /// prefer it: the whole update (targets, critic, advantage, actor
    /// step) pointing the right way.
    #[test]
    fn learns_a_bandit_from_random_play() {
        let agents = 3;
        let layout = ObsLayout::new(4);
        let d = layout.len();
        let mut buffer = crate::replay::ReplayBuffer::new(agents, d, 4096);
        let mut rng = EnvRng::new(3);
        for _ in 0..2048 {
            let obs: Vec<f32> = (0..agents * d).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let acts: Vec<u8> = (0..agents).map(|_| rng.below(7) as u8).collect();
            let rewards: Vec<f32> =
                acts.iter().enumerate().map(|(i, &a)| if a as usize == 2 + i { 1.0 } else { 0.0 }).collect();
            buffer.push(&obs, &acts, &rewards, &obs, 0.0);
        }
        let hyper = MaacHyper { hidden: 32, heads: 2, tau: 0.05, ..MaacHyper::fmaac() };
        let mut learner = Maac::new(hyper, layout, agents, 1, &Device::flex()).unwrap();
        let mut batch = Batch::default();
        for _ in 0..150 {
            buffer.sample(128, false, &mut rng, &mut batch);
            learner.update(&batch, &mut rng);
        }
        let actors = learner.export_actors().unwrap();
        let obs: Vec<f32> = (0..d).map(|_| rng.uniform(-1.0, 1.0)).collect();
        for (i, actor) in actors.iter().enumerate() {
            let mut p = [0.0; 7];
            actor.logits(&obs, &mut p, &mut fmaac_core::nn::ActorScratch::default());
            fmaac_core::policy::softmax(&mut p);
            let best = (0..7).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
            assert_eq!(best, 2 + i, "agent {i}: {p:?}");
            assert!(p[2 + i] > 0.5, "agent {i}: {p:?}");
        }
    }

    /// A chain per agent: position 0..=6, start 3; action 3 steps right,
    /// action 4 left, the others stay; reaching 6 pays 1 and restarts at 3,
    /// every other step costs 0.01. The reward is 3 steps away, so the
    /// critic must bootstrap through its targets. Data comes from the
    /// learner's own (exploring) actors, as in training.
    #[test]
    fn learns_to_walk_a_chain_with_bootstrapped_targets() {
        use fmaac_core::{ActMode, NeuralPolicy, Policy};
        let agents = 2;
        let layout = ObsLayout::new(1);
        let d = layout.len();
        let observe = |pos: &[usize]| -> Vec<f32> {
            let mut o = vec![0.0; agents * d];
            for (i, &x) in pos.iter().enumerate() {
                o[i * d + x] = 1.0;
            }
            o
        };
        let hyper = MaacHyper { hidden: 32, heads: 2, tau: 0.05, gamma: 0.9, ..MaacHyper::fmaac() };
        let mut learner = Maac::new(hyper, layout, agents, 2, &Device::flex()).unwrap();
        let mut buffer = crate::replay::ReplayBuffer::new(agents, d, 10_000);
        let mut rng = EnvRng::new(4);
        let mut policy = NeuralPolicy::new(learner.export_actors().unwrap());
        let (mut pos, mut probs, mut acts) = (vec![3usize; agents], vec![0.0; agents * 7], vec![Action::Hover; agents]);
        let mut batch = Batch::default();
        for step in 1..=3000 {
            let obs = observe(&pos);
            policy.act(&obs, &layout, ActMode::Sample, &mut rng, &mut probs, &mut acts).unwrap();
            let mut rewards = vec![-0.01f32; agents];
            for (i, a) in acts.iter().enumerate() {
                match *a as usize {
                    3 => pos[i] += 1,
                    4 => pos[i] = pos[i].saturating_sub(1),
                    _ => {}
                }
                if pos[i] == 6 {
                    rewards[i] = 1.0;
                    pos[i] = 3;
                }
            }
            let indices: Vec<u8> = acts.iter().map(|&a| a as u8).collect();
            buffer.push(&obs, &indices, &rewards, &observe(&pos), 0.9);
            if step % 25 == 0 && buffer.len() >= 64 {
                for _ in 0..2 {
                    buffer.sample(64, false, &mut rng, &mut batch);
                    learner.update(&batch, &mut rng);
                }
                policy = NeuralPolicy::new(learner.export_actors().unwrap());
            }
        }
        for x in [3, 4, 5] {
            let mut p = vec![0.0; agents * 7];
            policy.probabilities(&observe(&[x; 2]), &layout, &mut p).unwrap();
            for (i, pi) in p.chunks_exact(7).enumerate() {
                let best = (0..7).max_by(|&a, &b| pi[a].total_cmp(&pi[b])).unwrap();
                assert_eq!(best, 3, "agent {i} at {x}: {pi:?}");
            }
        }
    }
}
