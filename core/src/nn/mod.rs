//! Inference networks in plain Rust: the decentralised actors a trained
//! policy file holds, with no dependency on the training framework.
//!
//! Weights are stored `[inputs][outputs]` (burn's layout for `Linear`), so a
//! forward pass runs down the input rows and adds each one, scaled, into the
//! outputs: contiguous, auto-vectorised, and summed in a fixed order, so the
//! same bits come out natively and in wasm32.

mod actor;
mod arch;
mod linear;

pub use actor::{Actor, ActorScratch};
pub use arch::{Activation, ActorArch, LayerShape};
pub use linear::Linear;
