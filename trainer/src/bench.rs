//! `trainer bench`: throughput measurements that the README quotes.

use std::time::Instant;

use anyhow::Result;
use fmaac_core::{ActMode, Action, Env, EnvConfig, EnvRng, Policy, RandomPolicy};
use serde::Serialize;

/// Result of `trainer bench env`.
#[derive(Clone, Debug, Serialize)]
pub struct EnvBench {
    /// UAVs per environment.
    pub agents: usize,
    /// Steps measured (after warm-up).
    pub steps: u64,
    /// Wall time of the measured steps (s).
    pub seconds: f64,
    /// Environment steps per second, observations included.
    pub env_steps_per_sec: f64,
    /// UAV-steps per second (`env_steps_per_sec x agents`).
    pub uav_steps_per_sec: f64,
    /// Microseconds per environment step.
    pub micros_per_step: f64,
}

/// Steps one environment on the current thread with random actions,
/// resetting at each episode end, and times it.
pub fn env(cfg: &EnvConfig, steps: u64) -> Result<EnvBench> {
    let mut env = Env::new(cfg.clone())?;
    let n = cfg.num_agents;
    let layout = *env.layout();
    let mut rng = EnvRng::new(1);
    let mut policy = RandomPolicy;
    let mut actions = vec![Action::Hover; n];
    let mut probs = vec![0.0; n * Action::COUNT];
    let mut episode = 0;
    let mut run = |env: &mut Env, count: u64| -> Result<f64> {
        let mut checksum = 0.0f64;
        for _ in 0..count {
            if env.is_done() {
                episode += 1;
                env.reset(episode);
            }
            policy.act(
                env.observations(),
                &layout,
                ActMode::Sample,
                &mut rng,
                &mut probs,
                &mut actions,
            );
            let s = env.step(&actions)?;
            checksum += s.rewards[0] as f64 + s.observations[s.observations.len() - 1] as f64;
        }
        Ok(checksum)
    };
    run(&mut env, (steps / 20).max(1000))?;
    let start = Instant::now();
    let checksum = run(&mut env, steps)?;
    let seconds = start.elapsed().as_secs_f64();
    std::hint::black_box(checksum);
    let per_sec = steps as f64 / seconds;
    Ok(EnvBench {
        agents: n,
        steps,
        seconds,
        env_steps_per_sec: per_sec,
        uav_steps_per_sec: per_sec * n as f64,
        micros_per_step: 1e6 / per_sec,
    })
}
