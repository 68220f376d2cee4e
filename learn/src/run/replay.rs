//! A batch of episodes of the replay learners (MAAC, F-MAAC, MADDPG,
//! DDPG), as the reference's main script: K environments step together;
//! every `steps_per_update` decisions (summed over them; a decision is one
//! physics step unless the run has a decision period), once the buffer
//! holds a batch, the learner makes `updates_per_cycle` updates and the
//! rollout actors are refreshed.

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use fmaac_core::nn::Actor;
use fmaac_core::{EnvRng, ObsLayout};
use web_time::Instant;

use super::{EpisodeRecord, Played, record};
use crate::checkpoint::{Checkpoint, Progress};
use crate::config::{Algo, Hyper, TrainConfig};
use crate::ddpg::Ddpg;
use crate::learner::{Learner, LearnerState, UpdateStats};
use crate::maac::Maac;
use crate::profile::{Phase, time};
use crate::replay::{Batch, ReplayBuffer};
use crate::rollout::{Rollouts, derive_seed, stream};
use crate::stats::mean;

/// Fresh networks of the run's learner, initialised from its seed.
pub fn new_learner(cfg: &TrainConfig, device: &Device) -> Result<Box<dyn Learner>> {
    let layout = ObsLayout::new(cfg.env.resolved_radar_slots());
    let (n, seed) = (cfg.env.num_agents, derive_seed(cfg.seed, 0, 0));
    Ok(match &cfg.hyper {
        Hyper::Maac(h) => Box::new(Maac::new(h.clone(), layout, n, seed, device)?),
        Hyper::Ddpg(h) => {
            let centralised = cfg.algo == Algo::Maddpg;
            Box::new(Ddpg::new(h.clone(), centralised, layout, n, seed, device)?)
        }
        Hyper::Ppo(_) => bail!(
            "{} learns on-policy, without a replay learner's critic of every action; this needs MAAC, F-MAAC, \
             MADDPG or DDPG",
            cfg.algo.name()
        ),
    })
}

/// The learner, its buffer and its environments between batches.
pub(super) struct ReplayRun {
    learner: Box<dyn Learner>,
    buffer: ReplayBuffer,
    rollouts: Rollouts,
    batch: Batch,
}

impl ReplayRun {
    /// The run `cfg`'s learner, from `ckpt` when resuming.
    pub fn new(cfg: &TrainConfig, ckpt: Option<&Checkpoint>, device: &Device) -> Result<Self> {
        let layout = ObsLayout::new(cfg.env.resolved_radar_slots());
        let mut learner = new_learner(cfg, device)?;
        if let Some(c) = ckpt {
            learner.restore(&c.learner).context("the checkpoint does not fit this run's networks")?;
        }
        let buffer = ReplayBuffer::new(cfg.env.num_agents, layout.len(), cfg.buffer);
        let rollouts = Rollouts::new(&cfg.env, cfg.envs, learner.export_actors()?, cfg.protocol())?;
        Ok(Self { learner, buffer, rollouts, batch: Batch::default() })
    }

    /// Plays the next `k` episodes together, updating as they go.
    pub fn play(&mut self, cfg: &TrainConfig, k: usize, progress: &mut Progress) -> Result<Played> {
        if self.rollouts.len() != k {
            self.rollouts = Rollouts::new(&cfg.env, k, self.learner.export_actors()?, cfg.protocol())?;
        }
        let (rollouts, buffer, learner) = (&mut self.rollouts, &mut self.buffer, &mut self.learner);
        rollouts.reset(cfg.seed, progress.episodes);
        rollouts.set_protocol(cfg.protocol_at(progress.episodes));
        let mut rng = EnvRng::new(derive_seed(cfg.seed, stream::LEARN, progress.episodes));
        let mut played = Played::default();
        loop {
            let started = Instant::now();
            let (done, steps) = time(Phase::Rollout, || rollouts.step(buffer))?;
            played.rollout_seconds += started.elapsed().as_secs_f64();
            let before = progress.env_steps;
            progress.env_steps += steps;
            // A cycle every `steps_per_update` decisions over all
            // environments, counted in physics steps.
            let spu = cfg.steps_per_update as u64 * cfg.decision_period as u64;
            if progress.env_steps / spu > before / spu && buffer.len() >= cfg.batch {
                for _ in 0..cfg.updates_per_cycle {
                    time(Phase::ReplaySample, || {
                        buffer.sample(cfg.batch, cfg.normalise_rewards, &mut rng, &mut self.batch)
                    });
                    played.stats.push(time(Phase::Update, || learner.update(&self.batch, &mut rng)));
                    progress.updates += 1;
                }
                time(Phase::ExportActors, || -> Result<()> {
                    rollouts.set_actors(&learner.export_actors()?);
                    Ok(())
                })?;
            }
            if done {
                return Ok(played);
            }
        }
    }

    /// The log lines of the episodes just played, numbered from `first`,
    /// with the reward normaliser's state.
    pub fn records(&self, first: u64, progress: &Progress, stats: &[UpdateStats]) -> Vec<EpisodeRecord> {
        let (reward_mean, reward_std) = if self.buffer.is_empty() {
            (None, None)
        } else {
            let n = self.rollouts.envs().next().map_or(0, |e| e.config().num_agents);
            let s: Vec<(f64, f64)> = (0..n).map(|a| self.buffer.reward_stats(a)).collect();
            (mean(s.iter().map(|x| x.0)), mean(s.iter().map(|x| x.1)))
        };
        self.rollouts
            .envs()
            .enumerate()
            .map(|(j, env)| EpisodeRecord { reward_mean, reward_std, ..record(env, first + j as u64, progress, stats) })
            .collect()
    }

    /// Every network and optimiser.
    pub fn state(&self) -> Result<LearnerState> {
        self.learner.state()
    }

    /// The actors in plain Rust.
    pub fn export_actors(&self) -> Result<Vec<Actor>> {
        self.learner.export_actors()
    }
}
