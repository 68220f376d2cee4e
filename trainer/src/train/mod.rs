//! `trainer train`: a run folder, rollouts, updates, logs, checkpoints.
//!
//! A run folder holds:
//! - `config.json`: the resolved [`TrainConfig`];
//! - `metrics.jsonl`: one [`EpisodeRecord`] per finished episode;
//! - `checkpoint.safetensors`: the latest [`checkpoint::Checkpoint`];
//! - `policy.safetensors`: the actors as a policy file, rewritten with
//!   every checkpoint so a run can be watched (`trainer eval`, the
//!   playground) while it trains.

pub mod checkpoint;
pub mod config;
pub mod export;
pub mod many;
mod on_policy;
pub mod rollout;
mod run;
pub mod select;

pub use config::{Algo, Hyper, TrainConfig};
pub use on_policy::new_ppo;
pub use run::{EpisodeRecord, RunOptions, RunSummary, kept_checkpoint, kept_checkpoints, new_learner, train};
