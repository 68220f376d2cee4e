//! Where a training run's time goes (`trainer bench train --profile`).
//!
//! The training loop and the MAAC update wrap their phases in [`time`].
//! While profiling is off (always, outside the benchmark) that is one
//! relaxed atomic load per phase; while it is on, each phase adds its
//! elapsed time and a call to process-wide counters, read back by
//! [`report`]. Phases that run beside each other (the halves of the
//! update's `rayon::join`s, the environments' slots of a rollout) are
//! each timed on their own thread, so they are listed under the phase
//! that holds them and their times can add up to more than its wall time.
//!
//! The counters belong to the process: profile one run at a time.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use web_time::Instant;

use serde::Serialize;

/// A timed phase of a training run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Choosing actions and stepping every environment (wall time).
    Rollout,
    /// The actors' forward passes inside the rollouts (per slot).
    ActorInference,
    /// The environments' physics and sensors inside the rollouts (per slot).
    EnvStep,
    /// Drawing a minibatch from the replay buffer (rewards normalised).
    ReplaySample,
    /// One learner update (wall time).
    Update,
    /// The critic's targets `y_i`: target actors and target critic.
    Targets,
    /// The critic's forward pass on the graph.
    CriticForward,
    /// The critic's loss, its backward pass and gradients.
    CriticBackward,
    /// Scaling, clipping and the critic's Adam step.
    CriticOptimiser,
    /// The actors' forward pass on the graph and the re-sampled actions.
    ActorForward,
    /// The updated critic's Q of the re-sampled actions and the advantage.
    Baseline,
    /// The actors' loss, backward pass and gradients.
    ActorBackward,
    /// Clipping and the actors' Adam step (and the temperature's).
    ActorOptimiser,
    /// Soft updates of the target networks.
    TargetUpdate,
    /// Copying the actors out of burn for the rollouts.
    ExportActors,
    /// Writing checkpoints, kept files and the metrics log.
    Checkpoint,
}

impl Phase {
    /// Every phase, in report order.
    pub const ALL: [Phase; 16] = [
        Phase::Rollout,
        Phase::ActorInference,
        Phase::EnvStep,
        Phase::ReplaySample,
        Phase::Update,
        Phase::Targets,
        Phase::CriticForward,
        Phase::CriticBackward,
        Phase::CriticOptimiser,
        Phase::ActorForward,
        Phase::Baseline,
        Phase::ActorBackward,
        Phase::ActorOptimiser,
        Phase::TargetUpdate,
        Phase::ExportActors,
        Phase::Checkpoint,
    ];

    /// The name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Rollout => "rollout",
            Phase::ActorInference => "actor inference",
            Phase::EnvStep => "env step",
            Phase::ReplaySample => "replay sampling",
            Phase::Update => "update",
            Phase::Targets => "targets (target actors, target critic)",
            Phase::CriticForward => "critic forward",
            Phase::CriticBackward => "critic loss and backward",
            Phase::CriticOptimiser => "critic clip and Adam",
            Phase::ActorForward => "actor forward and resampling",
            Phase::Baseline => "baseline (critic forward, advantage)",
            Phase::ActorBackward => "actor loss and backward",
            Phase::ActorOptimiser => "actor clip and Adam",
            Phase::TargetUpdate => "target updates",
            Phase::ExportActors => "export actors",
            Phase::Checkpoint => "checkpoints and log",
        }
    }

    /// The phase this one runs inside, if any.
    pub fn parent(self) -> Option<Phase> {
        match self {
            Phase::ActorInference | Phase::EnvStep => Some(Phase::Rollout),
            Phase::Targets
            | Phase::CriticForward
            | Phase::CriticBackward
            | Phase::CriticOptimiser
            | Phase::ActorForward
            | Phase::Baseline
            | Phase::ActorBackward
            | Phase::ActorOptimiser
            | Phase::TargetUpdate => Some(Phase::Update),
            _ => None,
        }
    }

    fn index(self) -> usize {
        Phase::ALL.iter().position(|&p| p == self).unwrap_or(0)
    }
}

const PHASES: usize = Phase::ALL.len();
static ON: AtomicBool = AtomicBool::new(false);
static NANOS: [AtomicU64; PHASES] = [const { AtomicU64::new(0) }; PHASES];
static CALLS: [AtomicU64; PHASES] = [const { AtomicU64::new(0) }; PHASES];
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static ALLOCATED_BYTES: AtomicU64 = AtomicU64::new(0);

/// Runs `f`, adding its time to `phase` while profiling is on.
#[inline]
pub fn time<T>(phase: Phase, f: impl FnOnce() -> T) -> T {
    let _span = Span::new(phase);
    f()
}

/// Adds the time from its making to its drop to a phase, as [`time`] does
/// for a closure: for phases that end where a closure would not.
pub struct Span {
    phase: Phase,
    start: Option<Instant>,
}

impl Span {
    /// Starts timing `phase` (reads no clock while profiling is off).
    #[inline]
    pub fn new(phase: Phase) -> Self {
        Self { phase, start: ON.load(Relaxed).then(Instant::now) }
    }
}

impl Drop for Span {
    #[inline]
    fn drop(&mut self) {
        if let Some(start) = self.start {
            let i = self.phase.index();
            NANOS[i].fetch_add(start.elapsed().as_nanos() as u64, Relaxed);
            CALLS[i].fetch_add(1, Relaxed);
        }
    }
}

/// Counts one heap allocation of `bytes` while profiling is on (the
/// trainer binary's global allocator calls it).
#[inline]
pub fn note_allocation(bytes: usize) {
    if ON.load(Relaxed) {
        ALLOCATIONS.fetch_add(1, Relaxed);
        ALLOCATED_BYTES.fetch_add(bytes as u64, Relaxed);
    }
}

/// Zeroes the counters and turns profiling on (or off).
pub fn start(on: bool) {
    for (n, c) in NANOS.iter().zip(&CALLS) {
        n.store(0, Relaxed);
        c.store(0, Relaxed);
    }
    ALLOCATIONS.store(0, Relaxed);
    ALLOCATED_BYTES.store(0, Relaxed);
    ON.store(on, Relaxed);
}

/// One phase's line of a [`Profile`].
#[derive(Clone, Debug, Serialize)]
pub struct PhaseTime {
    /// The phase's name.
    pub phase: String,
    /// The phase holding it, if any.
    pub within: Option<String>,
    /// Seconds summed over its calls (on their own threads).
    pub seconds: f64,
    /// `seconds` over the run's wall time.
    pub share_of_wall: f64,
    /// Calls.
    pub calls: u64,
}

/// A profiled run.
#[derive(Clone, Debug, Serialize)]
pub struct Profile {
    /// Wall time of the run (s).
    pub wall_seconds: f64,
    /// Every phase that was entered.
    pub phases: Vec<PhaseTime>,
    /// The wall time outside every top-level phase: the loop itself,
    /// record keeping, the progress bar (s).
    pub other_seconds: f64,
    /// Heap allocations while profiling (0 where the allocator does not
    /// report them: the library alone).
    pub allocations: u64,
    /// Bytes those allocations asked for.
    pub allocated_bytes: u64,
}

/// Turns profiling off and reads the counters of a run of `wall_seconds`.
pub fn report(wall_seconds: f64) -> Profile {
    ON.store(false, Relaxed);
    let wall = wall_seconds.max(1e-9);
    let phases: Vec<PhaseTime> = Phase::ALL
        .iter()
        .filter(|p| CALLS[p.index()].load(Relaxed) > 0)
        .map(|&p| {
            let seconds = NANOS[p.index()].load(Relaxed) as f64 * 1e-9;
            PhaseTime {
                phase: p.name().into(),
                within: p.parent().map(|q| q.name().into()),
                seconds,
                share_of_wall: seconds / wall,
                calls: CALLS[p.index()].load(Relaxed),
            }
        })
        .collect();
    let top: f64 = phases.iter().filter(|p| p.within.is_none()).map(|p| p.seconds).sum();
    Profile {
        wall_seconds,
        phases,
        other_seconds: (wall_seconds - top).max(0.0),
        allocations: ALLOCATIONS.load(Relaxed),
        allocated_bytes: ALLOCATED_BYTES.load(Relaxed),
    }
}

impl Profile {
    /// The profile as a text table, nested phases indented.
    pub fn table(&self) -> String {
        let mut s = format!("{:<44} {:>9} {:>7} {:>9}\n", "phase", "seconds", "wall %", "calls");
        for p in &self.phases {
            let indent = if p.within.is_some() { "  " } else { "" };
            s += &format!(
                "{:<44} {:>9.2} {:>6.1}% {:>9}\n",
                format!("{indent}{}", p.phase),
                p.seconds,
                100.0 * p.share_of_wall,
                p.calls
            );
        }
        s += &format!(
            "{:<44} {:>9.2} {:>6.1}%\n",
            "other (loop, records, bar)",
            self.other_seconds,
            100.0 * self.other_seconds / self.wall_seconds.max(1e-9)
        );
        if self.allocations > 0 {
            let updates = self.phases.iter().find(|p| p.phase == Phase::Update.name()).map_or(0, |p| p.calls);
            s += &format!("heap allocations: {} ({:.1} MB)", self.allocations, self.allocated_bytes as f64 / 1e6);
            if updates > 0 {
                s += &format!(
                    ", {:.0} per update ({:.2} MB)",
                    self.allocations as f64 / updates as f64,
                    self.allocated_bytes as f64 / updates as f64 / 1e6
                );
            }
            s += "\n";
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Timed phases are counted only while profiling is on, nested ones
    /// name their holder, and the time outside the top level is "other".
    /// (The one test that turns profiling on; others running beside it may
    /// add their own phases and allocations, never remove any.)
    #[test]
    fn phases_are_counted_while_on_and_only_then() {
        start(true);
        time(Phase::Update, || time(Phase::Targets, || std::thread::sleep(std::time::Duration::from_millis(20))));
        note_allocation(100);
        let p = report(0.05);
        let find = |ph: Phase| p.phases.iter().find(|r| r.phase == ph.name());
        let (update, targets) = (find(Phase::Update).unwrap(), find(Phase::Targets).unwrap());
        assert!(update.calls >= 1 && update.seconds >= 0.02 && update.within.is_none(), "{p:?}");
        assert_eq!(targets.within.as_deref(), Some(Phase::Update.name()));
        let top: f64 = p.phases.iter().filter(|r| r.within.is_none()).map(|r| r.seconds).sum();
        assert!((p.other_seconds - (0.05 - top).max(0.0)).abs() < 1e-9);
        assert!(p.allocations >= 1 && p.allocated_bytes >= 100);
        assert!(p.table().contains("  targets"), "{}", p.table());
        // Off again: nothing counts.
        let before = CALLS[Phase::Checkpoint.index()].load(Relaxed);
        time(Phase::Checkpoint, || ());
        note_allocation(1);
        assert_eq!(CALLS[Phase::Checkpoint.index()].load(Relaxed), before);
    }
}
