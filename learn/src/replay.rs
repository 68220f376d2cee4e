//! The replay buffer of the off-policy learners (MAAC, F-MAAC, MADDPG,
//! DDPG): joint transitions of all agents, sampled with replacement.
//!
//! One transition holds every agent's observation, action, reward, next
//! observation and the discount of its bootstrap, in flat arrays (agent-major within a
//! transition) so a minibatch gathers into contiguous rows for the
//! networks. Storage grows on demand up to `capacity` (the reference's 1e6),
//! then the oldest transitions are overwritten.
//!
//! Reward normalisation (the reference default, a flag here) divides each
//! agent's sampled rewards by the buffer's standard deviation after
//! subtracting its mean; the sums behind both are kept as transitions come
//! and go, so a sample costs O(batch), not O(buffer).

use anyhow::Result;
use fmaac_core::{ActMode, Action, Env, EnvConfig, EnvRng, Policy, RandomPolicy};

/// A minibatch, agent-major: `obs[(a * batch + b) * obs_dim ..]` is agent
/// `a`'s observation in sample `b`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    /// Samples in the batch.
    pub size: usize,
    /// `agents * size * obs_dim` observations.
    pub obs: Vec<f32>,
    /// `agents * size` action indices.
    pub actions: Vec<u8>,
    /// `agents * size` rewards (normalised when asked).
    pub rewards: Vec<f32>,
    /// `agents * size * obs_dim` next observations.
    pub next_obs: Vec<f32>,
    /// `agents * size` discounts of the next observation's value in the
    /// target, `y = r + discount * V(next)`: gamma for a one-step
    /// transition, gamma^m for an m-step one, 0 at a terminal state.
    pub discounts: Vec<f32>,
}

/// Fixed-capacity ring of joint transitions.
#[derive(Clone, Debug)]
pub struct ReplayBuffer {
    agents: usize,
    obs_dim: usize,
    capacity: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<u8>,
    rewards: Vec<f32>,
    discounts: Vec<f32>,
    /// Per agent: sum and sum of squares of the stored rewards.
    reward_sums: Vec<(f64, f64)>,
}

impl ReplayBuffer {
    /// An empty buffer for `agents` agents with `obs_dim` floats each,
    /// holding at most `capacity` transitions.
    pub fn new(agents: usize, obs_dim: usize, capacity: usize) -> Self {
        Self {
            agents,
            obs_dim,
            capacity: capacity.max(1),
            len: 0,
            next: 0,
            obs: Vec::new(),
            next_obs: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            discounts: Vec::new(),
            reward_sums: vec![(0.0, 0.0); agents],
        }
    }

    /// Transitions stored.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is stored yet.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one joint transition; slices hold all agents, agent-major
    /// (`agents * obs_dim` observations, `agents` of the rest). `discount`
    /// is what the target multiplies the next observation's value by (see
    /// [`Batch::discounts`]).
    pub fn push(&mut self, obs: &[f32], actions: &[u8], rewards: &[f32], next_obs: &[f32], discount: f32) {
        let (n, d) = (self.agents, self.obs_dim);
        debug_assert_eq!((obs.len(), actions.len(), rewards.len(), next_obs.len()), (n * d, n, n, n * d));
        if self.len < self.capacity && self.next == self.len {
            self.obs.extend_from_slice(&obs[..n * d]);
            self.next_obs.extend_from_slice(&next_obs[..n * d]);
            self.actions.extend_from_slice(&actions[..n]);
            self.rewards.extend_from_slice(&rewards[..n]);
            self.discounts.extend(std::iter::repeat_n(discount, n));
            self.len += 1;
        } else {
            let i = self.next;
            for (a, sums) in self.reward_sums.iter_mut().enumerate() {
                let old = self.rewards[i * n + a] as f64;
                sums.0 -= old;
                sums.1 -= old * old;
            }
            self.obs[i * n * d..(i + 1) * n * d].copy_from_slice(&obs[..n * d]);
            self.next_obs[i * n * d..(i + 1) * n * d].copy_from_slice(&next_obs[..n * d]);
            self.actions[i * n..(i + 1) * n].copy_from_slice(&actions[..n]);
            self.rewards[i * n..(i + 1) * n].copy_from_slice(&rewards[..n]);
            self.discounts[i * n..(i + 1) * n].fill(discount);
        }
        for (a, sums) in self.reward_sums.iter_mut().enumerate() {
            let r = rewards[a] as f64;
            sums.0 += r;
            sums.1 += r * r;
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// Mean and (population) standard deviation of agent `a`'s stored
    /// rewards.
    pub fn reward_stats(&self, a: usize) -> (f64, f64) {
        let n = self.len.max(1) as f64;
        let (s, sq) = self.reward_sums[a];
        let mean = s / n;
        (mean, (sq / n - mean * mean).max(0.0).sqrt())
    }

    /// Draws `size` transitions uniformly with replacement into `out`;
    /// with `normalise`, each agent's rewards become `(r - mean) / std`
    /// over the whole buffer (left as they are while the std is 0).
    pub fn sample(&self, size: usize, normalise: bool, rng: &mut EnvRng, out: &mut Batch) {
        let (n, d) = (self.agents, self.obs_dim);
        out.size = size;
        out.obs.resize(n * size * d, 0.0);
        out.next_obs.resize(n * size * d, 0.0);
        out.actions.resize(n * size, 0);
        out.rewards.resize(n * size, 0.0);
        out.discounts.resize(n * size, 0.0);
        if self.len == 0 {
            return;
        }
        let stats: Vec<(f64, f64)> = (0..n).map(|a| self.reward_stats(a)).collect();
        for b in 0..size {
            let i = rng.below(self.len);
            for (a, &(mean, std)) in stats.iter().enumerate() {
                let (src, dst) = ((i * n + a) * d, (a * size + b) * d);
                out.obs[dst..dst + d].copy_from_slice(&self.obs[src..src + d]);
                out.next_obs[dst..dst + d].copy_from_slice(&self.next_obs[src..src + d]);
                let r = self.rewards[i * n + a];
                out.rewards[a * size + b] = if normalise && std > 0.0 { ((r as f64 - mean) / std) as f32 } else { r };
                out.actions[a * size + b] = self.actions[i * n + a];
                out.discounts[a * size + b] = self.discounts[i * n + a];
            }
        }
    }
}

/// Transitions of random play on `cfg`, to sample minibatches from.
pub fn random_replay(cfg: &EnvConfig, transitions: usize, seed: u64) -> Result<ReplayBuffer> {
    let mut env = Env::new(cfg.clone())?;
    let n = cfg.num_agents;
    let layout = *env.layout();
    let mut buffer = ReplayBuffer::new(n, layout.len(), transitions);
    let mut rng = EnvRng::new(seed);
    let (mut actions, mut probs) = (vec![Action::Hover; n], vec![0.0; n * Action::COUNT]);
    let mut episode = seed;
    for _ in 0..transitions {
        if env.is_done() {
            episode += 1;
            env.reset(episode);
        }
        let before = env.observations().to_vec();
        RandomPolicy.act(&before, &layout, ActMode::Sample, &mut rng, &mut probs, &mut actions)?;
        let indices: Vec<u8> = actions.iter().map(|&a| a as u8).collect();
        let s = env.step(&actions)?;
        // The paper's MAAC discount; the benchmark times updates, not values.
        buffer.push(&before, &indices, s.rewards, s.observations, 0.99);
    }
    Ok(buffer)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Transition `t` of 2 agents with 3-float observations: obs values
    /// encode (t, agent), reward of agent a is t + 10 a.
    fn push(buf: &mut ReplayBuffer, t: usize) {
        let obs: Vec<f32> = (0..6).map(|k| (t * 100 + k) as f32).collect();
        let next: Vec<f32> = obs.iter().map(|x| x + 0.5).collect();
        buf.push(
            &obs,
            &[t as u8 % 7, (t as u8 + 1) % 7],
            &[t as f32, t as f32 + 10.0],
            &next,
            if t % 4 == 3 { 0.0 } else { 0.9 },
        );
    }

    #[test]
    fn samples_keep_each_transition_whole_and_agent_major() {
        let mut buf = ReplayBuffer::new(2, 3, 100);
        for t in 0..10 {
            push(&mut buf, t);
        }
        let mut batch = Batch::default();
        buf.sample(64, false, &mut EnvRng::new(1), &mut batch);
        for b in 0..64 {
            let t = (batch.obs[b * 3] / 100.0) as usize;
            assert_eq!(batch.obs[(64 + b) * 3], (t * 100 + 3) as f32, "agent 1 row of the same transition");
            assert_eq!(batch.next_obs[b * 3 + 2], (t * 100 + 2) as f32 + 0.5);
            assert_eq!((batch.rewards[b], batch.rewards[64 + b]), (t as f32, t as f32 + 10.0));
            assert_eq!(batch.actions[64 + b], (t as u8 + 1) % 7);
            assert_eq!(batch.discounts[b], if t % 4 == 3 { 0.0 } else { 0.9 });
        }
    }

    #[test]
    fn sampling_is_with_replacement_and_covers_the_buffer() {
        let mut buf = ReplayBuffer::new(2, 3, 100);
        for t in 0..4 {
            push(&mut buf, t);
        }
        let mut batch = Batch::default();
        buf.sample(400, false, &mut EnvRng::new(3), &mut batch);
        let mut seen = [0; 4];
        for b in 0..400 {
            seen[(batch.obs[b * 3] / 100.0) as usize] += 1;
        }
        assert!(seen.iter().all(|&c| (60..140).contains(&c)), "{seen:?}");
    }

    #[test]
    fn a_full_buffer_overwrites_the_oldest_and_keeps_its_statistics() {
        let mut buf = ReplayBuffer::new(2, 3, 5);
        for t in 0..12 {
            push(&mut buf, t);
        }
        assert_eq!(buf.len(), 5);
        // Transitions 7..12 remain: agent 0 rewards 7, 8, 9, 10, 11.
        let (mean, std) = buf.reward_stats(0);
        assert!((mean - 9.0).abs() < 1e-9 && (std - 2f64.sqrt()).abs() < 1e-9, "{mean} {std}");
        let mut batch = Batch::default();
        buf.sample(50, false, &mut EnvRng::new(2), &mut batch);
        assert!(batch.rewards[..50].iter().all(|&r| (7.0..=11.0).contains(&r)));
    }

    #[test]
    fn normalised_rewards_use_the_buffer_mean_and_std() {
        let mut buf = ReplayBuffer::new(2, 3, 100);
        for t in 0..5 {
            push(&mut buf, t);
        }
        // Agent 0 rewards 0..4: mean 2, population std sqrt(2).
        let mut batch = Batch::default();
        buf.sample(20, true, &mut EnvRng::new(4), &mut batch);
        for b in 0..20 {
            let t = batch.obs[b * 3] / 100.0;
            let want = (t - 2.0) / 2f32.sqrt();
            assert!((batch.rewards[b] - want).abs() < 1e-6 && (batch.rewards[20 + b] - want).abs() < 1e-6);
        }
        // A constant reward has no spread: left as it is.
        let mut flat = ReplayBuffer::new(1, 1, 10);
        flat.push(&[0.0], &[0], &[3.0], &[0.0], 0.9);
        flat.push(&[0.0], &[0], &[3.0], &[0.0], 0.9);
        flat.sample(4, true, &mut EnvRng::new(5), &mut batch);
        assert!(batch.rewards.iter().all(|&r| r == 3.0));
    }
}
