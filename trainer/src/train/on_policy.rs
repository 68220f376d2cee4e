//! The training loop of the on-policy learners (MAPPO, IPPO): K
//! environments play a batch of episodes together, cut into segments of
//! `rollout_len` decisions; after each segment the learner makes one PPO
//! update on it ([`crate::ppo::Ppo::update`]) and the rollouts take the new
//! actor. Run folder, metrics, checkpoints and `--resume` are the replay
//! learners' ([`super::folder`]): checkpoints fall on episode boundaries,
//! where every random stream restarts from the seed and the episode
//! counter, so a resumed run continues exactly.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fmaac_core::{EnvRng, ObsLayout};

use super::checkpoint::{Checkpoint, Progress};
use super::config::{Hyper, TrainConfig};
use super::folder::{METRICS, RunOptions, RunSummary, Session, record, truncate_log};
use super::rollout::{derive_seed, stream};
use crate::learner::UpdateStats;
use crate::ppo::Ppo;
use crate::ppo::rollout::{OnPolicyRollouts, Segment};
use crate::profile::{Phase, time};

/// A fresh PPO learner of the run, initialised from its seed.
pub fn new_ppo(cfg: &TrainConfig, device: &burn::tensor::Device) -> Result<Ppo> {
    let Hyper::Ppo(h) = &cfg.hyper else { bail!("{} is not an on-policy learner", cfg.algo.name()) };
    let layout = ObsLayout::new(cfg.env.resolved_radar_slots());
    Ppo::new(h.clone(), layout, cfg.env.num_agents, derive_seed(cfg.seed, 0, 0), device)
}

/// Trains the opened run `cfg` in `dir` (from `ckpt` when resuming).
pub(super) fn run(dir: &Path, cfg: TrainConfig, ckpt: Option<Checkpoint>, opts: &RunOptions) -> Result<RunSummary> {
    let Hyper::Ppo(hyper) = cfg.hyper.clone() else { bail!("{} is not an on-policy learner", cfg.algo.name()) };
    let mut ppo = new_ppo(&cfg, &opts.device)?;
    let mut progress = Progress::default();
    if let Some(c) = &ckpt {
        ppo.restore(&c.learner).context("the checkpoint does not fit this run's networks")?;
        progress = c.progress.clone();
        truncate_log(&dir.join(METRICS), progress.episodes)?;
    }
    let mut session = Session::start(dir, &cfg, opts, &progress)?;
    let mut segment = Segment::default();
    let mut rollouts: Option<OnPolicyRollouts> = None;
    while progress.episodes < cfg.episodes {
        let k = (cfg.envs as u64).min(cfg.episodes - progress.episodes) as usize;
        let r = match &mut rollouts {
            Some(r) if r.len() == k => r,
            _ => rollouts.insert(OnPolicyRollouts::new(&cfg.env, k, ppo.export_actor()?, cfg.protocol())?),
        };
        r.reset(cfg.seed, progress.episodes);
        r.set_protocol(cfg.protocol_at(progress.episodes));
        let mut rng = EnvRng::new(derive_seed(cfg.seed, stream::LEARN, progress.episodes));
        let mut stats: Vec<UpdateStats> = Vec::new();
        loop {
            let started = Instant::now();
            progress.env_steps += time(Phase::Rollout, || r.collect(hyper.rollout_len, &mut segment))?;
            session.rollout_seconds += started.elapsed().as_secs_f64();
            if segment.steps == 0 {
                break;
            }
            stats.push(time(Phase::Update, || ppo.update(&segment, &mut rng))?);
            progress.updates += ppo.steps_per_update(segment.states());
            r.set_actor(time(Phase::ExportActors, || ppo.export_actor())?);
        }
        session.clock(&mut progress);
        let records: Vec<_> = r
            .envs()
            .enumerate()
            .map(|(j, env)| record(env, progress.episodes + j as u64 + 1, &progress, &stats))
            .collect();
        time(Phase::Checkpoint, || {
            session.end_batch(&mut progress, &records, || Ok((ppo.state()?, vec![ppo.export_actor()?])))
        })?;
    }
    let done = ckpt.as_ref().is_some_and(|c| c.progress.episodes >= cfg.episodes);
    session.finish(&progress, done, || Ok(vec![ppo.export_actor()?]))
}
