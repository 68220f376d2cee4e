//! The training loop of the replay learners (MAAC, F-MAAC, MADDPG, DDPG),
//! as the reference's main script: K environments step together; every
//! `steps_per_update` decisions (summed over them; a decision is one
//! physics step unless the run has a decision period), once the buffer
//! holds a batch, the learner makes `updates_per_cycle` updates and the
//! rollout actors are refreshed.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use fmaac_core::{EnvRng, ObsLayout};

use super::checkpoint::{Checkpoint, Progress};
use super::config::{Hyper, TrainConfig};
use super::folder::{EpisodeRecord, METRICS, RunOptions, RunSummary, Session, mean, record, truncate_log};
use super::rollout::{Rollouts, derive_seed, stream};
use crate::ddpg::Ddpg;
use crate::learner::{Learner, UpdateStats};
use crate::maac::Maac;
use crate::profile::{Phase, time};
use crate::replay::{Batch, ReplayBuffer};

/// Fresh networks of the run's learner, initialised from its seed.
pub fn new_learner(cfg: &TrainConfig, device: &Device) -> Result<Box<dyn Learner>> {
    let layout = ObsLayout::new(cfg.env.resolved_radar_slots());
    let (n, seed) = (cfg.env.num_agents, derive_seed(cfg.seed, 0, 0));
    Ok(match &cfg.hyper {
        Hyper::Maac(h) => Box::new(Maac::new(h.clone(), layout, n, seed, device)?),
        Hyper::Ddpg(h) => {
            let centralised = cfg.algo == super::Algo::Maddpg;
            Box::new(Ddpg::new(h.clone(), centralised, layout, n, seed, device)?)
        }
        Hyper::Ppo(_) => bail!(
            "{} learns on-policy, without a replay learner's critic of every action; this needs MAAC, F-MAAC, \
             MADDPG or DDPG",
            cfg.algo.name()
        ),
    })
}

/// Trains the opened run `cfg` in `dir` (from `ckpt` when resuming).
pub(super) fn run(dir: &Path, cfg: TrainConfig, ckpt: Option<Checkpoint>, opts: &RunOptions) -> Result<RunSummary> {
    let n = cfg.env.num_agents;
    let layout = ObsLayout::new(cfg.env.resolved_radar_slots());
    let mut learner = new_learner(&cfg, &opts.device)?;
    let mut progress = Progress::default();
    if let Some(c) = &ckpt {
        learner.restore(&c.learner).context("the checkpoint does not fit this run's networks")?;
        progress = c.progress.clone();
        truncate_log(&dir.join(METRICS), progress.episodes)?;
    }
    let mut buffer = ReplayBuffer::new(n, layout.len(), cfg.buffer);
    let mut rollouts = Rollouts::new(&cfg.env, cfg.envs, learner.export_actors()?, cfg.protocol())?;
    let mut session = Session::start(dir, &cfg, opts, &progress)?;
    let mut batch = Batch::default();
    while progress.episodes < cfg.episodes {
        let k = (cfg.envs as u64).min(cfg.episodes - progress.episodes) as usize;
        if rollouts.len() != k {
            rollouts = Rollouts::new(&cfg.env, k, learner.export_actors()?, cfg.protocol())?;
        }
        rollouts.reset(cfg.seed, progress.episodes);
        rollouts.set_protocol(cfg.protocol_at(progress.episodes));
        let mut rng = EnvRng::new(derive_seed(cfg.seed, stream::LEARN, progress.episodes));
        let mut stats: Vec<UpdateStats> = Vec::new();
        loop {
            let started = Instant::now();
            let (done, steps) = time(Phase::Rollout, || rollouts.step(&mut buffer))?;
            session.rollout_seconds += started.elapsed().as_secs_f64();
            let before = progress.env_steps;
            progress.env_steps += steps;
            // A cycle every `steps_per_update` decisions over all
            // environments, counted in physics steps.
            let spu = cfg.steps_per_update as u64 * cfg.decision_period as u64;
            if progress.env_steps / spu > before / spu && buffer.len() >= cfg.batch {
                for _ in 0..cfg.updates_per_cycle {
                    time(Phase::ReplaySample, || buffer.sample(cfg.batch, cfg.normalise_rewards, &mut rng, &mut batch));
                    stats.push(time(Phase::Update, || learner.update(&batch, &mut rng)));
                    progress.updates += 1;
                }
                time(Phase::ExportActors, || -> Result<()> {
                    rollouts.set_actors(&learner.export_actors()?);
                    Ok(())
                })?;
            }
            if done {
                break;
            }
        }
        session.clock(&mut progress);
        let (reward_mean, reward_std) = if buffer.is_empty() {
            (None, None)
        } else {
            let s: Vec<(f64, f64)> = (0..n).map(|a| buffer.reward_stats(a)).collect();
            (mean(s.iter().map(|x| x.0)), mean(s.iter().map(|x| x.1)))
        };
        let records: Vec<EpisodeRecord> = rollouts
            .envs()
            .enumerate()
            .map(|(j, env)| EpisodeRecord {
                reward_mean,
                reward_std,
                ..record(env, progress.episodes + j as u64 + 1, &progress, &stats)
            })
            .collect();
        time(Phase::Checkpoint, || {
            session.end_batch(&mut progress, &records, || Ok((learner.state()?, learner.export_actors()?)))
        })?;
    }
    let done = ckpt.as_ref().is_some_and(|c| c.progress.episodes >= cfg.episodes);
    session.finish(&progress, done, || learner.export_actors())
}
