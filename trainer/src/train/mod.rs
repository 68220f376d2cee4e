//! `trainer train`: a run folder ([`fmaac_learn::folder`], which
//! `fmaac.train` in Python writes too) with a progress bar, several runs
//! at once, the checkpoint choice and exports.

pub use fmaac_learn::config_file;
pub mod export;
pub mod many;
mod progress;
pub mod select;

pub use fmaac_learn::folder::{RunSummary, holds_run, kept_checkpoint, kept_checkpoints, run_config};
pub use fmaac_learn::run::{new_learner, new_ppo};
pub use fmaac_learn::{Algo, EpisodeRecord, Hyper, TrainConfig};
pub use progress::RunOptions;

use std::path::Path;

use anyhow::Result;

/// Trains (or resumes) the run in `dir` to its episode budget, with a bar
/// when `opts.progress` ([`fmaac_learn::folder::train`]).
///
/// `fresh` is the config of a new run; with `opts.resume` the folder's own
/// config is used instead, `episodes` (when given) raising or lowering its
/// budget.
pub fn train(dir: &Path, fresh: TrainConfig, episodes: Option<u64>, opts: &RunOptions) -> Result<RunSummary> {
    let mut bar = progress::Bar::new(dir, opts);
    fmaac_learn::folder::train(dir, fresh, episodes, opts.resume, &opts.device, &mut bar)
}
