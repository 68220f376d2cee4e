//! The training loop of every learner, as the reference's main script:
//! K environments step together; every `steps_per_update` decisions
//! (summed over them; a decision is one physics step unless the run has a
//! decision period), once the buffer holds a batch, the learner makes
//! `updates_per_cycle` updates and the rollout actors are refreshed.

use std::collections::VecDeque;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use fmaac_core::{EnvRng, ObsLayout, PolicyFile};
use indicatif::{ProgressBar, ProgressStyle};

use super::checkpoint::{Checkpoint, Progress};
use super::config::{Hyper, TrainConfig};
use super::rollout::{Rollouts, derive_seed, stream};
use crate::ddpg::Ddpg;
use crate::learner::{Learner, UpdateStats};
use crate::maac::Maac;
use crate::profile::{Phase, time};
use crate::replay::{Batch, ReplayBuffer};

/// One line of `metrics.jsonl`: a finished episode, and the mean of the
/// updates made while it ran.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EpisodeRecord {
    /// 1-based episode number.
    pub episode: u64,
    /// Environment steps of the run when it ended (all environments).
    pub env_steps: u64,
    /// Mean over UAVs of their episode return.
    pub mean_episode_reward: f64,
    /// Small cargo delivered.
    pub small: u32,
    /// Big cargo delivered.
    pub big: u32,
    /// The paper's Score ([`fmaac_core::EpisodeMetrics::score`]).
    pub score: f64,
    /// Distance flown by all UAVs (m).
    pub movement: f64,
    /// Collisions.
    pub collisions: u32,
    /// Updates of the run so far.
    pub updates: u64,
    /// Mean critic loss of this episode's updates (none before the first).
    pub critic_loss: Option<f64>,
    /// Mean actor loss.
    pub actor_loss: Option<f64>,
    /// Mean policy entropy (nats).
    pub policy_entropy: Option<f64>,
    /// Mean attention entropy (nats).
    pub attention_entropy: Option<f64>,
    /// Mean fraction of non-zero dissimilarity weights (F-MAAC).
    pub dissimilarity_nonzero: Option<f64>,
    /// Training wall time of the run so far (s).
    pub wall_seconds: f64,
    /// Whether the scripted planner flew this episode (planner-guided
    /// exploration) rather than the actors.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub guided: bool,
    /// Mean entropy weight alpha of the episode's updates (MAAC, F-MAAC).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<f64>,
    /// Mean critic value of the sampled transitions' actions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q_mean: Option<f64>,
    /// Mean critic target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_mean: Option<f64>,
    /// Mean standard deviation of the actors' advantages.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub advantage_std: Option<f64>,
    /// The reward normaliser's mean and standard deviation (the replay
    /// buffer's, averaged over UAVs) when the episode ended.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward_mean: Option<f64>,
    /// See `reward_mean`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reward_std: Option<f64>,
    /// PPO: the mean share of samples whose ratio left the clip range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_fraction: Option<f64>,
}

/// How `train` runs.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Continue the run in the folder instead of starting one.
    pub resume: bool,
    /// Draw a progress bar on stderr.
    pub progress: bool,
    /// Where the networks live.
    pub device: Device,
    /// Draw the bar in this group (runs in parallel), labelled with the
    /// run folder's name.
    pub bars: Option<indicatif::MultiProgress>,
}

impl RunOptions {
    /// A fresh run (or `resume`), with or without a bar, on `device`.
    pub fn new(resume: bool, progress: bool, device: Device) -> Self {
        Self { resume, progress, device, bars: None }
    }
}

/// What a finished `train` reports.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RunSummary {
    /// Episodes of the run.
    pub episodes: u64,
    /// Environment steps of the run.
    pub env_steps: u64,
    /// Updates of the run.
    pub updates: u64,
    /// Training wall time over all sessions (s).
    pub wall_seconds: f64,
    /// Environment steps per second in this session, updates included.
    pub env_steps_per_sec: f64,
    /// Seconds of this session spent in rollouts (choosing actions and
    /// stepping the environments), without the updates.
    pub rollout_seconds: f64,
    /// Mean episode reward of the last (up to) 20 episodes the actors flew.
    pub recent_mean_reward: f64,
    /// The policy file written.
    pub policy: PathBuf,
}

pub(super) const CONFIG: &str = "config.json";
pub(super) const METRICS: &str = "metrics.jsonl";
pub(super) const CHECKPOINT: &str = "checkpoint.safetensors";
pub(super) const POLICY: &str = "policy.safetensors";

/// The folder of the checkpoints a run keeps, and their names' parts.
const KEPT: &str = "checkpoints";
const KEPT_PREFIX: &str = "episode-";
const KEPT_SUFFIX: &str = ".safetensors";

/// Where the checkpoint kept after `episodes` episodes lives
/// (`TrainConfig::keep_checkpoints_every`).
pub fn kept_checkpoint(dir: &Path, episodes: u64) -> PathBuf {
    dir.join(KEPT).join(format!("{KEPT_PREFIX}{episodes:06}{KEPT_SUFFIX}"))
}

/// Every checkpoint the run in `dir` kept, in episode order (their names
/// sort so); none if it kept none.
pub fn kept_checkpoints(dir: &Path) -> Result<Vec<PathBuf>> {
    let kept = dir.join(KEPT);
    if !kept.is_dir() {
        return Ok(Vec::new());
    }
    let mut files = Vec::new();
    for entry in std::fs::read_dir(&kept).with_context(|| format!("cannot read {}", kept.display()))? {
        let path = entry?.path();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if name.starts_with(KEPT_PREFIX) && name.ends_with(KEPT_SUFFIX) {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

/// Opens the run folder: a fresh run writes `config.json` (refusing a
/// folder that already holds a run); a resumed one reads it back (with a
/// new episode budget if given) and loads the checkpoint.
pub(super) fn open(
    dir: &Path,
    fresh: TrainConfig,
    resume: bool,
    episodes: Option<u64>,
) -> Result<(TrainConfig, Option<Checkpoint>)> {
    let (config_path, ckpt_path) = (dir.join(CONFIG), dir.join(CHECKPOINT));
    if !resume {
        if config_path.exists() || ckpt_path.exists() {
            bail!("{} already holds a run; pass --resume to continue it, or choose another --out", dir.display());
        }
        fresh.validate()?;
        crate::io::write_atomic(&config_path, serde_json::to_string_pretty(&fresh)?.as_bytes())?;
        crate::io::write_atomic(&dir.join(METRICS), b"")?;
        return Ok((fresh, None));
    }
    let text = fs::read_to_string(&config_path)
        .with_context(|| format!("nothing to resume: cannot read {}", config_path.display()))?;
    let mut cfg: TrainConfig =
        serde_json::from_str(&text).with_context(|| format!("{} is not a valid run config", config_path.display()))?;
    if let Some(e) = episodes {
        cfg.episodes = e;
    }
    cfg.validate().with_context(|| format!("the config in {} cannot run", config_path.display()))?;
    if !ckpt_path.exists() {
        bail!(
            "{} has no checkpoint yet (the run stopped before its first); start it again without --resume",
            dir.display()
        );
    }
    let ckpt = Checkpoint::load(&ckpt_path)?;
    if ckpt.fingerprint != cfg.fingerprint() {
        bail!("checkpoint {} belongs to a different config than {}", ckpt_path.display(), config_path.display());
    }
    Ok((cfg, Some(ckpt)))
}

/// Keeps the first `episodes` complete lines of the metrics log: episodes
/// logged after the checkpoint are played again.
pub(super) fn truncate_log(path: &Path, episodes: u64) -> Result<()> {
    let text = fs::read_to_string(path).unwrap_or_default();
    let kept: String = text.split_inclusive('\n').filter(|l| l.ends_with('\n')).take(episodes as usize).collect();
    crate::io::write_atomic(path, kept.as_bytes())
}

/// Deletes the temporary files of atomic writes a killed session left.
pub(super) fn remove_stale_temp_files(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.ends_with(".tmp") {
            let _ = fs::remove_file(e.path());
        }
    }
}

pub(super) fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x;
        n += 1;
    }
    (n > 0).then(|| s / n as f64)
}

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

/// Puts the actors of the policy file at `path` into a fresh learner. A
/// file with fewer actors than the run has UAVs lends them round-robin,
/// as `trainer eval` does (UAV i gets actor i mod k), so a policy trained
/// with fewer UAVs can start a run with more.
fn start_actors(cfg: &TrainConfig, learner: &mut dyn Learner, path: &Path) -> Result<()> {
    let file = crate::io::read_policy(path)?;
    let context = || format!("cannot start this run from the actors of {}", path.display());
    if file.meta.obs_scaling != cfg.env.obs_scaling {
        return Err(anyhow::anyhow!(
            "they read {:?} observations, the run makes {:?} ones",
            file.meta.obs_scaling,
            cfg.env.obs_scaling
        ))
        .with_context(context);
    }
    // The run's actors: one per UAV, or one shared.
    let (k, n) = (file.actors.len(), learner.export_actors()?.len());
    let actors = if k > 0 && k < n { (0..n).map(|i| file.actors[i % k].clone()).collect() } else { file.actors };
    learner.load_actors(&actors).with_context(context)
}

/// The policy file of `actors` after `episodes` episodes of the run.
pub(super) fn policy_file(cfg: &TrainConfig, actors: Vec<fmaac_core::nn::Actor>, episodes: u64) -> Result<PolicyFile> {
    let (arch, env) = (cfg.hyper.actor().clone(), cfg.env.clone());
    let mut file = crate::io::policy_file(cfg.algo.name(), arch, env, cfg.seed, episodes, actors)?;
    file.meta.decision_period = cfg.decision_period;
    Ok(file)
}

/// The run's bar (hidden without `opts.progress`), at `episodes` done.
pub(super) fn progress_bar(dir: &Path, cfg: &TrainConfig, opts: &RunOptions, episodes: u64) -> ProgressBar {
    let bar = match (&opts.bars, opts.progress) {
        (_, false) => ProgressBar::hidden(),
        (Some(group), true) => group.add(ProgressBar::new(cfg.episodes)),
        (None, true) => ProgressBar::new(cfg.episodes),
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix} {bar:30} {pos}/{len} episodes  {msg}  ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    if opts.bars.is_some() {
        bar.set_prefix(dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default());
    }
    bar.set_position(episodes);
    bar.reset_eta();
    bar
}

/// The log line of an episode that just ended in `env`, with the mean of
/// `stats`, the updates made while it ran.
pub(super) fn record(env: &fmaac_core::Env, episode: u64, progress: &Progress, stats: &[UpdateStats]) -> EpisodeRecord {
    let m = |f: fn(&UpdateStats) -> f64| mean(stats.iter().map(f));
    let mo = |f: fn(&UpdateStats) -> Option<f64>| mean(stats.iter().filter_map(f));
    let em = env.metrics();
    EpisodeRecord {
        episode,
        env_steps: progress.env_steps,
        mean_episode_reward: em.mean_return(),
        small: em.small_delivered,
        big: em.big_delivered,
        score: em.score() as f64,
        movement: em.movement,
        collisions: em.collisions,
        updates: progress.updates,
        critic_loss: m(|s| s.critic_loss),
        actor_loss: m(|s| s.actor_loss),
        policy_entropy: m(|s| s.policy_entropy),
        attention_entropy: mo(|s| s.attention_entropy),
        dissimilarity_nonzero: mo(|s| s.dissimilarity_nonzero),
        wall_seconds: progress.wall_seconds,
        guided: false,
        alpha: mo(|s| s.alpha),
        q_mean: mo(|s| s.q_mean),
        target_mean: mo(|s| s.target_mean),
        advantage_std: mo(|s| s.advantage_std),
        reward_mean: None,
        reward_std: None,
        clip_fraction: mo(|s| s.clip_fraction),
    }
}

/// What both training loops keep once a run is open: the metrics log, the
/// bar, the recent rewards, the checkpoint schedule and this session's
/// clock.
pub(super) struct Session<'a> {
    dir: &'a Path,
    cfg: &'a TrainConfig,
    log: fs::File,
    bar: ProgressBar,
    recent: VecDeque<f64>,
    last_checkpoint: u64,
    /// `progress.episodes / keep_checkpoints_every` at the last kept one.
    last_kept: u64,
    started: Instant,
    base_wall: f64,
    base_steps: u64,
    /// Seconds spent in rollouts so far.
    pub rollout_seconds: f64,
}

impl<'a> Session<'a> {
    /// Opens the metrics log for appending and starts the bar and the clock
    /// at `progress`.
    pub fn start(dir: &'a Path, cfg: &'a TrainConfig, opts: &RunOptions, progress: &Progress) -> Result<Self> {
        let log = fs::OpenOptions::new()
            .append(true)
            .create(true)
            .open(dir.join(METRICS))
            .with_context(|| format!("cannot open {}", dir.join(METRICS).display()))?;
        Ok(Self {
            dir,
            cfg,
            log,
            bar: progress_bar(dir, cfg, opts, progress.episodes),
            recent: VecDeque::new(),
            last_checkpoint: progress.episodes / cfg.checkpoint_every,
            last_kept: progress.episodes / cfg.keep_checkpoints_every.max(1),
            started: Instant::now(),
            base_wall: progress.wall_seconds,
            base_steps: progress.env_steps,
            rollout_seconds: 0.0,
        })
    }

    /// Brings `progress`'s wall time up to now.
    pub fn clock(&self, progress: &mut Progress) {
        progress.wall_seconds = self.base_wall + self.started.elapsed().as_secs_f64();
    }

    /// Ends a batch of episodes: appends their records (unguided ones join
    /// the recent mean), counts them, moves the bar and, when due,
    /// checkpoints `state` and rewrites the policy file with `actors`.
    pub fn end_batch(
        &mut self,
        progress: &mut Progress,
        records: &[EpisodeRecord],
        snapshot: impl FnOnce() -> Result<(crate::learner::LearnerState, Vec<fmaac_core::nn::Actor>)>,
    ) -> Result<()> {
        let mut lines = String::new();
        for rec in records {
            if !rec.guided {
                self.recent.push_back(rec.mean_episode_reward);
                if self.recent.len() > 20 {
                    self.recent.pop_front();
                }
            }
            lines.push_str(&serde_json::to_string(rec)?);
            lines.push('\n');
        }
        self.log
            .write_all(lines.as_bytes())
            .and_then(|_| self.log.flush())
            .context("cannot append to metrics.jsonl")?;
        progress.episodes += records.len() as u64;

        let rate = (progress.env_steps - self.base_steps) as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        let recent_mean = mean(self.recent.iter().copied()).unwrap_or(0.0);
        self.bar.set_position(progress.episodes);
        self.bar.set_message(format!("{rate:.0} steps/s  reward {recent_mean:.2}"));
        let cfg = self.cfg;
        let keep = cfg.keep_checkpoints_every > 0 && progress.episodes / cfg.keep_checkpoints_every > self.last_kept;
        if keep || progress.episodes / cfg.checkpoint_every > self.last_checkpoint || progress.episodes >= cfg.episodes
        {
            self.last_checkpoint = progress.episodes / cfg.checkpoint_every;
            let (learner, actors) = snapshot()?;
            let ckpt = Checkpoint { progress: progress.clone(), fingerprint: cfg.fingerprint(), learner };
            ckpt.save(&self.dir.join(CHECKPOINT))?;
            if keep {
                self.last_kept = progress.episodes / cfg.keep_checkpoints_every;
                ckpt.save(&kept_checkpoint(self.dir, progress.episodes))?;
            }
            crate::io::write_policy(&self.dir.join(POLICY), &policy_file(cfg, actors, progress.episodes)?)?;
        }
        Ok(())
    }

    /// Closes the bar; a resumed run that had already finished (`done`)
    /// and lost its policy file gets it back from `actors`.
    pub fn finish(
        self,
        progress: &Progress,
        done: bool,
        actors: impl FnOnce() -> Result<Vec<fmaac_core::nn::Actor>>,
    ) -> Result<RunSummary> {
        self.bar.finish_and_clear();
        let policy = self.dir.join(POLICY);
        if done && !policy.exists() {
            crate::io::write_policy(&policy, &policy_file(self.cfg, actors()?, progress.episodes)?)?;
        }
        let session_steps = progress.env_steps - self.base_steps;
        Ok(RunSummary {
            episodes: progress.episodes,
            env_steps: progress.env_steps,
            updates: progress.updates,
            wall_seconds: progress.wall_seconds,
            env_steps_per_sec: session_steps as f64 / self.started.elapsed().as_secs_f64().max(1e-9),
            rollout_seconds: self.rollout_seconds,
            recent_mean_reward: mean(self.recent.iter().copied()).unwrap_or(0.0),
            policy,
        })
    }
}

/// Trains (or resumes) the run in `dir` to its episode budget.
///
/// `fresh` is the config of a new run; with `opts.resume` the folder's own
/// config is used instead, `episodes` (when given) raising or lowering its
/// budget.
///
/// Runs with denormal floats flushed to zero ([`crate::fpenv`]).
pub fn train(dir: &Path, fresh: TrainConfig, episodes: Option<u64>, opts: &RunOptions) -> Result<RunSummary> {
    crate::fpenv::with_flushed_denormals(|| run(dir, fresh, episodes, opts))
}

fn run(dir: &Path, fresh: TrainConfig, episodes: Option<u64>, opts: &RunOptions) -> Result<RunSummary> {
    fs::create_dir_all(dir).with_context(|| format!("cannot create run folder {}", dir.display()))?;
    let (cfg, ckpt) = open(dir, fresh, opts.resume, episodes)?;
    remove_stale_temp_files(dir);
    if cfg.algo.is_on_policy() {
        return super::on_policy::run(dir, cfg, ckpt, opts);
    }
    let n = cfg.env.num_agents;
    let layout = ObsLayout::new(cfg.env.resolved_radar_slots());
    let mut learner = new_learner(&cfg, &opts.device)?;
    let mut progress = Progress::default();
    if let Some(c) = &ckpt {
        learner.restore(&c.learner).context("the checkpoint does not fit this run's networks")?;
        progress = c.progress.clone();
        truncate_log(&dir.join(METRICS), progress.episodes)?;
    } else if let Some(path) = &cfg.init_actors {
        start_actors(&cfg, learner.as_mut(), path)?;
    }
    let mut buffer = ReplayBuffer::new(n, layout.len(), cfg.buffer);
    let mut rollouts = Rollouts::new(&cfg.rollout_env(), cfg.envs, learner.export_actors()?, cfg.protocol())?;
    let mut session = Session::start(dir, &cfg, opts, &progress)?;
    let mut batch = Batch::default();
    while progress.episodes < cfg.episodes {
        let k = (cfg.envs as u64).min(cfg.episodes - progress.episodes) as usize;
        if rollouts.len() != k {
            rollouts = Rollouts::new(&cfg.rollout_env(), k, learner.export_actors()?, cfg.protocol())?;
        }
        rollouts.reset(cfg.seed, progress.episodes, cfg.guided_envs(progress.episodes));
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
                    learner.hold_actors(progress.updates < cfg.actor_warmup);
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
            .map(|(j, (env, guided))| EpisodeRecord {
                guided,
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
