//! # fmaac-learn
//!
//! The learners of fmaac as a library: F-MAAC and MAAC ([`maac`]), MADDPG
//! and DDPG ([`ddpg`]), MAPPO and IPPO ([`ppo`]), their burn networks
//! ([`nets`]), the replay buffer ([`replay`]), the rollouts that feed them
//! ([`rollout`]), checkpoints ([`checkpoint`]), configs ([`config`],
//! [`config_file`]), a training run one batch of episodes at a time
//! ([`run`]) and, with the `folder` feature, the run folder that keeps a
//! run's files ([`folder`], [`io`]).
//!
//! It knows no command line, progress bar, plot or allocator, and needs
//! no file system without `folder`, so it builds for wasm32 and links
//! into a Python extension: the playground drives [`run::Run`] and keeps
//! its files in the page; `trainer train` and Python's `fmaac.train` both
//! train through [`folder::train`], so they write the same folder for the
//! same config and seed. (The workspace's plan had run folders in the
//! trainer alone; they moved here when Python came to need them too.)
//! Code here never picks a device; it takes a `&Device`. Parallel work goes
//! through [`par`]: rayon's pool with the `rayon` feature (the default),
//! one piece after another without it, with the same results.
//!
//! A run in memory, its files kept by the caller:
//!
//! ```no_run
//! use burn::tensor::Device;
//! use fmaac_learn::{Algo, Run, TrainConfig};
//!
//! let mut cfg = TrainConfig::default_protocol(Algo::Mappo);
//! cfg.episodes = 64;
//! let mut run = Run::new(cfg, None, &Device::flex())?;
//! while !run.is_finished() {
//!     for r in run.play_batch()?.records {
//!         println!("episode {}: Score {}, {} collisions", r.episode, r.score, r.collisions);
//!     }
//!     let checkpoint: Vec<u8> = run.checkpoint()?.to_bytes()?; // Run::new(cfg, Some(..)) resumes
//! #   drop(checkpoint);
//! }
//! // The policy file `trainer eval`, the playground and `fmaac.Policy` play.
//! let policy: Vec<u8> = run.policy_file()?.to_bytes()?;
//! # drop(policy);
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod checkpoint;
pub mod config;
pub mod config_file;
pub mod ddpg;
#[cfg(feature = "folder")]
pub mod folder;
pub mod fpenv;
#[cfg(feature = "folder")]
pub mod io;
pub mod learner;
pub mod maac;
pub mod nets;
pub mod par;
pub mod policy;
pub mod ppo;
pub mod profile;
pub mod replay;
pub mod rollout;
pub mod run;
pub mod stats;

pub use checkpoint::{Checkpoint, Progress};
pub use config::{Algo, Hyper, TrainConfig};
pub use run::{EpisodeRecord, Run};
