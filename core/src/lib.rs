//! # fmaac-core
//!
//! The UAV logistics delivery (LDS) environment of *"Multiagent
//! Reinforcement Learning Based on Fusion-Multiactor-Attention-Critic for
//! Multiple-UAV Navigation Control"*, rebuilt natively from the rules of the
//! original Unity scene, plus its observation layout and metrics.
//!
//! `no_std` + `alloc`, deterministic (libm math, a seeded Xoshiro256++), and
//! identical natively and in wasm32: an episode is a pure function of
//! (config, seed, actions).
//!
//! ## The scene
//! A `map_size` x `map_size` grid of 1 m cells with random buildings, a
//! small-cargo hub and a big-cargo hub. Small cargo is carried by one UAV;
//! big cargo needs two. Each UAV has 7 discrete actions and observes a
//! ray-cast sensor, an INS and a RADAR (see [`ObsLayout`]).
//!
//! ## Deviations from the original
//! Each is documented where it is implemented:
//! - hubs always on distinct cells ([`layout`]);
//! - UAV spawn points redrawn while they overlap, and if bounded redraws
//!   fail, taken from a 0.85 m lattice in the spawn box, then stacked above
//!   it ([`layout`]);
//! - an optional arena bound, off by default ([`EnvConfig::arena_margin`]);
//! - optionally, a big cube's two holders are paid for the cube's approach
//!   to its destination, not their own; off by default
//!   ([`EnvConfig::pair_drives_cube`]);
//! - the driving reward pays for this step's motion and restarts when the
//!   target changes ([`driving`]);
//! - RADAR lists other UAVs nearest first, and compares each cargo kind's
//!   distance with its own range ([`sensors`]);
//! - geometry is closed-form rather than a physics engine ([`geometry`]):
//!   the hanging cargo is not a physical body, and overlaps are resolved in
//!   one pass per step ([`collision`]);
//! - waiting cargo is not a physical body either: a UAV that cannot take
//!   it (it already holds cargo) flies through the cube, uncharged
//!   ([`cargo`]);
//! - one new cube of each kind waits at a time, but a pair that separates
//!   sends its big cube back to the hub even if the next one already waits
//!   there: then two big cubes wait side by side until one is taken
//!   ([`cargo`]).
//!
//! # Example
//! ```
//! use fmaac_core::{Action, Env, EnvConfig};
//! let mut env = Env::new(EnvConfig { num_agents: 2, ..EnvConfig::default() }).unwrap();
//! env.reset(7);
//! while !env.is_done() {
//!     env.step(&[Action::Forward, Action::Left]).unwrap();
//! }
//! assert_eq!(env.metrics().steps, 1000);
//! ```

#![no_std]
#![forbid(unsafe_code)]

extern crate alloc;

pub mod action;
pub mod cargo;
pub mod collision;
pub mod config;
pub mod driving;
pub mod env;
pub mod event;
pub mod geometry;
pub mod layout;
pub mod math;
pub mod metrics;
pub mod motion;
pub mod nn;
pub mod params;
pub mod policy;
pub mod policy_file;
pub mod rng;
pub mod sensors;
pub mod world;

pub use action::Action;
pub use collision::Obstacle;
pub use config::{ConfigError, EnvConfig, ObsScaling};
pub use env::snapshot::SnapshotError;
pub use env::{Env, StepError, StepResult};
pub use event::Event;
pub use metrics::{EpisodeMetrics, EpisodeResult};
pub use policy::{ActError, ActMode, ConstantPolicy, HeuristicPolicy, NeuralPolicy, PlayError, Policy, RandomPolicy};
pub use policy_file::{PolicyError, PolicyFile, PolicyMeta};
pub use rng::EnvRng;
pub use sensors::ObsLayout;
pub use world::{Cargo, CargoId, CargoKind, Carrier, Cell, World};
