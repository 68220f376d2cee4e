//! A run folder: its files, the config it records, its metrics log, its
//! progress bar, and the session that appends to them while a
//! [`fmaac_learn::Run`] plays.

use std::collections::VecDeque;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use fmaac_learn::run::BatchOutcome;
use fmaac_learn::stats::mean;
use fmaac_learn::{Checkpoint, Progress, Run, TrainConfig};
use indicatif::{ProgressBar, ProgressStyle};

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
/// The run's config as a config file, for `trainer train --config`.
pub(super) const CONFIG_TOML: &str = "config.toml";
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

/// Whether `dir` holds a run (its `config.json`).
pub fn holds_run(dir: &Path) -> bool {
    dir.join(CONFIG).exists()
}

/// The config of the run in `dir`, from its `config.json`; the error says
/// whether the folder is no run or its config is damaged.
pub fn run_config(dir: &Path) -> Result<TrainConfig> {
    let path = dir.join(CONFIG);
    let text = fs::read_to_string(&path)
        .with_context(|| format!("{} is not a run folder: cannot read {}", dir.display(), path.display()))?;
    TrainConfig::from_json(&text).with_context(|| format!("{} is not a valid run config", path.display()))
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
        crate::io::write_atomic(&dir.join(CONFIG_TOML), fmaac_learn::config_file::to_toml(&fresh)?.as_bytes())?;
        crate::io::write_atomic(&dir.join(METRICS), b"")?;
        return Ok((fresh, None));
    }
    let mut cfg = run_config(dir).context("nothing to resume")?;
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
    let ckpt = crate::io::read_checkpoint(&ckpt_path)?;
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
            base_steps: progress.env_steps,
            rollout_seconds: 0.0,
        })
    }

    /// Ends a batch of episodes `run` just played: appends their records
    /// (which join the recent mean), moves the bar and, when due, writes
    /// the run's checkpoint and rewrites its policy file.
    pub fn end_batch(&mut self, run: &Run, batch: &BatchOutcome) -> Result<()> {
        self.rollout_seconds += batch.rollout_seconds;
        let progress = run.progress();
        let mut lines = String::new();
        for rec in &batch.records {
            self.recent.push_back(rec.mean_episode_reward);
            if self.recent.len() > 20 {
                self.recent.pop_front();
            }
            lines.push_str(&serde_json::to_string(rec)?);
            lines.push('\n');
        }
        self.log
            .write_all(lines.as_bytes())
            .and_then(|_| self.log.flush())
            .context("cannot append to metrics.jsonl")?;

        let rate = (progress.env_steps - self.base_steps) as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        let recent_mean = mean(self.recent.iter().copied()).unwrap_or(0.0);
        self.bar.set_position(progress.episodes);
        self.bar.set_message(format!("{rate:.0} steps/s  reward {recent_mean:.2}"));
        let cfg = self.cfg;
        let keep = cfg.keep_checkpoints_every > 0 && progress.episodes / cfg.keep_checkpoints_every > self.last_kept;
        if keep || progress.episodes / cfg.checkpoint_every > self.last_checkpoint || progress.episodes >= cfg.episodes
        {
            self.last_checkpoint = progress.episodes / cfg.checkpoint_every;
            let ckpt = run.checkpoint()?;
            crate::io::write_checkpoint(&self.dir.join(CHECKPOINT), &ckpt)?;
            if keep {
                self.last_kept = progress.episodes / cfg.keep_checkpoints_every;
                crate::io::write_checkpoint(&kept_checkpoint(self.dir, progress.episodes), &ckpt)?;
            }
            crate::io::write_policy(&self.dir.join(POLICY), &run.policy_file()?)?;
        }
        Ok(())
    }

    /// Closes the bar; a resumed run that had already finished (`done`)
    /// and lost its policy file gets it back.
    pub fn finish(self, run: &Run, done: bool) -> Result<RunSummary> {
        self.bar.finish_and_clear();
        let progress = run.progress();
        let policy = self.dir.join(POLICY);
        if done && !policy.exists() {
            crate::io::write_policy(&policy, &run.policy_file()?)?;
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
