//! The training loop of the on-policy learners (MAPPO, IPPO): K
//! environments play a batch of episodes together, cut into segments of
//! `rollout_len` decisions; after each segment the learner makes one PPO
//! update on it ([`crate::ppo::Ppo::update`]) and the rollouts take the new
//! actor. Run folder, metrics, checkpoints and `--resume` are the replay
//! learners' ([`super::run`]): checkpoints fall on episode boundaries,
//! where every random stream restarts from the seed and the episode
//! counter, so a resumed run continues exactly.

use std::fs;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use fmaac_core::{EnvRng, ObsLayout};

use super::checkpoint::{Checkpoint, Progress};
use super::config::{Hyper, TrainConfig};
use super::rollout::{derive_seed, stream};
use super::run::{CHECKPOINT, METRICS, POLICY, RunOptions, RunSummary, mean, policy_file, progress_bar, record};
use crate::learner::UpdateStats;
use crate::ppo::Ppo;
use crate::ppo::rollout::{OnPolicyRollouts, Segment};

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
        super::run::truncate_log(&dir.join(METRICS), progress.episodes)?;
    } else if let Some(path) = &cfg.init_actors {
        let file = crate::io::read_policy(path)?;
        let first = file.actors.first().with_context(|| format!("{} holds no actor", path.display()))?;
        ppo.load_actor(first).with_context(|| format!("cannot start this run from the actor of {}", path.display()))?;
    }
    let mut log = fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(dir.join(METRICS))
        .with_context(|| format!("cannot open {}", dir.join(METRICS).display()))?;
    let bar = progress_bar(dir, &cfg, opts, progress.episodes);
    let session = Instant::now();
    let (base_wall, base_steps) = (progress.wall_seconds, progress.env_steps);
    let mut recent: std::collections::VecDeque<f64> = Default::default();
    let mut last_checkpoint = progress.episodes / cfg.checkpoint_every;
    let mut rollout_seconds = 0.0;
    let mut segment = Segment::default();
    let mut rollouts: Option<OnPolicyRollouts> = None;
    while progress.episodes < cfg.episodes {
        let k = (cfg.envs as u64).min(cfg.episodes - progress.episodes) as usize;
        let r = match &mut rollouts {
            Some(r) if r.len() == k => r,
            _ => rollouts.insert(OnPolicyRollouts::new(&cfg.rollout_env(), k, ppo.export_actor()?, cfg.protocol())?),
        };
        r.reset(cfg.seed, progress.episodes);
        r.set_protocol(cfg.protocol_at(progress.episodes));
        r.set_actor(ppo.export_actor()?);
        let mut rng = EnvRng::new(derive_seed(cfg.seed, stream::LEARN, progress.episodes));
        let mut stats: Vec<UpdateStats> = Vec::new();
        loop {
            let started = Instant::now();
            progress.env_steps += r.collect(hyper.rollout_len, &mut segment)?;
            rollout_seconds += started.elapsed().as_secs_f64();
            if segment.steps == 0 {
                break;
            }
            stats.push(ppo.update(&segment, &mut rng)?);
            progress.updates += ppo.steps_per_update(segment.states());
            r.set_actor(ppo.export_actor()?);
        }
        progress.wall_seconds = base_wall + session.elapsed().as_secs_f64();
        let mut lines = String::new();
        for (j, env) in r.envs().enumerate() {
            let rec = record(env, progress.episodes + j as u64 + 1, &progress, &stats);
            recent.push_back(rec.mean_episode_reward);
            if recent.len() > 20 {
                recent.pop_front();
            }
            lines.push_str(&serde_json::to_string(&rec)?);
            lines.push('\n');
        }
        log.write_all(lines.as_bytes()).and_then(|_| log.flush()).context("cannot append to metrics.jsonl")?;
        progress.episodes += k as u64;

        let rate = (progress.env_steps - base_steps) as f64 / session.elapsed().as_secs_f64().max(1e-9);
        let recent_mean = mean(recent.iter().copied()).unwrap_or(0.0);
        bar.set_position(progress.episodes);
        bar.set_message(format!("{rate:.0} steps/s  reward {recent_mean:.2}"));
        if progress.episodes / cfg.checkpoint_every > last_checkpoint || progress.episodes >= cfg.episodes {
            last_checkpoint = progress.episodes / cfg.checkpoint_every;
            let ckpt = Checkpoint { progress: progress.clone(), fingerprint: cfg.fingerprint(), learner: ppo.state()? };
            ckpt.save(&dir.join(CHECKPOINT))?;
            crate::io::write_policy(
                &dir.join(POLICY),
                &policy_file(&cfg, vec![ppo.export_actor()?], progress.episodes)?,
            )?;
        }
    }
    bar.finish_and_clear();
    if ckpt.as_ref().is_some_and(|c| c.progress.episodes >= cfg.episodes) && !dir.join(POLICY).exists() {
        crate::io::write_policy(&dir.join(POLICY), &policy_file(&cfg, vec![ppo.export_actor()?], progress.episodes)?)?;
    }
    let session_steps = progress.env_steps - base_steps;
    Ok(RunSummary {
        episodes: progress.episodes,
        env_steps: progress.env_steps,
        updates: progress.updates,
        wall_seconds: progress.wall_seconds,
        env_steps_per_sec: session_steps as f64 / session.elapsed().as_secs_f64().max(1e-9),
        rollout_seconds,
        recent_mean_reward: mean(recent.iter().copied()).unwrap_or(0.0),
        policy: dir.join(POLICY),
    })
}
