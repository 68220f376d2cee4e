//! `trainer train`: a run folder around [`fmaac_learn::Run`], which does
//! the learning; this module keeps its files, its bar and its schedule.
//!
//! A run folder holds:
//! - `config.json`: the resolved [`TrainConfig`], read back by `--resume`,
//!   and `config.toml`, the same as a config file (`--config`);
//! - `metrics.jsonl`: one [`EpisodeRecord`] per finished episode;
//! - `checkpoint.safetensors`: the latest [`fmaac_learn::Checkpoint`];
//! - `policy.safetensors`: the actors as a policy file, rewritten with
//!   every checkpoint so a run can be watched (`trainer eval`, the
//!   playground) while it trains.

pub mod config_file;
pub mod export;
mod folder;
pub mod many;
pub mod select;

pub use fmaac_learn::run::{new_learner, new_ppo};
pub use fmaac_learn::{Algo, EpisodeRecord, Hyper, TrainConfig};
pub use folder::{RunOptions, RunSummary, holds_run, kept_checkpoint, kept_checkpoints, run_config};

use std::fs;
use std::path::Path;

use anyhow::{Context, Result};
use fmaac_learn::Run;
use fmaac_learn::profile::{Phase, time};

/// Trains (or resumes) the run in `dir` to its episode budget.
///
/// `fresh` is the config of a new run; with `opts.resume` the folder's own
/// config is used instead, `episodes` (when given) raising or lowering its
/// budget.
///
/// Runs with denormal floats flushed to zero ([`fmaac_learn::fpenv`]).
pub fn train(dir: &Path, fresh: TrainConfig, episodes: Option<u64>, opts: &RunOptions) -> Result<RunSummary> {
    fmaac_learn::fpenv::with_flushed_denormals(|| {
        fs::create_dir_all(dir).with_context(|| format!("cannot create run folder {}", dir.display()))?;
        let (cfg, ckpt) = folder::open(dir, fresh, opts.resume, episodes)?;
        folder::remove_stale_temp_files(dir);
        let mut run = Run::new(cfg.clone(), ckpt.as_ref(), &opts.device)?;
        if ckpt.is_some() {
            // Episodes logged after the checkpoint are played again.
            folder::truncate_log(&dir.join(folder::METRICS), run.progress().episodes)?;
        }
        let mut session = folder::Session::start(dir, &cfg, opts, run.progress())?;
        while !run.is_finished() {
            let batch = run.play_batch()?;
            time(Phase::Checkpoint, || session.end_batch(&run, &batch))?;
        }
        let done = ckpt.as_ref().is_some_and(|c| c.progress.episodes >= cfg.episodes);
        session.finish(&run, done)
    })
}
