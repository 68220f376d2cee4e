//! MAPPO and IPPO (Yu et al., "The Surprising Effectiveness of PPO in
//! Cooperative Multi-Agent Games", 2022; the reference is
//! marlbenchmark/on-policy): PPO with one actor shared by the homogeneous
//! UAVs and a value function per UAV, shared too.
//!
//! - MAPPO's value of UAV i reads an agent-specific global state: its own
//!   observation, then every UAV's in index order (`[o_i, o_1, ..., o_N]`,
//!   the paper's "agent-specific" form, so UAV i knows which row is its
//!   own). IPPO's reads `o_i` alone.
//! - One update ([`Ppo::update`]) takes a rollout segment: values of every
//!   state and of the states it stopped at, GAE(lambda) advantages
//!   ([`gae`]), returns folded into the running value normaliser
//!   ([`value_norm`]), then `epochs` passes over `minibatches` shuffled
//!   minibatches of whole states (all UAVs of a state together) with the
//!   clipped surrogate, an entropy bonus, the clipped value loss (Huber,
//!   in normalised units) and each network's gradient norm clipped.
//! - The old policy's log-probabilities are the burn actor's own on the
//!   segment, before the first step, so the first ratio is exactly 1.
//!
//! Departures from the reference, for this code base: the actor is
//! `fmaac-core`'s MLP or fusion actor with its uniform initialisation (the
//! reference initialises orthogonally, output gain 0.01), so its policy
//! file is an ordinary one; the value normaliser keeps count-weighted
//! running moments instead of a debiased moving average.

pub mod gae;
pub mod rollout;
pub mod value_norm;

use anyhow::{Result, anyhow, bail};
use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::activation::{log_softmax, relu};
use burn::tensor::{Device, Tensor, TensorData};
use fmaac_core::nn::{Actor, ActorArch};
use fmaac_core::{Action, EnvRng, ObsLayout};

use crate::learner::{LearnerState, UpdateStats};
use crate::nets::actor::ActorBank;
use crate::nets::agent_linear::AgentLinear;
use crate::nets::{grads, one_hot, snapshot, to_vec};
use rollout::Segment;
use value_norm::ValueNorm;

/// MAPPO's and IPPO's settings (the reference's recommendations for hard
/// tasks, as defaults).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoHyper {
    /// The shared actor's architecture (MAPPO: the MLP; fusion also works).
    pub actor: ActorArch,
    /// The value function reads every UAV's observation (MAPPO) or only
    /// its own (IPPO).
    pub centralised_value: bool,
    /// Width of the value network's two hidden layers (the reference: 64).
    pub value_hidden: usize,
    /// Discount per decision (0.99).
    pub gamma: f64,
    /// GAE's lambda (0.95).
    pub gae_lambda: f64,
    /// The surrogate's clip range, and the value loss's (0.2).
    pub clip: f64,
    /// Passes over each segment (10: the reference's advice for hard
    /// tasks, at most 10).
    pub epochs: usize,
    /// Minibatches per pass (1: the reference's advice, no splitting).
    pub minibatches: usize,
    /// Decisions per environment in one segment (25 decisions = 125
    /// physics steps at a decision period of 5).
    pub rollout_len: usize,
    /// Actor learning rate (5e-4).
    pub lr_actor: f64,
    /// Value learning rate (5e-4).
    pub lr_critic: f64,
    /// Entropy bonus weight (0.01).
    pub entropy_coef: f64,
    /// Each network's gradient norm limit (10).
    pub max_grad_norm: f64,
    /// Huber loss threshold of the value loss, in normalised units (10).
    pub huber_delta: f64,
}

impl PpoHyper {
    /// MAPPO with the reference's hard-task settings.
    pub fn mappo() -> Self {
        Self {
            actor: ActorArch::maac(),
            centralised_value: true,
            value_hidden: 64,
            gamma: 0.99,
            gae_lambda: 0.95,
            clip: 0.2,
            epochs: 10,
            minibatches: 1,
            rollout_len: 25,
            lr_actor: 5e-4,
            lr_critic: 5e-4,
            entropy_coef: 0.01,
            max_grad_norm: 10.0,
            huber_delta: 10.0,
        }
    }

    /// IPPO: the same with each UAV's value from its own observation.
    pub fn ippo() -> Self {
        Self { centralised_value: false, ..Self::mappo() }
    }

    /// Rejects settings that cannot train, naming the field.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("gamma", self.gamma), ("gae_lambda", self.gae_lambda)] {
            if !(0.0..=1.0).contains(&v) {
                bail!("{name} must be in [0, 1], got {v}");
            }
        }
        for (name, v) in [
            ("clip", self.clip),
            ("lr_actor", self.lr_actor),
            ("lr_critic", self.lr_critic),
            ("max_grad_norm", self.max_grad_norm),
            ("huber_delta", self.huber_delta),
        ] {
            if !(v.is_finite() && v > 0.0) {
                bail!("{name} must be positive, got {v}");
            }
        }
        if !(self.entropy_coef.is_finite() && self.entropy_coef >= 0.0) {
            bail!("entropy_coef must be zero or positive, got {}", self.entropy_coef);
        }
        for (name, v, most) in [
            ("value_hidden", self.value_hidden, 4096),
            ("epochs", self.epochs, 1000),
            ("minibatches", self.minibatches, 4096),
            ("rollout_len", self.rollout_len, 100_000),
        ] {
            if !(1..=most).contains(&v) {
                bail!("{name} must be between 1 and {most}, got {v}");
            }
        }
        Ok(())
    }
}

/// The value network: `input -> hidden -> hidden -> 1`, ReLU, one network
/// for every UAV.
#[derive(Module, Debug)]
pub struct ValueNet {
    fc1: AgentLinear,
    fc2: AgentLinear,
    out: AgentLinear,
}

impl ValueNet {
    fn init(inputs: usize, hidden: usize, device: &Device) -> Self {
        Self {
            fc1: AgentLinear::init(1, inputs, hidden, inputs, true, device),
            fc2: AgentLinear::init(1, hidden, hidden, hidden, true, device),
            out: AgentLinear::init(1, hidden, 1, hidden, true, device),
        }
    }

    /// Values in normalised units. `input`: `[1, rows, inputs]`; output
    /// `[1, rows, 1]`.
    fn forward(&self, input: Tensor<3>) -> Tensor<3> {
        self.out.forward(relu(self.fc2.forward(relu(self.fc1.forward(input)))))
    }
}

/// The value network's rows for `states` states of `n` UAVs: `[1, states
/// * n, d]` own observations, with every UAV's observation appended when
/// `centralised`.
fn value_input(obs: &[f32], states: usize, n: usize, d: usize, centralised: bool, device: &Device) -> Tensor<3> {
    let own = Tensor::<3>::from_data(TensorData::new(obs[..states * n * d].to_vec(), [1, states * n, d]), device);
    if !centralised {
        return own;
    }
    let joint = own.clone().reshape([states, 1, n * d]).repeat_dim(1, n).reshape([1, states * n, n * d]);
    Tensor::cat(vec![own, joint], 2)
}

/// The shared actor, the value network, their optimisers and the value
/// normaliser.
pub struct Ppo {
    hyper: PpoHyper,
    layout: ObsLayout,
    agents: usize,
    device: Device,
    actor: ActorBank,
    value: ValueNet,
    actor_optim: ModuleOptimizer,
    value_optim: ModuleOptimizer,
    norm: ValueNorm,
}

/// The checkpoint name of the value normaliser's moments.
const VALUE_NORM: &str = "value_norm";

impl Ppo {
    /// Fresh networks for `agents` UAVs observing `layout`, initialised
    /// from `seed` on `device` (autodiff is added here).
    pub fn new(hyper: PpoHyper, layout: ObsLayout, agents: usize, seed: u64, device: &Device) -> Result<Self> {
        hyper.validate()?;
        if agents == 0 {
            bail!("PPO needs at least one agent");
        }
        let device = device.clone().autodiff();
        let d = layout.len();
        let inputs = if hyper.centralised_value { (agents + 1) * d } else { d };
        let (actor, value) = crate::nets::seeded(&device, seed, || {
            (
                ActorBank::init(hyper.actor.clone(), layout, 1, &device),
                ValueNet::init(inputs, hyper.value_hidden, &device),
            )
        });
        let adam = || AdamConfig::new().with_epsilon(1e-5).init();
        Ok(Self {
            hyper,
            layout,
            agents,
            device,
            actor,
            value,
            actor_optim: adam(),
            value_optim: adam(),
            norm: ValueNorm::default(),
        })
    }

    /// The shared actor in plain Rust.
    pub fn export_actor(&self) -> Result<Actor> {
        self.actor.to_core()?.pop().ok_or_else(|| anyhow!("the shared actor is missing"))
    }

    /// A snapshot of both networks, both optimisers and the normaliser.
    pub fn state(&self) -> Result<LearnerState> {
        let mut s = LearnerState::new(
            vec![("actors", snapshot::save(&self.actor)), ("value", snapshot::save(&self.value))],
            &[("actors", &self.actor_optim), ("value", &self.value_optim)],
        )?;
        // Not an optimiser, but state kept as bytes all the same.
        s.optimizers.push((VALUE_NORM.into(), self.norm.to_bytes()));
        s.optimizers.sort_by(|a, b| a.0.cmp(&b.0));
        Ok(s)
    }

    /// Puts a snapshot back; on error nothing changes.
    pub fn restore(&mut self, state: &LearnerState) -> Result<()> {
        let actor = snapshot::load(self.actor.clone(), state.module("actors")?)?;
        let value = snapshot::load(self.value.clone(), state.module("value")?)?;
        let actor_optim = state.optimizer(&self.actor_optim, "actors")?;
        let value_optim = state.optimizer(&self.value_optim, "value")?;
        let norm = state
            .optimizers
            .iter()
            .find(|(n, _)| n == VALUE_NORM)
            .and_then(|(_, b)| ValueNorm::from_bytes(b))
            .ok_or_else(|| anyhow!("the checkpoint has no valid value normaliser state"))?;
        (self.actor, self.value, self.actor_optim, self.value_optim, self.norm) =
            (actor, value, actor_optim, value_optim, norm);
        Ok(())
    }

    /// The value network's raw outputs (normalised units) for `states`
    /// states, `[states * n]`, in chunks so a long segment never builds one
    /// huge input.
    fn raw_values(&self, obs: &[f32], states: usize) -> Vec<f32> {
        let (n, d) = (self.agents, self.layout.len());
        let plain = self.device.clone().inner();
        let net = self.value.valid();
        let mut out = Vec::with_capacity(states * n);
        const CHUNK: usize = 2048;
        let mut s = 0;
        while s < states {
            let m = CHUNK.min(states - s);
            let input = value_input(&obs[s * n * d..(s + m) * n * d], m, n, d, self.hyper.centralised_value, &plain);
            out.extend(to_vec(net.forward(input)));
            s += m;
        }
        out
    }

    /// The shared actor's log-probability of each taken action, off the
    /// graph: `[states * n]`.
    fn log_probs(&self, obs: &[f32], actions: &[u8]) -> Vec<f32> {
        let (d, rows) = (self.layout.len(), actions.len());
        let plain = self.device.clone().inner();
        let net = self.actor.valid();
        let obs = Tensor::<3>::from_data(TensorData::new(obs[..rows * d].to_vec(), [1, rows, d]), &plain);
        let lp = log_softmax(net.forward(obs), 2);
        to_vec((lp * one_hot(actions, 1, &plain)).sum_dim(2))
    }

    /// One PPO update on a rollout segment (see the module docs).
    pub fn update(&mut self, seg: &Segment, rng: &mut EnvRng) -> Result<UpdateStats> {
        let (n, d) = (self.agents, self.layout.len());
        if seg.agents != n || seg.obs_dim != d {
            bail!("a segment of {} UAVs x {} floats for a learner of {n} x {d}", seg.agents, seg.obs_dim);
        }
        let states = seg.states();
        if states == 0 {
            return Ok(UpdateStats::default());
        }
        let h = self.hyper.clone();
        // Values in return units, GAE, and the normaliser's new moments.
        let old_raw = self.raw_values(&seg.obs, states);
        let values: Vec<f32> = old_raw.iter().map(|&v| self.norm.denormalise(v)).collect();
        let bootstrap: Vec<f32> =
            self.raw_values(&seg.last_obs, seg.envs).into_iter().map(|v| self.norm.denormalise(v)).collect();
        let (adv, returns) =
            gae::gae(&seg.rewards, &values, &bootstrap, seg.envs * n, h.gamma as f32, h.gae_lambda as f32);
        self.norm.update(&returns);
        let targets: Vec<f32> = returns.iter().map(|&r| self.norm.normalise(r)).collect();
        let (adv_mean, adv_std) = crate::stats::mean_std(adv.iter().map(|&a| a as f64));
        let adv: Vec<f32> = adv.iter().map(|&a| ((a as f64 - adv_mean) / (adv_std + 1e-8)) as f32).collect();
        let old_lp = self.log_probs(&seg.obs, &seg.actions);

        let plain = self.device.clone().inner();
        let mut order: Vec<usize> = (0..states).collect();
        let per = states.div_ceil(h.minibatches);
        let mut stats = Accumulated::default();
        for _ in 0..h.epochs {
            // Fisher-Yates with the run's stream.
            for i in (1..order.len()).rev() {
                order.swap(i, rng.below(i + 1));
            }
            for mb in order.chunks(per) {
                let m = mb.len();
                let rows = m * n;
                let (mut obs, mut acts) = (Vec::with_capacity(rows * d), Vec::with_capacity(rows));
                let (mut lp0, mut a, mut y, mut v0) = (
                    Vec::with_capacity(rows),
                    Vec::with_capacity(rows),
                    Vec::with_capacity(rows),
                    Vec::with_capacity(rows),
                );
                for &s in mb {
                    obs.extend_from_slice(&seg.obs[s * n * d..(s + 1) * n * d]);
                    acts.extend_from_slice(&seg.actions[s * n..(s + 1) * n]);
                    lp0.extend_from_slice(&old_lp[s * n..(s + 1) * n]);
                    a.extend_from_slice(&adv[s * n..(s + 1) * n]);
                    y.extend_from_slice(&targets[s * n..(s + 1) * n]);
                    v0.extend_from_slice(&old_raw[s * n..(s + 1) * n]);
                }
                let column = |v: Vec<f32>| Tensor::<3>::from_data(TensorData::new(v, [1, rows, 1]), &self.device);
                let (lp0, a, y, v0) = (column(lp0), column(a), column(y), column(v0));

                // The clipped surrogate with the entropy bonus.
                let x = Tensor::<3>::from_data(TensorData::new(obs.clone(), [1, rows, d]), &plain).autodiff();
                let log_pi = log_softmax(self.actor.forward(x), 2);
                let taken = one_hot(&acts, 1, &self.device);
                let lp = (log_pi.clone() * taken).sum_dim(2);
                let ratio = (lp - lp0).exp();
                let surrogate =
                    (ratio.clone() * a.clone()).min_pair(ratio.clone().clamp(1.0 - h.clip, 1.0 + h.clip) * a).mean();
                let entropy = -(log_pi.clone().exp() * log_pi).sum_dim(2).mean();
                let actor_loss = -surrogate - entropy.clone().mul_scalar(h.entropy_coef);
                let clipped = to_vec((ratio.inner().sub_scalar(1.0).abs().greater_elem(h.clip)).float().mean())[0];
                stats.actor_loss += to_vec(actor_loss.clone())[0] as f64;
                stats.entropy += to_vec(entropy)[0] as f64;
                stats.clipped += clipped as f64;
                let mut g = GradientsParams::from_grads(actor_loss.backward(), &self.actor);
                grads::clip_total_norm(&mut g, &self.actor, h.max_grad_norm);
                self.actor = self.actor_optim.step(h.lr_actor, self.actor.clone(), g);

                // The clipped value loss, Huber in normalised units.
                let input = value_input(&obs, m, n, d, h.centralised_value, &plain).autodiff();
                let v = self.value.forward(input);
                let v_clipped = v0.clone() + (v.clone() - v0).clamp(-h.clip, h.clip);
                let loss = huber(v - y.clone(), h.huber_delta).max_pair(huber(v_clipped - y, h.huber_delta)).mean();
                stats.value_loss += to_vec(loss.clone())[0] as f64;
                let mut g = GradientsParams::from_grads(loss.backward(), &self.value);
                stats.value_grad_norm += grads::clip_total_norm(&mut g, &self.value, h.max_grad_norm);
                self.value = self.value_optim.step(h.lr_critic, self.value.clone(), g);
                stats.steps += 1;
            }
        }
        let k = stats.steps.max(1) as f64;
        Ok(UpdateStats {
            critic_loss: stats.value_loss / k,
            actor_loss: stats.actor_loss / k,
            policy_entropy: stats.entropy / k,
            critic_grad_norm: stats.value_grad_norm / k,
            q_mean: Some(crate::stats::mean_std(values.iter().map(|&v| v as f64)).0),
            target_mean: Some(crate::stats::mean_std(returns.iter().map(|&v| v as f64)).0),
            advantage_std: Some(adv_std),
            clip_fraction: Some(stats.clipped / k),
            ..UpdateStats::default()
        })
    }

    /// Gradient steps one update makes (each minibatch of each epoch).
    pub fn steps_per_update(&self, states: usize) -> u64 {
        let per = states.div_ceil(self.hyper.minibatches).max(1);
        (self.hyper.epochs * states.div_ceil(per)) as u64
    }

    /// The value normaliser (its moments are logged).
    pub fn value_norm(&self) -> &ValueNorm {
        &self.norm
    }
}

#[derive(Default)]
struct Accumulated {
    actor_loss: f64,
    value_loss: f64,
    entropy: f64,
    clipped: f64,
    value_grad_norm: f64,
    steps: usize,
}

/// The Huber loss of each error: `e^2 / 2` within `delta`, linear beyond.
fn huber(e: Tensor<3>, delta: f64) -> Tensor<3> {
    let a = e.abs();
    let quad = a.clone().clamp_max(delta);
    let lin = a - quad.clone();
    quad.square().mul_scalar(0.5) + lin.mul_scalar(delta)
}

/// Actions are `u8` indices below [`Action::COUNT`].
const _: () = assert!(Action::COUNT <= u8::MAX as usize);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rollout::Protocol;
    use fmaac_core::EnvConfig;
    use rollout::OnPolicyRollouts;

    fn learner(centralised: bool) -> (Ppo, EnvConfig) {
        let cfg = EnvConfig { num_agents: 3, episode_len: 30, ..EnvConfig::default() };
        let layout = ObsLayout::new(cfg.resolved_radar_slots());
        let hyper =
            PpoHyper { epochs: 2, minibatches: 3, ..if centralised { PpoHyper::mappo() } else { PpoHyper::ippo() } };
        (Ppo::new(hyper, layout, 3, 7, &Device::flex()).unwrap(), cfg)
    }

    #[test]
    fn an_update_moves_the_actor_and_a_checkpoint_restores_it_exactly() {
        for centralised in [true, false] {
            let (mut ppo, cfg) = learner(centralised);
            let mut r = OnPolicyRollouts::new(&cfg, 4, ppo.export_actor().unwrap(), Protocol::default()).unwrap();
            r.reset(1, 0);
            let mut seg = Segment::default();
            r.collect(20, &mut seg).unwrap();
            assert_eq!(seg.states(), 80);
            let before = ppo.export_actor().unwrap();
            let saved = ppo.state().unwrap();
            let stats = ppo.update(&seg, &mut EnvRng::new(3)).unwrap();
            assert!(stats.critic_loss.is_finite() && stats.actor_loss.is_finite(), "{stats:?}");
            assert!(stats.policy_entropy > 1.5, "a fresh actor is near uniform: {}", stats.policy_entropy);
            let after = ppo.export_actor().unwrap();
            assert_ne!(before, after, "centralised {centralised}");
            // Restoring the snapshot and repeating the update gives the same actor.
            let (mut again, _) = learner(centralised);
            again.restore(&saved).unwrap();
            assert_eq!(again.export_actor().unwrap(), before);
            again.update(&seg, &mut EnvRng::new(3)).unwrap();
            assert_eq!(again.export_actor().unwrap(), after);
            assert_eq!(again.value_norm(), ppo.value_norm());
        }
    }

    #[test]
    fn value_rows_put_the_own_observation_first() {
        let plain = Device::flex();
        // 2 states, 2 UAVs, 2 floats: UAV rows [s, i] = (10 s + i, -(10 s + i)).
        let obs: Vec<f32> =
            (0..2).flat_map(|s| (0..2).flat_map(move |i| [(10 * s + i) as f32, -((10 * s + i) as f32)])).collect();
        let rows = to_vec(value_input(&obs, 2, 2, 2, true, &plain));
        assert_eq!(rows.len(), 4 * 6);
        assert_eq!(&rows[6..12], &[1.0, -1.0, 0.0, 0.0, 1.0, -1.0], "state 0, UAV 1: own row, then all");
        assert_eq!(&rows[12..18], &[10.0, -10.0, 10.0, -10.0, 11.0, -11.0]);
        assert_eq!(to_vec(value_input(&obs, 2, 2, 2, false, &plain)), obs);
    }

    #[test]
    fn huber_is_quadratic_then_linear() {
        let e = Tensor::<3>::from_data(TensorData::new(vec![0.5f32, -2.0, 3.0], [1, 3, 1]), &Device::flex());
        assert_eq!(to_vec(huber(e, 2.0)), [0.125, 2.0, 4.0]);
    }

    #[test]
    fn bad_settings_are_named() {
        for (bad, field) in [
            (PpoHyper { clip: 0.0, ..PpoHyper::mappo() }, "clip"),
            (PpoHyper { epochs: 0, ..PpoHyper::mappo() }, "epochs"),
            (PpoHyper { gae_lambda: 1.5, ..PpoHyper::mappo() }, "gae_lambda"),
            (PpoHyper { entropy_coef: f64::NAN, ..PpoHyper::mappo() }, "entropy_coef"),
            (PpoHyper { rollout_len: 0, ..PpoHyper::ippo() }, "rollout_len"),
        ] {
            assert!(bad.validate().unwrap_err().to_string().contains(field), "{field}");
        }
        PpoHyper::mappo().validate().unwrap();
    }
}
