//! An environment's whole state as bytes, so that a copy made elsewhere
//! (Python's `pickle`, a worker process, a saved mid-episode state)
//! continues bit for bit: the same observations, rewards and events from
//! the same actions.
//!
//! The format: the 8 bytes `fmaacenv`, the format version as a
//! little-endian `u32`, then the JSON of the state: the config, the world,
//! the random generator, the episode's seed, the contacts and driving
//! targets it remembers, its metrics, and the last step's observations,
//! rewards and events. JSON because this `no_std` crate already reads it
//! and `serde_json` writes every `f32` so that it reads back exactly; a
//! 5-UAV scene is a few kilobytes. Buffers that every step rewrites before
//! reading (the sensors' scratch, the positions before a move) are not
//! kept.
//!
//! Reading checks the magic, the version, the config and that the parts fit
//! each other (one UAV, reward and driving target per agent, indices in
//! range, finite positions), so that damaged or foreign bytes are a
//! [`SnapshotError`], never a panic later.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use serde::{Deserialize, Serialize};

use super::Env;
use crate::collision::{ContactTracker, Obstacle};
use crate::config::{ConfigError, EnvConfig};
use crate::driving::{DrivingReward, Rule};
use crate::event::Event;
use crate::math::Real;
use crate::metrics::EpisodeMetrics;
use crate::rng::EnvRng;
use crate::world::{Carrier, World};

/// The first bytes of a snapshot.
pub const SNAPSHOT_MAGIC: &[u8; 8] = b"fmaacenv";
/// The snapshot version this crate writes and reads.
pub const SNAPSHOT_VERSION: u32 = 1;

/// Why bytes are not a snapshot this crate can restore.
#[derive(Clone, Debug, PartialEq)]
pub enum SnapshotError {
    /// The bytes do not start with [`SNAPSHOT_MAGIC`].
    NotASnapshot,
    /// Written by another version of the format.
    Version(u32),
    /// The state is not valid JSON of the expected shape.
    Damaged(String),
    /// The config inside cannot run.
    Config(ConfigError),
    /// The parts of the state contradict each other or the config.
    Inconsistent(String),
}

impl core::fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::NotASnapshot => write!(f, "not an fmaac environment snapshot (no \"fmaacenv\" header)"),
            Self::Version(v) => {
                write!(f, "an environment snapshot of format version {v}; this build reads version {SNAPSHOT_VERSION}")
            }
            Self::Damaged(e) => write!(f, "the environment snapshot is damaged: {e}"),
            Self::Config(e) => write!(f, "the environment snapshot's config cannot run: {e}"),
            Self::Inconsistent(e) => write!(f, "the environment snapshot is inconsistent: {e}"),
        }
    }
}

impl core::error::Error for SnapshotError {}

/// The state, borrowed for writing.
#[derive(Serialize)]
struct Saving<'a> {
    cfg: &'a EnvConfig,
    world: &'a World,
    rng: &'a EnvRng,
    seed: u64,
    contacts: &'a ContactTracker,
    driving: &'a DrivingReward,
    metrics: &'a EpisodeMetrics,
    observations: &'a [Real],
    rewards: &'a [Real],
    events: &'a [Event],
}

/// The state, owned for reading.
#[derive(Deserialize)]
struct Saved {
    cfg: EnvConfig,
    world: World,
    rng: EnvRng,
    seed: u64,
    contacts: ContactTracker,
    driving: DrivingReward,
    metrics: EpisodeMetrics,
    observations: Vec<Real>,
    rewards: Vec<Real>,
    events: Vec<Event>,
}

impl Env {
    /// The whole state as bytes ([module docs](self)); [`Env::from_snapshot`]
    /// reads them back.
    pub fn snapshot(&self) -> Vec<u8> {
        let state = Saving {
            cfg: &self.cfg,
            world: &self.world,
            rng: &self.rng,
            seed: self.seed,
            contacts: &self.contacts,
            driving: &self.driving,
            metrics: &self.metrics,
            observations: &self.observations,
            rewards: &self.rewards,
            events: &self.events,
        };
        let mut out = Vec::with_capacity(4096);
        out.extend_from_slice(SNAPSHOT_MAGIC);
        out.extend_from_slice(&SNAPSHOT_VERSION.to_le_bytes());
        // Plain data with string keys: serialising it cannot fail.
        out.extend_from_slice(&serde_json::to_vec(&state).unwrap_or_default());
        out
    }

    /// Restores an environment from [`Env::snapshot`]'s bytes; it continues
    /// exactly where the original was.
    pub fn from_snapshot(bytes: &[u8]) -> Result<Self, SnapshotError> {
        let rest = bytes.strip_prefix(SNAPSHOT_MAGIC).ok_or(SnapshotError::NotASnapshot)?;
        let (version, json) = rest.split_at_checked(4).ok_or(SnapshotError::Damaged("it ends in its header".into()))?;
        let version = u32::from_le_bytes([version[0], version[1], version[2], version[3]]);
        if version != SNAPSHOT_VERSION {
            return Err(SnapshotError::Version(version));
        }
        let s: Saved = serde_json::from_slice(json).map_err(|e| SnapshotError::Damaged(format!("{e}")))?;
        let mut env = Env::new(s.cfg.clone()).map_err(SnapshotError::Config)?;
        check(&s, &env)?;
        env.world = s.world;
        env.rng = s.rng;
        env.seed = s.seed;
        env.contacts = s.contacts;
        env.driving = s.driving;
        env.metrics = s.metrics;
        env.observations = s.observations;
        env.rewards = s.rewards;
        env.events = s.events;
        Ok(env)
    }
}

/// The checks of [`Env::from_snapshot`] against a fresh env of the same
/// config.
fn check(s: &Saved, fresh: &Env) -> Result<(), SnapshotError> {
    let bad = |what: String| Err(SnapshotError::Inconsistent(what));
    let n = s.cfg.num_agents;
    let w = &s.world;
    if w.map_size != s.cfg.map_size {
        return bad(format!("a {0} x {0} world for a map_size of {1}", w.map_size, s.cfg.map_size));
    }
    let lens = [
        ("UAVs", w.uavs.len(), n),
        ("rewards", s.rewards.len(), n),
        ("observation floats", s.observations.len(), fresh.observations.len()),
        ("driving targets", s.driving.previous_len(), n),
        ("per-UAV returns", s.metrics.returns.len(), n),
        ("per-UAV pick-ups", s.metrics.pickups.len(), n),
        ("per-UAV drops", s.metrics.drops.len(), n),
    ];
    for (what, got, want) in lens {
        if got != want {
            return bad(format!("{got} {what} for {want}"));
        }
    }
    if s.driving.rule() != Rule::for_config(&s.cfg) {
        return bad("the driving rule is not the config's".into());
    }
    if s.metrics.steps > s.cfg.episode_len {
        return bad(format!("step {} of a {}-step episode", s.metrics.steps, s.cfg.episode_len));
    }
    let finite = |v: crate::math::Vec3| v.is_finite();
    if !w.uavs.iter().all(|u| finite(u.position) && finite(u.velocity)) || !w.cargo.iter().all(|c| finite(c.position)) {
        return bad("a position or velocity is not a finite number".into());
    }
    let uav_ok = |u: usize| u < n;
    for c in &w.cargo {
        let ok = match c.carrier {
            Carrier::Waiting => true,
            Carrier::One(a) => uav_ok(a),
            Carrier::Pair(a, b) => uav_ok(a) && uav_ok(b) && a != b,
        };
        if !ok {
            return bad(format!("cargo {} is held by a UAV that does not exist", c.id.0));
        }
    }
    for &(u, o) in s.contacts.all() {
        let ok = uav_ok(u)
            && match o {
                Obstacle::Building(j) => j < w.buildings.len(),
                Obstacle::Uav(j) => uav_ok(j),
            };
        if !ok {
            return bad(format!("a contact of UAV {u} with {o:?}, which does not exist"));
        }
    }
    Ok(())
}
