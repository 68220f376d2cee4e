//! On-policy rollouts: K environments stepped together by one shared
//! actor, whose forward pass runs once per decision over every
//! environment's UAVs (a rayon task per chunk of environments, each one
//! batched call), and a segment of decisions kept whole for GAE.
//!
//! A decision holds its actions for the protocol's decision period and
//! sums the held steps' rewards (mixed with the team's mean, charged for
//! collisions), exactly as the replay learners' rollouts do
//! ([`crate::rollout::Protocol`]). Each environment samples with its
//! own random stream, so a run is the same whatever the thread count.

use anyhow::Result;
use fmaac_core::nn::Actor;
use fmaac_core::{ActMode, Action, Env, EnvConfig, EnvRng, NeuralPolicy, Policy};

use crate::rollout::{Protocol, derive_seed, stream};

/// One segment of decisions from every environment, state-major: state
/// `s = t * envs + e`, UAV `i`.
#[derive(Clone, Debug, Default)]
pub struct Segment {
    /// Decisions per environment in the segment.
    pub steps: usize,
    /// Environments.
    pub envs: usize,
    /// UAVs per environment.
    pub agents: usize,
    /// Floats per observation.
    pub obs_dim: usize,
    /// `[steps * envs, agents, obs_dim]`: what each UAV saw.
    pub obs: Vec<f32>,
    /// `[steps * envs, agents]`: the action it took.
    pub actions: Vec<u8>,
    /// `[steps * envs, agents]`: the decision's reward (held steps summed,
    /// mixed, charged).
    pub rewards: Vec<f32>,
    /// `[envs, agents, obs_dim]`: the observations the segment stopped at,
    /// whose values bootstrap its last decisions.
    pub last_obs: Vec<f32>,
}

impl Segment {
    /// States in the segment (`steps * envs`).
    pub fn states(&self) -> usize {
        self.steps * self.envs
    }

    fn clear(&mut self, envs: usize, agents: usize, obs_dim: usize) {
        (self.steps, self.envs, self.agents, self.obs_dim) = (0, envs, agents, obs_dim);
        self.obs.clear();
        self.actions.clear();
        self.rewards.clear();
        self.last_obs.clear();
    }
}

struct Slot {
    env: Env,
    rng: EnvRng,
}

/// K environments and the shared actor that explores them.
pub struct OnPolicyRollouts {
    slots: Vec<Slot>,
    policy: NeuralPolicy,
    protocol: Protocol,
    /// Per chunk of environments: its observations, probabilities, actions
    /// and summed rewards (reused between decisions).
    scratch: Vec<Chunk>,
}

#[derive(Default)]
struct Chunk {
    obs: Vec<f32>,
    probs: Vec<f32>,
    actions: Vec<Action>,
    rewards: Vec<f32>,
    policy: Option<NeuralPolicy>,
}

/// Environments per rayon task: enough rows for a batched forward pass,
/// few enough that two cores share the work.
const ENVS_PER_TASK: usize = 8;

impl OnPolicyRollouts {
    /// `envs` environments of `cfg` driven by `actor`, turned into
    /// decisions by `protocol`.
    pub fn new(cfg: &EnvConfig, envs: usize, actor: Actor, protocol: Protocol) -> Result<Self> {
        let slots =
            (0..envs).map(|_| Ok(Slot { env: Env::new(cfg.clone())?, rng: EnvRng::new(0) })).collect::<Result<_>>()?;
        Ok(Self { slots, policy: NeuralPolicy::new(vec![actor]), protocol, scratch: Vec::new() })
    }

    /// Starts episode `first + k` in environment k, with the seeds the
    /// replay learners' rollouts use for the same episode.
    pub fn reset(&mut self, seed: u64, first: u64) {
        for (k, s) in self.slots.iter_mut().enumerate() {
            let e = first + k as u64;
            s.env.reset(derive_seed(seed, stream::ENV, e));
            s.rng = EnvRng::new(derive_seed(seed, stream::ACT, e));
        }
    }

    /// Swaps in a new actor.
    pub fn set_actor(&mut self, actor: Actor) {
        self.policy = NeuralPolicy::new(vec![actor]);
        for c in &mut self.scratch {
            c.policy = None;
        }
    }

    /// Swaps in a new protocol (a scheduled collision penalty).
    pub fn set_protocol(&mut self, protocol: Protocol) {
        self.protocol = protocol;
    }

    /// Plays up to `steps` decisions in every environment (fewer when the
    /// episodes end first) into `out`; returns the physics steps taken
    /// over all environments.
    pub fn collect(&mut self, steps: usize, out: &mut Segment) -> Result<u64> {
        let Some(first) = self.slots.first() else {
            out.clear(0, 0, 0);
            return Ok(0);
        };
        let (n, d) = (first.env.config().num_agents, first.env.layout().len());
        let envs = self.slots.len();
        out.clear(envs, n, d);
        let tasks = envs.div_ceil(ENVS_PER_TASK);
        self.scratch.resize_with(tasks, Chunk::default);
        let mut physics = 0u64;
        while out.steps < steps && !self.slots.iter().all(|s| s.env.is_done()) {
            let protocol = self.protocol;
            let policy = &self.policy;
            let results: Vec<Result<u64>> =
                crate::par::map_chunks_mut(&mut self.slots, ENVS_PER_TASK, &mut self.scratch, |slots, c| {
                    decide(slots, c, policy, &protocol, n, d)
                });
            for r in results {
                physics += r?;
            }
            for c in &self.scratch {
                out.obs.extend_from_slice(&c.obs);
                out.actions.extend(c.actions.iter().map(|&a| a as u8));
                out.rewards.extend_from_slice(&c.rewards);
            }
            out.steps += 1;
        }
        for s in &self.slots {
            out.last_obs.extend_from_slice(s.env.observations());
        }
        Ok(physics)
    }

    /// The environments, for their episode metrics.
    pub fn envs(&self) -> impl Iterator<Item = &Env> {
        self.slots.iter().map(|s| &s.env)
    }

    /// How many environments step together.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }
}

/// One decision in each of `slots`: one forward pass over all their UAVs,
/// each environment's own sampling stream, the held steps. Returns the
/// physics steps taken.
fn decide(
    slots: &mut [Slot],
    c: &mut Chunk,
    policy: &NeuralPolicy,
    protocol: &Protocol,
    n: usize,
    d: usize,
) -> Result<u64> {
    let rows = slots.len() * n;
    c.obs.clear();
    for s in slots.iter() {
        c.obs.extend_from_slice(s.env.observations());
    }
    c.probs.resize(rows * Action::COUNT, 0.0);
    c.actions.resize(rows, Action::Hover);
    c.rewards.clear();
    c.rewards.resize(rows, 0.0);
    let layout = *slots[0].env.layout();
    let p = c.policy.get_or_insert_with(|| policy.clone());
    p.probabilities(&c.obs, &layout, &mut c.probs)?;
    debug_assert_eq!(c.obs.len(), rows * d);
    let mut physics = 0;
    for (j, s) in slots.iter_mut().enumerate() {
        let acts = &mut c.actions[j * n..(j + 1) * n];
        for (u, a) in acts.iter_mut().enumerate() {
            let row = &c.probs[(j * n + u) * Action::COUNT..(j * n + u + 1) * Action::COUNT];
            *a = fmaac_core::policy::choose(row, ActMode::Sample, &mut s.rng)
                .ok_or(fmaac_core::ActError::NotANumber { uav: u, actor: Some(0) })?;
        }
        physics += protocol.hold(&mut s.env, acts, &mut c.rewards[j * n..(j + 1) * n])? as u64;
    }
    Ok(physics)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A segment holds what a hand replay of the same seeds and actions
    /// gives: the observations before each decision, the held and mixed
    /// rewards, and the observations it stopped at; the thread count does
    /// not change it.
    #[test]
    fn a_segment_replays_by_hand_and_ignores_the_thread_count() {
        let cfg = EnvConfig { num_agents: 3, episode_len: 40, ..EnvConfig::default() };
        let layout = fmaac_core::ObsLayout::new(cfg.resolved_radar_slots());
        let device = burn::tensor::Device::flex();
        let actor = crate::nets::actor::ActorBank::init(fmaac_core::nn::ActorArch::maac(), layout, 1, &device)
            .to_core()
            .unwrap()
            .remove(0);
        let protocol = Protocol { decision_period: 3, team_reward: 0.5, ..Protocol::default() };
        let envs = ENVS_PER_TASK + 2;
        let play = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut r = OnPolicyRollouts::new(&cfg, envs, actor.clone(), protocol).unwrap();
                r.reset(9, 100);
                let (mut a, mut b) = (Segment::default(), Segment::default());
                let steps = (r.collect(5, &mut a).unwrap(), r.collect(100, &mut b).unwrap());
                (a, b, steps)
            })
        };
        let (a, b, steps) = play(1);
        let (a2, b2, _) = play(3);
        assert_eq!((a.obs.clone(), a.actions.clone(), b.rewards.clone()), (a2.obs, a2.actions, b2.rewards));
        // 40 steps at 3 per decision: 14 decisions, 5 then 9; 40 steps each.
        assert_eq!((a.steps, b.steps), (5, 9));
        assert_eq!(steps.0 + steps.1, 40 * envs as u64);
        // Environment 3 by hand.
        let e = 3;
        let mut env = Env::new(cfg.clone()).unwrap();
        env.reset(derive_seed(9, stream::ENV, 100 + e as u64));
        let (n, d) = (3, layout.len());
        for seg in [&a, &b] {
            for t in 0..seg.steps {
                let s = t * envs + e;
                assert_eq!(&seg.obs[s * n * d..(s + 1) * n * d], env.observations(), "t {t}");
                let acts: Vec<Action> =
                    seg.actions[s * n..(s + 1) * n].iter().map(|&x| Action::from_index(x as usize).unwrap()).collect();
                let mut sum = vec![0.0f32; n];
                for _ in 0..3 {
                    if env.is_done() {
                        break;
                    }
                    env.step(&acts).unwrap();
                    sum.iter_mut().zip(env.rewards()).for_each(|(s, r)| *s += r);
                }
                protocol.mix(&mut sum);
                assert_eq!(&seg.rewards[s * n..(s + 1) * n], &sum[..], "t {t}");
            }
            assert_eq!(&seg.last_obs[e * n * d..(e + 1) * n * d], env.observations());
        }
        assert!(env.is_done());
    }
}
