//! # fmaac-trainer
//!
//! The library behind the `trainer` binary: training runs ([`train`]),
//! the MAAC / F-MAAC update ([`maac`]) and its burn networks ([`nets`]),
//! evaluation, benchmarks and policy I/O. Library code never picks a
//! device; it takes a `&Device`, and only `main` chooses.

pub mod bench;
pub mod compare;
pub mod ddpg;
pub mod diagnose;
pub mod env_args;
pub mod eval;
pub mod experiment;
pub mod fpenv;
pub mod init;
pub mod io;
pub mod learner;
pub mod maac;
pub mod nets;
pub mod plot;
pub mod ppo;
pub mod profile;
pub mod replay;
pub mod roofline;
pub mod stats;
pub mod summarize;
pub mod train;
