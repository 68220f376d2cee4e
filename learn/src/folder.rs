//! A run folder (feature `folder`): its files, the config it records, its
//! metrics log, and the session that appends to them while a [`Run`]
//! plays. `trainer train` and Python's `fmaac.train` both train through
//! [`train`], so the same config and seed give the same folder from
//! either; each shows progress its own way ([`Watch`]).
//!
//! A run folder holds:
//! - `config.json`: the resolved [`TrainConfig`], read back on resume,
//!   and `config.toml`, the same as a config file (`trainer train
//!   --config`);
//! - `metrics.jsonl`: one [`EpisodeRecord`] per finished episode;
//! - `checkpoint.safetensors`: the latest [`Checkpoint`];
//! - `policy.safetensors`: the actors as a policy file, rewritten with
//!   every checkpoint so a run can be watched (`trainer eval`, the
//!   playground) while it trains;
//! - `checkpoints/episode-NNNNNN.safetensors`: the checkpoints it keeps
//!   ([`TrainConfig::keep_checkpoints_every`]).

use std::collections::VecDeque;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use burn::tensor::Device;
use web_time::Instant;

use crate::profile::{Phase, time};
use crate::run::BatchOutcome;
use crate::stats::mean;
use crate::{Checkpoint, EpisodeRecord, Progress, Run, TrainConfig};

/// What a finished (or stopped) [`train`] reports.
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
    /// Whether the watcher stopped the run before its budget (its
    /// checkpoint was written then, so `resume` continues it).
    pub stopped: bool,
}

/// Where a session stands after a batch, for whoever watches the run.
#[derive(Clone, Copy, Debug)]
pub struct BatchView<'a> {
    /// The run's counters.
    pub progress: &'a Progress,
    /// The episode budget.
    pub episodes: u64,
    /// The batch's episodes, as `metrics.jsonl` got them.
    pub records: &'a [EpisodeRecord],
    /// Environment steps per second in this session.
    pub env_steps_per_sec: f64,
    /// Mean episode reward of the last (up to) 20 episodes.
    pub recent_mean_reward: f64,
}

/// Whether the run goes on after a batch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Play the next batch.
    Continue,
    /// Write a checkpoint now and return (a resumable stop: Ctrl-C).
    Stop,
}

/// Whoever drives [`train`] sees its progress through this: the trainer
/// draws a bar, Python calls back or draws tqdm's.
pub trait Watch {
    /// The session starts with `done` of `total` episodes played.
    fn start(&mut self, _done: u64, _total: u64) {}
    /// A batch has been logged (and checkpointed, when due).
    fn batch(&mut self, view: &BatchView<'_>) -> Flow;
    /// The session ends (finished or stopped).
    fn finish(&mut self) {}
}

/// Watches nothing and never stops.
pub struct Unwatched;

impl Watch for Unwatched {
    fn batch(&mut self, _: &BatchView<'_>) -> Flow {
        Flow::Continue
    }
}

/// Trains (or resumes) the run in `dir` to its episode budget, or until
/// `watch` stops it.
///
/// `fresh` is the config of a new run; with `resume` the folder's own
/// config is used instead, `episodes` (when given) raising or lowering its
/// budget.
///
/// Runs with denormal floats flushed to zero ([`crate::fpenv`]).
pub fn train(
    dir: &Path,
    fresh: TrainConfig,
    episodes: Option<u64>,
    resume: bool,
    device: &Device,
    watch: &mut (dyn Watch + Send),
) -> Result<RunSummary> {
    crate::fpenv::with_flushed_denormals(|| {
        fs::create_dir_all(dir).with_context(|| format!("cannot create run folder {}", dir.display()))?;
        let (cfg, ckpt) = open(dir, fresh, resume, episodes)?;
        remove_stale_temp_files(dir);
        let mut run = Run::new(cfg.clone(), ckpt.as_ref(), device)?;
        if ckpt.is_some() {
            // Episodes logged after the checkpoint are played again.
            truncate_log(&dir.join(METRICS), run.progress().episodes)?;
        }
        let mut session = Session::start(dir, &cfg, run.progress())?;
        watch.start(run.progress().episodes, cfg.episodes);
        let mut stopped = false;
        while !run.is_finished() {
            let batch = run.play_batch()?;
            let after = time(Phase::Checkpoint, || session.end_batch(&run, &batch))?;
            if watch.batch(&after.of(&run, &batch)) == Flow::Stop && !run.is_finished() {
                time(Phase::Checkpoint, || session.checkpoint(&run, false))?;
                stopped = true;
                break;
            }
        }
        watch.finish();
        let done = ckpt.as_ref().is_some_and(|c| c.progress.episodes >= cfg.episodes);
        session.finish(&run, done, stopped)
    })
}

/// The resolved config, read back on resume.
pub const CONFIG: &str = "config.json";
/// The run's config as a config file, for `trainer train --config`.
pub const CONFIG_TOML: &str = "config.toml";
/// One episode record per line.
pub const METRICS: &str = "metrics.jsonl";
/// The latest checkpoint.
pub const CHECKPOINT: &str = "checkpoint.safetensors";
/// The actors as a policy file.
pub const POLICY: &str = "policy.safetensors";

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
fn open(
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
        crate::io::write_atomic(&dir.join(CONFIG_TOML), crate::config_file::to_toml(&fresh)?.as_bytes())?;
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
fn truncate_log(path: &Path, episodes: u64) -> Result<()> {
    let text = fs::read_to_string(path).unwrap_or_default();
    let kept: String = text.split_inclusive('\n').filter(|l| l.ends_with('\n')).take(episodes as usize).collect();
    crate::io::write_atomic(path, kept.as_bytes())
}

/// Deletes the temporary files of atomic writes a killed session left.
fn remove_stale_temp_files(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.ends_with(".tmp") {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// What a session keeps once a run is open: the metrics log, the recent
/// rewards, the checkpoint schedule and this session's clock.
struct Session<'a> {
    dir: &'a Path,
    cfg: &'a TrainConfig,
    log: fs::File,
    recent: VecDeque<f64>,
    last_checkpoint: u64,
    /// `progress.episodes / keep_checkpoints_every` at the last kept one.
    last_kept: u64,
    started: Instant,
    base_steps: u64,
    /// Seconds spent in rollouts so far.
    rollout_seconds: f64,
}

/// The session's figures after a batch, for [`BatchView`].
struct AfterBatch {
    env_steps_per_sec: f64,
    recent_mean_reward: f64,
}

impl AfterBatch {
    fn of<'a>(&self, run: &'a Run, batch: &'a BatchOutcome) -> BatchView<'a> {
        BatchView {
            progress: run.progress(),
            episodes: run.config().episodes,
            records: &batch.records,
            env_steps_per_sec: self.env_steps_per_sec,
            recent_mean_reward: self.recent_mean_reward,
        }
    }
}

impl<'a> Session<'a> {
    /// Opens the metrics log for appending and starts the clock at
    /// `progress`.
    fn start(dir: &'a Path, cfg: &'a TrainConfig, progress: &Progress) -> Result<Self> {
        let log = fs::OpenOptions::new()
            .append(true)
            .create(true)
            .open(dir.join(METRICS))
            .with_context(|| format!("cannot open {}", dir.join(METRICS).display()))?;
        Ok(Self {
            dir,
            cfg,
            log,
            recent: VecDeque::new(),
            last_checkpoint: progress.episodes / cfg.checkpoint_every,
            last_kept: progress.episodes / cfg.keep_checkpoints_every.max(1),
            started: Instant::now(),
            base_steps: progress.env_steps,
            rollout_seconds: 0.0,
        })
    }

    /// Ends a batch of episodes `run` just played: appends their records
    /// (which join the recent mean) and, when due, writes the run's
    /// checkpoint and rewrites its policy file.
    fn end_batch(&mut self, run: &Run, batch: &BatchOutcome) -> Result<AfterBatch> {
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

        let cfg = self.cfg;
        let keep = cfg.keep_checkpoints_every > 0 && progress.episodes / cfg.keep_checkpoints_every > self.last_kept;
        if keep || progress.episodes / cfg.checkpoint_every > self.last_checkpoint || progress.episodes >= cfg.episodes
        {
            self.checkpoint(run, keep)?;
        }
        let rate = (progress.env_steps - self.base_steps) as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        Ok(AfterBatch { env_steps_per_sec: rate, recent_mean_reward: mean(self.recent.iter().copied()).unwrap_or(0.0) })
    }

    /// Writes the run's checkpoint (and keeps a copy when `keep`) and
    /// rewrites its policy file.
    fn checkpoint(&mut self, run: &Run, keep: bool) -> Result<()> {
        let (cfg, progress) = (self.cfg, run.progress());
        self.last_checkpoint = progress.episodes / cfg.checkpoint_every;
        let ckpt = run.checkpoint()?;
        crate::io::write_checkpoint(&self.dir.join(CHECKPOINT), &ckpt)?;
        if keep {
            self.last_kept = progress.episodes / cfg.keep_checkpoints_every;
            crate::io::write_checkpoint(&kept_checkpoint(self.dir, progress.episodes), &ckpt)?;
        }
        crate::io::write_policy(&self.dir.join(POLICY), &run.policy_file()?)
    }

    /// The session's summary; a resumed run that had already finished
    /// (`done`) and lost its policy file gets it back.
    fn finish(self, run: &Run, done: bool, stopped: bool) -> Result<RunSummary> {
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
            stopped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Algo;

    /// Stops after `after` batches, counting what it saw.
    struct StopAfter {
        after: usize,
        seen: Vec<u64>,
        started: Option<(u64, u64)>,
    }

    impl Watch for StopAfter {
        fn start(&mut self, done: u64, total: u64) {
            self.started = Some((done, total));
        }
        fn batch(&mut self, v: &BatchView<'_>) -> Flow {
            self.seen.extend(v.records.iter().map(|r| r.episode));
            if self.seen.len() >= self.after { Flow::Stop } else { Flow::Continue }
        }
    }

    fn logged(dir: &Path) -> Vec<u64> {
        let text = fs::read_to_string(dir.join(METRICS)).unwrap_or_default();
        text.lines().filter_map(|l| serde_json::from_str::<EpisodeRecord>(l).ok()).map(|r| r.episode).collect()
    }

    /// A watcher's stop leaves a checkpoint of the episodes played (even
    /// between the config's checkpoints), and resuming plays the rest.
    #[test]
    fn a_stopped_run_checkpoints_and_resumes_to_its_budget() {
        let dir = std::env::temp_dir().join(format!("fmaac-folder-stop-{}", std::process::id()));
        fs::remove_dir_all(&dir).ok();
        let device = Device::flex();
        let cfg = TrainConfig { checkpoint_every: 100, ..TrainConfig::tiny(Algo::Mappo, 5) };
        let mut stop = StopAfter { after: 1, seen: Vec::new(), started: None };
        let first = train(&dir, cfg.clone(), None, false, &device, &mut stop).unwrap();
        assert!(first.stopped);
        assert_eq!((first.episodes, stop.started), (2, Some((0, 5))));
        assert_eq!(crate::io::read_checkpoint(&dir.join(CHECKPOINT)).unwrap().progress.episodes, 2);
        assert!(dir.join(POLICY).exists());
        assert!(train(&dir, cfg.clone(), None, false, &device, &mut Unwatched).is_err(), "the folder holds a run");

        let mut rest = StopAfter { after: usize::MAX, seen: Vec::new(), started: None };
        let second = train(&dir, cfg, None, true, &device, &mut rest).unwrap();
        assert!(!second.stopped);
        assert_eq!((second.episodes, rest.started, rest.seen), (5, Some((2, 5)), vec![3, 4, 5]));
        assert_eq!(logged(&dir), [1, 2, 3, 4, 5]);
        fs::remove_dir_all(&dir).ok();
    }
}
