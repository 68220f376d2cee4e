//! # fmaac-trainer
//!
//! The library behind the `trainer` binary: run folders over
//! [`fmaac_learn::Run`] ([`train`]), evaluation, comparisons, plots,
//! benchmarks and policy I/O. The learners themselves live in
//! `fmaac-learn`. Library code never picks a device; it takes a `&Device`,
//! and only `main` chooses.

pub mod bench;
pub mod compare;
pub mod diagnose;
pub mod env_args;
pub mod eval;
pub mod experiment;
pub use fmaac_learn::io;
pub mod plot;
pub mod report;
pub mod roofline;
pub mod summarize;
pub mod train;
