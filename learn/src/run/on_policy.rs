//! A batch of episodes of the on-policy learners (MAPPO, IPPO): K
//! environments play their episodes together, cut into segments of
//! `rollout_len` decisions; after each segment the learner makes one PPO
//! update on it ([`crate::ppo::Ppo::update`]) and the rollouts take the new
//! actor. Batches end on episode boundaries, where every random stream
//! restarts from the seed and the episode counter, so a resumed run
//! continues exactly.

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use fmaac_core::nn::Actor;
use fmaac_core::{EnvRng, ObsLayout};
use web_time::Instant;

use super::{EpisodeRecord, Played, record};
use crate::checkpoint::{Checkpoint, Progress};
use crate::config::{Hyper, TrainConfig};
use crate::learner::{LearnerState, UpdateStats};
use crate::ppo::rollout::{OnPolicyRollouts, Segment};
use crate::ppo::{Ppo, PpoHyper};
use crate::profile::{Phase, time};
use crate::rollout::{derive_seed, stream};

/// A fresh PPO learner of the run, initialised from its seed.
pub fn new_ppo(cfg: &TrainConfig, device: &Device) -> Result<Ppo> {
    let Hyper::Ppo(h) = &cfg.hyper else { bail!("{} is not an on-policy learner", cfg.algo.name()) };
    let layout = ObsLayout::new(cfg.env.resolved_radar_slots());
    Ppo::new(h.clone(), layout, cfg.env.num_agents, derive_seed(cfg.seed, 0, 0), device)
}

/// The learner and its environments between batches.
pub(super) struct OnPolicyRun {
    hyper: PpoHyper,
    ppo: Ppo,
    segment: Segment,
    rollouts: Option<OnPolicyRollouts>,
}

impl OnPolicyRun {
    /// The run `cfg`'s learner, from `ckpt` when resuming.
    pub fn new(cfg: &TrainConfig, ckpt: Option<&Checkpoint>, device: &Device) -> Result<Self> {
        let Hyper::Ppo(hyper) = cfg.hyper.clone() else { bail!("{} is not an on-policy learner", cfg.algo.name()) };
        let mut ppo = new_ppo(cfg, device)?;
        if let Some(c) = ckpt {
            ppo.restore(&c.learner).context("the checkpoint does not fit this run's networks")?;
        }
        Ok(Self { hyper, ppo, segment: Segment::default(), rollouts: None })
    }

    /// Plays the next `k` episodes together, updating after each segment.
    pub fn play(&mut self, cfg: &TrainConfig, k: usize, progress: &mut Progress) -> Result<Played> {
        let r = match &mut self.rollouts {
            Some(r) if r.len() == k => r,
            _ => self.rollouts.insert(OnPolicyRollouts::new(&cfg.env, k, self.ppo.export_actor()?, cfg.protocol())?),
        };
        r.reset(cfg.seed, progress.episodes);
        r.set_protocol(cfg.protocol_at(progress.episodes));
        let mut rng = EnvRng::new(derive_seed(cfg.seed, stream::LEARN, progress.episodes));
        let mut played = Played::default();
        loop {
            let started = Instant::now();
            progress.env_steps += time(Phase::Rollout, || r.collect(self.hyper.rollout_len, &mut self.segment))?;
            played.rollout_seconds += started.elapsed().as_secs_f64();
            if self.segment.steps == 0 {
                return Ok(played);
            }
            played.stats.push(time(Phase::Update, || self.ppo.update(&self.segment, &mut rng))?);
            progress.updates += self.ppo.steps_per_update(self.segment.states());
            r.set_actor(time(Phase::ExportActors, || self.ppo.export_actor())?);
        }
    }

    /// The log lines of the episodes just played, numbered from `first`.
    pub fn records(&self, first: u64, progress: &Progress, stats: &[UpdateStats]) -> Vec<EpisodeRecord> {
        let Some(r) = &self.rollouts else { return Vec::new() };
        r.envs().enumerate().map(|(j, env)| record(env, first + j as u64, progress, stats)).collect()
    }

    /// Every network and optimiser.
    pub fn state(&self) -> Result<LearnerState> {
        self.ppo.state()
    }

    /// The shared actor, once per run as a policy file holds it.
    pub fn export_actors(&self) -> Result<Vec<Actor>> {
        Ok(vec![self.ppo.export_actor()?])
    }
}
