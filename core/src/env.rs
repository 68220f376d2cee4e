//! The environment: `reset(seed)` and `step(&actions)` over the rules.

pub mod snapshot;

use alloc::vec;
use alloc::vec::Vec;

use crate::action::Action;
use crate::cargo;
use crate::collision::{self, ContactTracker, Obstacle};
use crate::config::{ConfigError, EnvConfig};
use crate::driving::{DrivingReward, Rule};
use crate::event::Event;
use crate::layout::generate;
use crate::math::{Real, Vec3, length};
use crate::metrics::EpisodeMetrics;
use crate::motion;
use crate::params::{MOTOR_CUTOFF_SPEED, R_COLLISION};
use crate::rng::EnvRng;
use crate::sensors::{self, ObsLayout, Scale, Scratch};
use crate::world::World;

/// Why a step was refused. The environment's state is unchanged.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StepError {
    /// One action per UAV is needed.
    ActionCount {
        /// UAVs in the environment.
        expected: usize,
        /// Actions given.
        got: usize,
    },
    /// The episode has run its `episode_len` steps; call `reset`.
    EpisodeOver {
        /// The episode length.
        len: u32,
    },
}

impl core::fmt::Display for StepError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::ActionCount { expected, got } => {
                write!(f, "expected one action per UAV ({expected}), got {got}")
            }
            Self::EpisodeOver { len } => write!(f, "the episode is over after {len} steps; reset the environment"),
        }
    }
}

impl core::error::Error for StepError {}

/// What one step produced. Slices borrow the environment's buffers.
#[derive(Debug)]
pub struct StepResult<'a> {
    /// Observations after the step, UAV-major: `num_agents x layout.len()`.
    pub observations: &'a [Real],
    /// Reward of each UAV for this step.
    pub rewards: &'a [Real],
    /// Events of the step, in the order they happened.
    pub events: &'a [Event],
    /// Whether the episode has reached its length.
    pub done: bool,
}

/// The UAV logistics delivery environment.
///
/// # Example
/// ```
/// use fmaac_core::{Action, Env, EnvConfig};
/// let mut env = Env::new(EnvConfig::default()).unwrap();
/// env.reset(42);
/// let actions = [Action::Up; 5];
/// let step = env.step(&actions).unwrap();
/// assert_eq!(step.rewards.len(), 5);
/// assert_eq!(step.observations.len(), 5 * 84);
/// ```
#[derive(Clone, Debug)]
pub struct Env {
    cfg: EnvConfig,
    layout: ObsLayout,
    scale: Scale,
    arena: Option<(Real, Real)>,
    world: World,
    rng: EnvRng,
    seed: u64,
    contacts: ContactTracker,
    driving: DrivingReward,
    metrics: EpisodeMetrics,
    observations: Vec<Real>,
    rewards: Vec<Real>,
    events: Vec<Event>,
    scratch: Scratch,
    before: Vec<Vec3>,
}

impl Env {
    /// Builds the environment after validating `cfg`, at the start of the
    /// episode of seed 0.
    pub fn new(cfg: EnvConfig) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let layout = ObsLayout::new(cfg.resolved_radar_slots());
        let n = cfg.num_agents;
        let arena = cfg.arena_margin.map(|m| {
            // Cells span [centre - 0.5, centre + 0.5]; centres run from -(n/2).
            let lo = -((cfg.map_size / 2) as Real) - 0.5 - m;
            (lo, lo + cfg.map_size as Real + 2.0 * m)
        });
        let mut rng = EnvRng::new(0);
        let world = generate(&cfg, &mut rng);
        let mut env = Self {
            layout,
            scale: Scale::for_config(&cfg),
            arena,
            world,
            rng,
            seed: 0,
            contacts: ContactTracker::default(),
            driving: DrivingReward::default(),
            metrics: EpisodeMetrics::new(n),
            observations: vec![0.0; n * layout.len()],
            rewards: vec![0.0; n],
            events: Vec::new(),
            scratch: Scratch::default(),
            before: vec![Vec3::ZERO; n],
            cfg,
        };
        env.start_episode();
        Ok(env)
    }

    /// Starts a new episode whose layout and cargo draws follow from `seed`;
    /// returns the first observations.
    pub fn reset(&mut self, seed: u64) -> &[Real] {
        self.seed = seed;
        self.rng = EnvRng::new(seed);
        self.world = generate(&self.cfg, &mut self.rng);
        self.start_episode();
        &self.observations
    }

    /// Clears the episode state around a freshly generated world.
    fn start_episode(&mut self) {
        self.contacts.clear();
        self.contacts.update(&self.world.uavs, &self.world.buildings, |_, _| {});
        self.driving.reset(&self.world, Rule::for_config(&self.cfg));
        self.metrics = EpisodeMetrics::new(self.cfg.num_agents);
        self.rewards.fill(0.0);
        self.events.clear();
        self.observe();
    }

    /// Advances every UAV by one step (0.02 s) with one action each.
    pub fn step(&mut self, actions: &[Action]) -> Result<StepResult<'_>, StepError> {
        let n = self.cfg.num_agents;
        if actions.len() != n {
            return Err(StepError::ActionCount { expected: n, got: actions.len() });
        }
        if self.metrics.steps >= self.cfg.episode_len {
            return Err(StepError::EpisodeOver { len: self.cfg.episode_len });
        }
        self.rewards.fill(0.0);
        self.events.clear();
        for ((uav, &action), before) in self.world.uavs.iter_mut().zip(actions).zip(&mut self.before) {
            *before = uav.position;
            motion::advance(uav, action);
        }
        self.collide();
        cargo::step(&mut self.world, &self.cfg, &mut self.rng, &mut self.rewards, &mut self.events);
        self.driving.step(&self.world, &mut self.rewards);
        let path: f64 = self.world.uavs.iter().zip(&self.before).map(|(u, b)| length(u.position - *b) as f64).sum();
        self.metrics.record(&self.rewards, &self.events, path);
        self.observe();
        Ok(StepResult {
            observations: &self.observations,
            rewards: &self.rewards,
            events: &self.events,
            done: self.metrics.steps >= self.cfg.episode_len,
        })
    }

    /// Resolves contacts and charges the ones that begin this step.
    fn collide(&mut self) {
        let cutoff = self.cfg.motor_cutoff;
        // The impact is judged on the velocities before the push-out
        // removes them.
        let mut before = [Vec3::ZERO; crate::config::MAX_AGENTS];
        if cutoff {
            for (v, u) in before.iter_mut().zip(&self.world.uavs) {
                *v = u.velocity;
            }
        }
        collision::resolve(&mut self.world.uavs, &self.world.buildings, self.arena);
        let (uavs, rewards, events) = (&mut self.world.uavs, &mut self.rewards, &mut self.events);
        self.contacts.update(uavs, &self.world.buildings, |u, with| {
            rewards[u] += R_COLLISION;
            events.push(Event::Collision { uav: u, with });
        });
        if cutoff {
            // The original's rule: the contact's relative speed (Unity's
            // `relativeVelocity.magnitude`) above 10 m/s. A building stands
            // still, so only UAVs closing on each other reach it.
            for e in events.iter() {
                if let Event::Collision { uav, with } = *e {
                    let other = match with {
                        Obstacle::Uav(j) => before[j],
                        Obstacle::Building(_) => Vec3::ZERO,
                    };
                    if length(before[uav] - other) > MOTOR_CUTOFF_SPEED {
                        uavs[uav].motor_off = true;
                    }
                }
            }
        }
    }

    fn observe(&mut self) {
        sensors::observe_all(&self.world, &self.layout, &self.scale, &mut self.observations, &mut self.scratch);
    }

    /// The current observations, UAV-major.
    pub fn observations(&self) -> &[Real] {
        &self.observations
    }

    /// The current observation of UAV `u`, if there is one.
    pub fn observation(&self, u: usize) -> Option<&[Real]> {
        let len = self.layout.len();
        self.observations.get(u * len..(u + 1) * len)
    }

    /// Rewards of the last step.
    pub fn rewards(&self) -> &[Real] {
        &self.rewards
    }

    /// Events of the last step.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The world, read-only, for renderers and scripted policies.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The validated config.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// The observation layout.
    pub fn layout(&self) -> &ObsLayout {
        &self.layout
    }

    /// Metrics of the running episode.
    pub fn metrics(&self) -> &EpisodeMetrics {
        &self.metrics
    }

    /// Seed of the running episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.metrics.steps
    }

    /// Whether the episode has reached its length.
    pub fn is_done(&self) -> bool {
        self.metrics.steps >= self.cfg.episode_len
    }

    /// Mutable access to the world, for tests that set up a scenario.
    #[doc(hidden)]
    pub fn world_mut_for_tests(&mut self) -> &mut World {
        &mut self.world
    }

    /// Re-reads targets and observations after a test edited the world.
    #[doc(hidden)]
    pub fn refresh_for_tests(&mut self) {
        self.contacts.clear();
        self.contacts.update(&self.world.uavs, &self.world.buildings, |_, _| {});
        self.driving.reset(&self.world, Rule::for_config(&self.cfg));
        self.observe();
    }
}
