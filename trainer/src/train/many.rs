//! Several runs (seeds, learners) from one command, in sequence or a few at
//! a time, each in its own folder.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Result, bail};
use burn::tensor::Device;

use super::train;
use super::{RunOptions, RunSummary};
use fmaac_learn::TrainConfig;

/// Whether a job starts its folder or continues it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// A new run; a folder that holds one is an error.
    Fresh,
    /// Continue the folder's run (`--resume`).
    Resume,
    /// Continue the folder's run if it holds one of the same config, else
    /// start it: what makes an experiment command resumable by re-running.
    Auto,
}

/// One run of a set.
#[derive(Clone, Debug)]
pub struct Job {
    /// Its folder.
    pub dir: PathBuf,
    /// Its config (on resume only the episode budget is taken from it).
    pub config: TrainConfig,
    /// Fresh, resumed or either.
    pub start: Start,
}

/// Whether `dir` should be resumed for `cfg`: it holds that run's config
/// and a checkpoint. A folder with the config but no checkpoint yet (a run
/// stopped before its first) starts again; one with another config is an
/// error.
fn auto_resume(dir: &Path, cfg: &TrainConfig) -> Result<bool> {
    if !super::holds_run(dir) {
        return Ok(false);
    }
    let theirs = super::run_config(dir)?;
    let config = dir.join("config.json");
    if theirs.fingerprint() != cfg.fingerprint() {
        bail!("{} holds a run with another config; choose another --out", dir.display());
    }
    if dir.join("checkpoint.safetensors").exists() {
        return Ok(true);
    }
    // Nothing was checkpointed: every logged episode would be played again.
    std::fs::remove_file(&config)?;
    let _ = std::fs::remove_file(dir.join("metrics.jsonl"));
    Ok(false)
}

fn run_job(job: &Job, progress: bool, device: &Device, bars: Option<indicatif::MultiProgress>) -> Result<RunSummary> {
    let resume = match job.start {
        Start::Fresh => false,
        Start::Resume => true,
        Start::Auto => auto_resume(&job.dir, &job.config)?,
    };
    let opts = RunOptions { bars, ..RunOptions::new(resume, progress, device.clone()) };
    let episodes = resume.then_some(job.config.episodes);
    train(&job.dir, job.config.clone(), episodes, &opts).map_err(|e| e.context(format!("run {}", job.dir.display())))
}

/// Trains every job, `parallel` at a time (1: in order). All jobs run even
/// when one fails; the errors are reported together.
pub fn train_all(jobs: &[Job], parallel: usize, progress: bool, device: &Device) -> Result<Vec<RunSummary>> {
    let parallel = parallel.clamp(1, jobs.len().max(1));
    let bars = (parallel > 1 && progress).then(indicatif::MultiProgress::new);
    let results: Vec<Mutex<Option<Result<RunSummary>>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..parallel {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    let Some(job) = jobs.get(k) else { break };
                    let r = run_job(job, progress, device, bars.clone());
                    if let Ok(mut slot) = results[k].lock() {
                        *slot = Some(r);
                    }
                }
            });
        }
    });
    let mut done = Vec::new();
    let mut errors = Vec::new();
    for slot in results {
        match slot.into_inner().ok().flatten() {
            Some(Ok(s)) => done.push(s),
            Some(Err(e)) => errors.push(format!("{e:#}")),
            None => errors.push("a run did not report (its thread panicked)".into()),
        }
    }
    if !errors.is_empty() {
        bail!("{} of {} runs failed:\n{}", errors.len(), jobs.len(), errors.join("\n"));
    }
    Ok(done)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::Algo;

    #[test]
    fn auto_resume_continues_only_the_same_run() {
        let dir = std::env::temp_dir().join(format!("fmaac-many-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).unwrap();
        let cfg = TrainConfig::paper(Algo::Maac);
        assert!(!auto_resume(&dir, &cfg).unwrap(), "an empty folder starts");
        std::fs::write(dir.join("config.json"), serde_json::to_string(&cfg).unwrap()).unwrap();
        assert!(!auto_resume(&dir, &cfg).unwrap(), "no checkpoint yet: starts again");
        assert!(!dir.join("config.json").exists());
        std::fs::write(dir.join("config.json"), serde_json::to_string(&cfg).unwrap()).unwrap();
        std::fs::write(dir.join("checkpoint.safetensors"), b"x").unwrap();
        let more = TrainConfig { episodes: 99, ..cfg.clone() };
        assert!(auto_resume(&dir, &more).unwrap(), "a bigger budget continues the run");
        let other = TrainConfig { seed: 2, ..cfg };
        assert!(auto_resume(&dir, &other).unwrap_err().to_string().contains("another config"));
        std::fs::remove_dir_all(dir).ok();
    }
}
