//! `trainer train`: a run folder, rollouts, updates, logs, checkpoints.
//!
//! A run folder holds:
//! - `config.json`: the resolved [`TrainConfig`], read back by `--resume`,
//!   and `config.toml`, the same as a config file (`--config`);
//! - `metrics.jsonl`: one [`EpisodeRecord`] per finished episode;
//! - `checkpoint.safetensors`: the latest [`checkpoint::Checkpoint`];
//! - `policy.safetensors`: the actors as a policy file, rewritten with
//!   every checkpoint so a run can be watched (`trainer eval`, the
//!   playground) while it trains.

pub mod checkpoint;
pub mod config;
pub mod config_file;
pub mod export;
mod folder;
pub mod many;
mod off_policy;
mod on_policy;
pub mod rollout;
pub mod select;

pub use config::{Algo, Hyper, TrainConfig};
pub use folder::{EpisodeRecord, RunOptions, RunSummary, kept_checkpoint, kept_checkpoints};
pub use off_policy::new_learner;
pub use on_policy::new_ppo;

use std::fs;
use std::path::Path;

use anyhow::{Context, Result};

/// Trains (or resumes) the run in `dir` to its episode budget.
///
/// `fresh` is the config of a new run; with `opts.resume` the folder's own
/// config is used instead, `episodes` (when given) raising or lowering its
/// budget.
///
/// Runs with denormal floats flushed to zero ([`crate::fpenv`]).
pub fn train(dir: &Path, fresh: TrainConfig, episodes: Option<u64>, opts: &RunOptions) -> Result<RunSummary> {
    crate::fpenv::with_flushed_denormals(|| {
        fs::create_dir_all(dir).with_context(|| format!("cannot create run folder {}", dir.display()))?;
        let (cfg, ckpt) = folder::open(dir, fresh, opts.resume, episodes)?;
        folder::remove_stale_temp_files(dir);
        if cfg.algo.is_on_policy() {
            on_policy::run(dir, cfg, ckpt, opts)
        } else {
            off_policy::run(dir, cfg, ckpt, opts)
        }
    })
}
