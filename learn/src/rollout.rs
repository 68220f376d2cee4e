//! Rollouts: K environments stepped together by the current actors.
//!
//! The actors run as the plain-Rust networks of the policy file (exported
//! after every update cycle), one environment per rayon task; transitions
//! reach the replay buffer in environment order, so a run is the same
//! whatever the thread count.
//!
//! Each decision's actions are held for the protocol's decision period,
//! the held steps' rewards summed (and mixed with the team's mean, if
//! asked); with n-step targets a transition sums n decisions' discounted
//! rewards and bootstraps gamma^n later ([`Protocol`]).

use std::collections::VecDeque;

use anyhow::Result;
use fmaac_core::nn::Actor;
use fmaac_core::{ActMode, Action, Env, EnvConfig, EnvRng, NeuralPolicy, Policy};

use crate::replay::ReplayBuffer;

/// A seed for stream `stream` of episode `episode` (SplitMix64 of the mix),
/// so every episode's randomness follows from the run seed alone.
pub fn derive_seed(seed: u64, stream: u64, episode: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ episode.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Streams of [`derive_seed`].
pub mod stream {
    /// Environment layouts and cargo.
    pub const ENV: u64 = 1;
    /// Exploration by the actors.
    pub const ACT: u64 = 2;
    /// Minibatch sampling and the learner's own sampling.
    pub const LEARN: u64 = 3;
}

/// How the environments' steps become the learner's transitions. The
/// defaults (1, 1, 0) are the paper's: one transition per physics step,
/// one-step targets, each UAV's own reward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Protocol {
    /// Physics steps per decision: an action is held this long, and the
    /// transition's reward is the sum over the held steps (ML-Agents'
    /// DecisionPeriod).
    pub decision_period: u32,
    /// Decisions summed into one transition's return (n-step targets).
    pub n_step: usize,
    /// Team reward mixing w: each UAV is paid `(1 - w) r_i + w mean_j r_j`.
    pub team_reward: f32,
    /// The collision penalty: a training-only cost per contact that begins, on top of the env's
    /// own -10 (0: the paper's rewards).
    pub collision_penalty: f32,
    /// A training-only bonus to each of a big cube's two holders when they
    /// pair and again when they deliver, on top of the env's rewards (0:
    /// the paper's rewards).
    pub big_bonus: f32,
    /// The learner's discount per decision.
    pub gamma: f32,
}

impl Default for Protocol {
    fn default() -> Self {
        Self { decision_period: 1, n_step: 1, team_reward: 0.0, collision_penalty: 0.0, big_bonus: 0.0, gamma: 0.99 }
    }
}

impl Protocol {
    /// Adds the step `env` just took to each UAV's running reward: the
    /// env's reward, less the collision penalty for each contact the
    /// UAV began, plus the big-cargo bonus for each pairing and delivery it
    /// took part in. Rollouts and `diagnose` both pay through here.
    pub fn pay(&self, env: &Env, sum: &mut [f32]) {
        use fmaac_core::Event;
        for (s, r) in sum.iter_mut().zip(env.rewards()) {
            *s += r;
        }
        if self.collision_penalty == 0.0 && self.big_bonus == 0.0 {
            return;
        }
        let mut add = |u: usize, r: f32| {
            if let Some(s) = sum.get_mut(u) {
                *s += r;
            }
        };
        for e in env.events() {
            match *e {
                Event::Collision { uav, .. } => add(uav, -self.collision_penalty),
                Event::BigPaired { first, second, .. } | Event::BigDelivered { first, second, .. } => {
                    add(first, self.big_bonus);
                    add(second, self.big_bonus);
                }
                _ => {}
            }
        }
    }

    /// Steps `env` with `actions` for one decision (the decision period,
    /// fewer at the episode's end), paying each step into `sum` and mixing
    /// the sum with the team's mean; returns the physics steps taken.
    pub fn hold(&self, env: &mut Env, actions: &[Action], sum: &mut [f32]) -> Result<u32> {
        let mut steps = 0;
        while steps < self.decision_period.max(1) && !env.is_done() {
            env.step(actions)?;
            self.pay(env, sum);
            steps += 1;
        }
        self.mix(sum);
        Ok(steps)
    }

    /// Each UAV's reward mixed with the team's mean, in place.
    pub fn mix(&self, rewards: &mut [f32]) {
        if self.team_reward == 0.0 || rewards.is_empty() {
            return;
        }
        let mean = rewards.iter().sum::<f32>() / rewards.len() as f32;
        let w = self.team_reward;
        for r in rewards {
            *r = (1.0 - w) * *r + w * mean;
        }
    }
}

/// One decision waiting for the n - 1 after it (n-step returns).
#[derive(Clone, Debug, Default)]
struct Decision {
    obs: Vec<f32>,
    actions: Vec<u8>,
    rewards: Vec<f32>,
}

/// A transition ready for the replay buffer.
#[derive(Clone, Debug, Default)]
struct Ready {
    obs: Vec<f32>,
    actions: Vec<u8>,
    rewards: Vec<f32>,
    next_obs: Vec<f32>,
    discount: f32,
}

struct Slot {
    env: Env,
    rng: EnvRng,
    policy: NeuralPolicy,
    probs: Vec<f32>,
    actions: Vec<Action>,
    /// Decisions not yet n steps old.
    window: VecDeque<Decision>,
    /// Transitions made by the last step, in order.
    ready: Vec<Ready>,
    /// Consumed decisions, whose buffers are reused.
    spare: Vec<Decision>,
}

impl Slot {
    /// One decision: choose, hold the actions for the decision period,
    /// sum and mix the rewards, and turn the decisions that now have their
    /// n successors (all of them when the episode ends) into transitions.
    /// Returns the physics steps taken.
    fn decide(&mut self, p: &Protocol) -> Result<u32> {
        let mut d = self.spare.pop().unwrap_or_default();
        d.obs.clear();
        d.obs.extend_from_slice(self.env.observations());
        let layout = *self.env.layout();
        crate::profile::time(crate::profile::Phase::ActorInference, || {
            self.policy.act(&d.obs, &layout, ActMode::Sample, &mut self.rng, &mut self.probs, &mut self.actions)
        })?;
        d.actions.clear();
        d.actions.extend(self.actions.iter().map(|&a| a as u8));
        d.rewards.clear();
        d.rewards.resize(self.actions.len(), 0.0);
        let steps = crate::profile::time(crate::profile::Phase::EnvStep, || {
            p.hold(&mut self.env, &self.actions, &mut d.rewards)
        })?;
        self.window.push_back(d);
        // Time limits are not terminal states: a transition cut short by
        // the episode's end bootstraps from its last observation, with the
        // discount of the decisions it holds.
        let done = self.env.is_done();
        while self.window.len() >= p.n_step.max(1) || (done && !self.window.is_empty()) {
            let m = self.window.len().min(p.n_step.max(1));
            let mut t = Ready::default();
            let first = &self.window[0];
            t.obs.clone_from(&first.obs);
            t.actions.clone_from(&first.actions);
            t.rewards = vec![0.0; first.rewards.len()];
            let mut g = 1.0f32;
            for later in self.window.iter().take(m) {
                for (sum, r) in t.rewards.iter_mut().zip(&later.rewards) {
                    *sum += g * r;
                }
                g *= p.gamma;
            }
            t.next_obs.extend_from_slice(self.env.observations());
            t.discount = g;
            self.ready.push(t);
            if let Some(used) = self.window.pop_front() {
                self.spare.push(used);
            }
        }
        Ok(steps)
    }
}

/// K environments and their exploring actors.
pub struct Rollouts {
    slots: Vec<Slot>,
    protocol: Protocol,
}

impl Rollouts {
    /// `envs` environments of `cfg`, turned into transitions by `protocol`.
    pub fn new(cfg: &EnvConfig, envs: usize, actors: Vec<Actor>, protocol: Protocol) -> Result<Self> {
        let n = cfg.num_agents;
        let slots = (0..envs)
            .map(|_| {
                Ok(Slot {
                    env: Env::new(cfg.clone())?,
                    rng: EnvRng::new(0),
                    policy: NeuralPolicy::new(actors.clone()),
                    probs: vec![0.0; n * Action::COUNT],
                    actions: vec![Action::Hover; n],
                    window: VecDeque::new(),
                    ready: Vec::new(),
                    spare: Vec::new(),
                })
            })
            .collect::<Result<_>>()?;
        Ok(Self { slots, protocol })
    }

    /// Starts episode `first + k` in environment k.
    pub fn reset(&mut self, seed: u64, first: u64) {
        for (k, s) in self.slots.iter_mut().enumerate() {
            let e = first + k as u64;
            s.env.reset(derive_seed(seed, stream::ENV, e));
            s.rng = EnvRng::new(derive_seed(seed, stream::ACT, e));
            s.window.clear();
        }
    }

    /// Swaps in a new protocol (a scheduled collision penalty changes it
    /// between batches of episodes).
    pub fn set_protocol(&mut self, protocol: Protocol) {
        self.protocol = protocol;
    }

    /// Swaps in new actors.
    pub fn set_actors(&mut self, actors: &[Actor]) {
        for s in &mut self.slots {
            s.policy = NeuralPolicy::new(actors.to_vec());
        }
    }

    /// One decision in every environment (`decision_period` physics steps,
    /// fewer at an episode's end); the transitions it completes go to
    /// `buffer`, in environment order. Returns whether the episodes are
    /// over and the physics steps taken over all environments.
    pub fn step(&mut self, buffer: &mut ReplayBuffer) -> Result<(bool, u64)> {
        let protocol = self.protocol;
        let results: Vec<Result<u32>> = crate::par::map_mut(&mut self.slots, |s| s.decide(&protocol));
        let mut steps = 0;
        for (s, r) in self.slots.iter_mut().zip(results) {
            steps += r? as u64;
            for t in s.ready.drain(..) {
                buffer.push(&t.obs, &t.actions, &t.rewards, &t.next_obs, t.discount);
            }
        }
        Ok((self.slots.iter().all(|s| s.env.is_done()), steps))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// 23 steps with k = 5, n = 3, w = 0.5, gamma 0.9: decisions at steps
    /// 0, 5, 10, 15 and 20 (the last holds 3 steps); the transitions
    /// against the same episode replayed by hand with the recorded actions.
    #[test]
    fn held_actions_summed_mixed_rewards_and_n_step_returns_by_hand() {
        let cfg = EnvConfig { num_agents: 3, episode_len: 23, ..EnvConfig::default() };
        let device = burn::tensor::Device::flex();
        let layout = fmaac_core::ObsLayout::new(cfg.resolved_radar_slots());
        let actors = crate::nets::actor::ActorBank::init(fmaac_core::nn::ActorArch::maac(), layout, 1, &device)
            .to_core()
            .unwrap();
        let protocol = Protocol { decision_period: 5, n_step: 3, team_reward: 0.5, gamma: 0.9, ..Protocol::default() };
        let mut r = Rollouts::new(&cfg, 1, actors, protocol).unwrap();
        r.reset(4, 0);
        let mut by_hand = r.slots[0].env.clone();
        let mut ready = Vec::new();
        let mut steps = Vec::new();
        loop {
            steps.push(r.slots[0].decide(&protocol).unwrap());
            ready.extend(r.slots[0].ready.drain(..).map(|t| (steps.len(), t)));
            if r.slots[0].env.is_done() {
                break;
            }
        }
        assert_eq!(steps, [5, 5, 5, 5, 3]);
        // Transitions appear once their 3 successors exist, the rest at the end.
        assert_eq!(ready.iter().map(|(d, _)| *d).collect::<Vec<_>>(), [3, 4, 5, 5, 5]);
        // Replay: per decision, its observation and its mixed reward sum.
        let (mut obs, mut rewards) = (Vec::new(), Vec::new());
        for (j, hold) in steps.iter().enumerate() {
            obs.push(by_hand.observations().to_vec());
            let actions: Vec<Action> =
                ready[j].1.actions.iter().map(|&a| Action::from_index(a as usize).unwrap()).collect();
            let mut sum = [0.0f32; 3];
            for _ in 0..*hold {
                by_hand.step(&actions).unwrap();
                sum.iter_mut().zip(by_hand.rewards()).for_each(|(s, r)| *s += r);
            }
            let mean = sum.iter().sum::<f32>() / 3.0;
            rewards.push(sum.iter().map(|r| 0.5 * r + 0.5 * mean).collect::<Vec<f32>>());
        }
        obs.push(by_hand.observations().to_vec());
        assert!(rewards.iter().flatten().any(|&r| r != 0.0), "the episode pays something");
        for (j, (_, t)) in ready.iter().enumerate() {
            let m = 3.min(5 - j);
            assert_eq!(t.obs, obs[j], "transition {j} starts at decision {j}");
            assert_eq!(t.next_obs, obs[j + m], "and bootstraps {m} decisions later");
            assert!((t.discount - 0.9f32.powi(m as i32)).abs() < 1e-6, "{j}: {}", t.discount);
            for (u, got) in t.rewards.iter().enumerate() {
                let want: f32 = (0..m).map(|i| 0.9f32.powi(i as i32) * rewards[j + i][u]).sum();
                assert!((got - want).abs() < 1e-4, "transition {j}, UAV {u}: {got} vs {want}");
            }
        }
    }

    /// The penalty lands on the UAV that began a contact, once per
    /// contact, and nothing changes without it.
    #[test]
    fn the_collision_penalty_is_paid_once_per_contact() {
        let cfg = EnvConfig { num_agents: 3, num_buildings: 0, max_small: 0, max_big: 0, ..EnvConfig::default() };
        let mut env = Env::new(cfg).unwrap();
        env.reset(0);
        // UAVs 0 and 1 face each other 1.2 m apart; UAV 2 flies alone.
        let w = env.world_mut_for_tests();
        for (u, x) in [(0, 0.0), (1, 1.2), (2, 6.0)] {
            w.uavs[u].position = fmaac_core::math::Vec3::new(x, 8.0, 0.0);
            w.uavs[u].velocity = fmaac_core::math::Vec3::ZERO;
        }
        env.refresh_for_tests();
        let charged = Protocol { collision_penalty: 30.0, ..Protocol::default() };
        let (mut contacts, mut steps) = ([0u32; 3], 0);
        let actions = [Action::Right, Action::Left, Action::Forward];
        while steps < 40 {
            env.step(&actions).unwrap();
            let (mut plain, mut extra) = ([0.0f32; 3], [0.0f32; 3]);
            Protocol::default().pay(&env, &mut plain);
            charged.pay(&env, &mut extra);
            assert_eq!(plain, env.rewards());
            for u in 0..3 {
                let began = env
                    .events()
                    .iter()
                    .filter(|e| matches!(e, fmaac_core::Event::Collision { uav, .. } if *uav == u))
                    .count() as u32;
                contacts[u] += began;
                assert!((plain[u] - extra[u] - 30.0 * began as f32).abs() < 1e-4, "UAV {u} at step {steps}");
            }
            steps += 1;
        }
        // Pressed together, the pair's contact is charged once each.
        assert_eq!(contacts, [1, 1, 0]);
    }

    /// The big-cargo bonus lands on both holders when the pair forms and
    /// again when it delivers, on nobody else, and on nothing else.
    #[test]
    fn the_big_bonus_pays_both_holders_on_pairing_and_delivery() {
        use fmaac_core::CargoKind;
        use fmaac_core::math::Vec3;
        use fmaac_core::world::Carrier;
        let cfg = EnvConfig { num_agents: 3, num_buildings: 0, ..EnvConfig::default() };
        let mut env = Env::new(cfg).unwrap();
        env.reset(3);
        let bonus = Protocol { big_bonus: 25.0, ..Protocol::default() };
        let place = |env: &mut Env, u: usize, p: Vec3| {
            let w = env.world_mut_for_tests();
            w.uavs[u].position = p;
            w.uavs[u].velocity = Vec3::ZERO;
            env.refresh_for_tests();
        };
        // Steps the env at rest and returns (the env's rewards, the
        // rewards with the bonus).
        let hover = |env: &mut Env| {
            env.step(&[Action::Hover; 3]).unwrap();
            let (mut plain, mut paid) = ([0.0f32; 3], [0.0f32; 3]);
            Protocol::default().pay(env, &mut plain);
            bonus.pay(env, &mut paid);
            assert_eq!(plain, env.rewards());
            (plain, paid)
        };
        let cube = env.world().cargo.iter().find(|c| c.kind == CargoKind::Big && c.carrier == Carrier::Waiting);
        let cube = cube.unwrap().position;
        for u in 1..3 {
            place(&mut env, u, Vec3::new(-6.0 + u as f32, 9.0, -6.0));
        }
        place(&mut env, 0, cube + Vec3::new(0.0, 0.92, 0.0));
        let (plain, paid) = hover(&mut env);
        assert_eq!((plain, paid), ([10.0, 0.0, 0.0], [10.0, 0.0, 0.0]), "a first hold earns no bonus");

        place(&mut env, 1, cube + Vec3::new(0.92, 0.0, 0.0));
        let (plain, paid) = hover(&mut env);
        assert_eq!((plain, paid), ([10.0, 20.0, 0.0], [35.0, 45.0, 0.0]), "pairing pays both holders");

        let held = env.world().uavs[0].holding.unwrap().cargo;
        let dest = env.world().cargo.iter().find(|c| c.id == held).unwrap().destination;
        place(&mut env, 0, dest + Vec3::new(-0.5, 1.5, 0.0));
        place(&mut env, 1, dest + Vec3::new(0.5, 1.5, 0.0));
        let (plain, paid) = hover(&mut env);
        assert_eq!((plain, paid), ([30.0, 30.0, 0.0], [55.0, 55.0, 0.0]), "delivery pays both again");
    }

    #[test]
    fn team_mixing_pays_each_its_share_of_the_mean() {
        let p = Protocol { team_reward: 0.25, ..Protocol::default() };
        let mut r = [4.0, 0.0, -10.0, 2.0];
        p.mix(&mut r);
        // Mean -1: 0.75 r_i - 0.25.
        assert_eq!(r, [2.75, -0.25, -7.75, 1.25]);
        let mut same = [3.0, -1.0];
        Protocol::default().mix(&mut same);
        assert_eq!(same, [3.0, -1.0]);
        let mut team = [3.0, -1.0];
        Protocol { team_reward: 1.0, ..Protocol::default() }.mix(&mut team);
        assert_eq!(team, [1.0, 1.0]);
    }

    #[test]
    fn seeds_differ_by_stream_and_episode_and_repeat() {
        assert_eq!(derive_seed(1, 2, 3), derive_seed(1, 2, 3));
        let all = [derive_seed(1, 1, 0), derive_seed(1, 2, 0), derive_seed(1, 1, 1), derive_seed(2, 1, 0)];
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }
}
