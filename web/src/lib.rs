//! # fmaac-web
//!
//! The playground's engine: the LDS environment and the decentralised
//! actors of `fmaac-core`, behind one [`Playground`] handle for JavaScript.
//!
//! Rust owns the state and JS owns the frame: after each `step`, JS builds
//! `Float32Array` views over wasm memory (the `memory` export that `init()`
//! returns) at the `*_ptr()` addresses, rebuilt every frame since memory
//! growth detaches old views, and copies them into three.js meshes. Nothing
//! is serialised per frame.
//!
//! Buffer layouts (f32 each):
//! - UAVs, [`UAV_STRIDE`] per UAV: x, y, z, vx, vy, vz, holding (0 nothing,
//!   1 small, 2 big), motor cut (0/1);
//! - cargo, [`CARGO_STRIDE`] per cargo: x, y, z, kind (0 small, 1 big),
//!   carrier (0 waiting, 1 one holder, 2 pair), destination x, destination z,
//!   id;
//! - buildings, [`BUILDING_STRIDE`] each: min x, y, z, max x, y, z;
//! - hubs: small x, z, big x, z, small pad side, big pad side;
//! - rays, [`RAY_STRIDE`] per UAV: 9 distances (m), then 9 kinds (0 clear,
//!   1 building, 2 UAV or cargo);
//! - probabilities, 7 per UAV, in action order.

mod buffers;
pub mod evaluate;
pub mod scenario;
#[cfg(feature = "train")]
pub mod train;

use fmaac_core::policy_file::PolicyFile;
use fmaac_core::sensors::Scale;
use fmaac_core::{ActMode, Action, Env, EnvConfig, EnvRng, HeuristicPolicy, NeuralPolicy, Policy, RandomPolicy};
use wasm_bindgen::prelude::*;

pub use buffers::{BUILDING_STRIDE, CARGO_STRIDE, RAY_STRIDE, UAV_STRIDE};

/// Which policy flies the UAVs.
enum Driver {
    Random(RandomPolicy),
    Heuristic(HeuristicPolicy),
    Neural(NeuralPolicy),
}

impl Driver {
    fn policy(&mut self) -> &mut dyn Policy {
        match self {
            Self::Random(p) => p,
            Self::Heuristic(p) => p,
            Self::Neural(p) => p,
        }
    }
}

/// The live metrics of the running episode.
#[wasm_bindgen]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stats {
    /// Small cargo delivered.
    pub small: u32,
    /// Big cargo delivered.
    pub big: u32,
    /// small + 1.5 big.
    pub score: f32,
    /// Total path length of all UAVs (m).
    pub movement: f64,
    /// Collision events.
    pub collisions: u32,
    /// Score per 1000 m.
    pub score_per_1000m: f32,
    /// Steps into the episode.
    pub steps: u32,
    /// Episodes started since the playground was configured.
    pub episode: u32,
    /// Mean per-UAV return.
    pub mean_return: f64,
}

/// The playground: one environment, one policy, render buffers.
#[wasm_bindgen]
pub struct Playground {
    base: EnvConfig,
    env: Env,
    driver: Driver,
    driver_name: String,
    file: Option<PolicyFile>,
    mode: ActMode,
    /// Physics steps per decision: the period the policy was trained with
    /// (1 for the planner and random play), unless the page overrides it.
    own_period: u32,
    period_override: Option<u32>,
    rng: EnvRng,
    seed: u32,
    episode: u32,
    actions: Vec<Action>,
    probs: Vec<f32>,
    bufs: buffers::Buffers,
    /// Why the policy last failed to act, until the next rebuild.
    policy_error: Option<String>,
    /// A UAV flown by hand, and the action its keys ask for: it overrides
    /// the policy's action on every step.
    pilot: Option<(usize, Action)>,
    /// The UAV whose events are logged, and the log (newest last).
    watch: Option<usize>,
    log: std::collections::VecDeque<LogEntry>,
}

/// Entries the event log keeps.
const LOG_LEN: usize = 100;

/// One logged event of the watched UAV.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LogEntry {
    episode: u32,
    step: u32,
    event: fmaac_core::Event,
    /// The watched UAV's whole reward on that step.
    reward: f32,
}

/// Why a playground call was refused, in the words JS sees. The fallible
/// calls have a Rust twin (`try_new`, `try_configure`, ...) returning it,
/// so native tests can fuzz them: a `JsError` exists only inside wasm.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlaygroundError(pub String);

impl core::fmt::Display for PlaygroundError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlaygroundError {}

fn refuse(e: impl core::fmt::Display) -> PlaygroundError {
    PlaygroundError(e.to_string())
}

fn js_error(e: PlaygroundError) -> JsError {
    JsError::new(&e.0)
}

/// Parses a partial `EnvConfig` (missing fields take the defaults).
fn parse_config(json: &str) -> Result<EnvConfig, PlaygroundError> {
    if json.trim().is_empty() {
        return Ok(EnvConfig::default());
    }
    EnvConfig::from_json(json).map_err(refuse)
}

#[wasm_bindgen]
impl Playground {
    /// A playground for the config `config_json` (a JSON object with any
    /// `EnvConfig` fields, e.g. `{"num_agents": 8}`), flown by the scripted
    /// planner, reset with `seed`. Invalid configs throw with the reason.
    #[wasm_bindgen(constructor)]
    pub fn new(config_json: &str, seed: u32) -> Result<Playground, JsError> {
        console_error_panic_hook::set_once();
        Self::try_new(config_json, seed).map_err(js_error)
    }

    /// Rebuilds the environment from `config_json`, keeping the policy. On
    /// error nothing changes.
    pub fn configure(&mut self, config_json: &str) -> Result<(), JsError> {
        self.try_configure(config_json).map_err(js_error)
    }

    /// Chooses the policy: `planner` (the scripted planner; `heuristic`,
    /// its older name, too), `random`, or `file` (the last file given to
    /// `load_policy`).
    pub fn set_policy(&mut self, name: &str) -> Result<(), JsError> {
        self.try_set_policy(name).map_err(js_error)
    }

    /// Greedy (most probable) or sampled actions.
    pub fn set_sampling(&mut self, sample: bool) {
        self.mode = if sample { ActMode::Sample } else { ActMode::Greedy };
    }

    /// Validates a policy file and, if it is usable, switches to it; returns
    /// a JSON summary of what it holds. On error the running simulation and
    /// policy are untouched.
    pub fn load_policy(&mut self, bytes: &[u8]) -> Result<String, JsError> {
        self.try_load_policy(bytes).map_err(js_error)
    }

    /// Starts a new episode from `seed`.
    pub fn reset(&mut self, seed: u32) {
        self.seed = seed;
        self.rng = EnvRng::new(seed as u64 ^ 0x5EED);
        self.env.reset(seed as u64);
        self.episode += 1;
        self.decide();
        self.bufs.refresh(&self.env);
    }

    /// Advances `n` steps; at an episode's end the next one starts with the
    /// next seed. Returns the steps taken.
    pub fn step(&mut self, n: u32) -> u32 {
        let mut taken = 0;
        for _ in 0..n {
            if self.env.is_done() {
                self.reset(self.seed.wrapping_add(1));
            }
            // The keys may have changed since the last decision.
            self.apply_pilot();
            if self.env.step(&self.actions).is_err() {
                break;
            }
            taken += 1;
            self.record_events();
            // A file trained with a decision period holds its actions
            // for that many steps, as in training.
            if fmaac_core::policy::decides_at(self.env.steps(), self.decision_period()) {
                self.decide();
            }
        }
        self.bufs.refresh(&self.env);
        taken
    }

    /// Chooses the next actions (and their probabilities) from the current
    /// observations. A policy that cannot act (NaN probabilities from a
    /// file's actor) leaves every UAV hovering and says why in
    /// [`Self::policy_error`], rather than stopping the page.
    fn decide(&mut self) {
        let layout = *self.env.layout();
        let obs = self.env.observations();
        if let Err(e) =
            self.driver.policy().act(obs, &layout, self.mode, &mut self.rng, &mut self.probs, &mut self.actions)
        {
            self.actions.fill(Action::Hover);
            self.policy_error = Some(format!("the policy cannot act, so the UAVs hover: {e}"));
        }
        self.apply_pilot();
    }

    /// The hand-flown UAV's action over the policy's.
    fn apply_pilot(&mut self) {
        if let Some((u, a)) = self.pilot
            && let Some(slot) = self.actions.get_mut(u)
        {
            *slot = a;
        }
    }

    /// Flies UAV `u` by hand from now on: it takes the action of
    /// [`Self::set_pilot_action`] (hover until then) while the policy flies
    /// the others. The policy's probabilities for it are still computed.
    pub fn take_controls(&mut self, u: u32) -> Result<(), JsError> {
        self.try_take_controls(u).map_err(js_error)
    }

    /// Gives the hand-flown UAV back to the policy.
    pub fn release_controls(&mut self) {
        self.pilot = None;
    }

    /// The action (0..7, see `actions`) the hand-flown UAV takes from the
    /// next step on.
    pub fn set_pilot_action(&mut self, action: u8) -> Result<(), JsError> {
        self.try_set_pilot_action(action).map_err(js_error)
    }

    /// UAV `u`'s return so far this episode (0 for no such UAV).
    pub fn uav_return(&self, u: u32) -> f64 {
        self.env.metrics().returns.get(u as usize).copied().unwrap_or(0.0)
    }

    /// The hand-flown UAV, or -1.
    pub fn pilot(&self) -> i32 {
        self.pilot.map_or(-1, |(u, _)| u as i32)
    }

    /// Logs the events of UAV `u` (-1: none) from now on, in a fresh log.
    pub fn watch(&mut self, u: i32) {
        self.watch = usize::try_from(u).ok();
        self.log.clear();
    }

    /// The watched UAV's last events, oldest first, as a JSON array of
    /// `{episode, step, event: {type, ...}, reward}`.
    pub fn event_log(&self) -> String {
        let entries: Vec<serde_json::Value> = self
            .log
            .iter()
            .map(|l| serde_json::json!({"episode": l.episode, "step": l.step, "event": l.event, "reward": l.reward}))
            .collect();
        serde_json::Value::Array(entries).to_string()
    }

    /// Why the policy last failed to act since it was chosen, if it did.
    pub fn policy_error(&self) -> Option<String> {
        self.policy_error.clone()
    }

    /// The running episode's metrics.
    pub fn stats(&self) -> Stats {
        let m = self.env.metrics();
        Stats {
            small: m.small_delivered,
            big: m.big_delivered,
            score: m.score(),
            movement: m.movement,
            collisions: m.collisions,
            score_per_1000m: m.score_per_1000m(),
            steps: m.steps,
            episode: self.episode,
            mean_return: m.mean_return(),
        }
    }

    /// Physics steps per decision of the running policy (1: every step).
    pub fn decision_period(&self) -> u32 {
        self.period_override.unwrap_or(self.own_period)
    }

    /// Decides every `k` physics steps instead of as the policy was
    /// trained (0: as trained), from the next decision on: to show what a
    /// decision period does. Above 1000 is refused.
    pub fn set_decision_period(&mut self, k: u32) -> Result<(), JsError> {
        self.try_set_decision_period(k).map_err(js_error)
    }

    /// The policy's name: planner, random or file.
    pub fn policy_name(&self) -> String {
        self.driver_name.clone()
    }

    /// UAVs.
    pub fn num_agents(&self) -> u32 {
        self.env.world().uavs.len() as u32
    }

    /// Cargo cubes in the world now (waiting or held).
    pub fn num_cargo(&self) -> u32 {
        self.env.world().cargo.len() as u32
    }

    /// Buildings.
    pub fn num_buildings(&self) -> u32 {
        self.env.world().buildings.len() as u32
    }

    /// Map side in cells.
    pub fn map_size(&self) -> u32 {
        self.env.config().map_size as u32
    }

    /// The action each UAV takes next, by index (0..7).
    pub fn actions(&self) -> Vec<u8> {
        self.actions.iter().map(|a| *a as u8).collect()
    }

    /// Address of the UAV buffer.
    pub fn uav_ptr(&self) -> *const f32 {
        self.bufs.uavs.as_ptr()
    }

    /// Address of the cargo buffer (`num_cargo() * CARGO_STRIDE` floats).
    pub fn cargo_ptr(&self) -> *const f32 {
        self.bufs.cargo.as_ptr()
    }

    /// Address of the building buffer.
    pub fn building_ptr(&self) -> *const f32 {
        self.bufs.buildings.as_ptr()
    }

    /// Address of the hub buffer (6 floats).
    pub fn hub_ptr(&self) -> *const f32 {
        self.bufs.hubs.as_ptr()
    }

    /// Address of the ray buffer (`num_agents() * RAY_STRIDE` floats).
    pub fn ray_ptr(&self) -> *const f32 {
        self.bufs.rays.as_ptr()
    }

    /// Address of the action probabilities (`num_agents() * 7` floats).
    pub fn probs_ptr(&self) -> *const f32 {
        self.probs.as_ptr()
    }

    /// Address of the observations: `num_agents() * obs_dim()` floats, UAV
    /// by UAV, as the policy reads them (what the sensor view draws).
    pub fn observations_ptr(&self) -> *const f32 {
        self.env.observations().as_ptr()
    }

    /// Floats per UAV observation.
    pub fn obs_dim(&self) -> u32 {
        self.env.layout().len() as u32
    }

    /// Where the sensors sit in an observation: ray-cast start and length,
    /// INS start and length, RADAR start and length.
    pub fn sensor_spans(&self) -> Vec<u32> {
        self.env.layout().sensors().iter().flat_map(|(_, s)| [s.start as u32, s.len as u32]).collect()
    }

    /// A name for each observation float, in order.
    pub fn obs_names(&self) -> Vec<String> {
        self.env.layout().names()
    }

    /// The lowest then the highest value each observation float can take
    /// (`2 * obs_dim()` floats), for scaling the sensor view's bars.
    pub fn obs_bounds(&self) -> Vec<f32> {
        let (mut low, high) = fmaac_core::sensors::bounds(self.env.layout(), &Scale::for_config(self.env.config()));
        low.extend(high);
        low
    }

    /// UAV `u`'s observation (a copy; empty for no such UAV).
    pub fn observation(&self, u: u32) -> Vec<f32> {
        let d = self.env.layout().len();
        let start = u as usize * d;
        self.env.observations().get(start..start + d).map(<[f32]>::to_vec).unwrap_or_default()
    }

    /// Floats per UAV in the UAV buffer.
    pub fn uav_stride() -> u32 {
        UAV_STRIDE as u32
    }

    /// Floats per cargo in the cargo buffer.
    pub fn cargo_stride() -> u32 {
        CARGO_STRIDE as u32
    }

    /// Floats per building in the building buffer.
    pub fn building_stride() -> u32 {
        BUILDING_STRIDE as u32
    }

    /// Floats per UAV in the ray buffer.
    pub fn ray_stride() -> u32 {
        RAY_STRIDE as u32
    }
}

/// The fallible calls in Rust's terms: what the exported ones run, with a
/// [`PlaygroundError`] instead of a `JsError`.
impl Playground {
    /// [`Playground::new`]'s work.
    pub fn try_new(config_json: &str, seed: u32) -> Result<Playground, PlaygroundError> {
        let base = parse_config(config_json)?;
        let env = Env::new(base.clone()).map_err(refuse)?;
        let n = base.num_agents;
        let mut pg = Playground {
            driver: Driver::Heuristic(HeuristicPolicy::new(Scale::for_config(&base))),
            driver_name: "planner".into(),
            base,
            env,
            file: None,
            mode: ActMode::Greedy,
            own_period: 1,
            period_override: None,
            rng: EnvRng::new(seed as u64),
            seed,
            episode: 0,
            actions: vec![Action::Hover; n],
            probs: vec![0.0; n * Action::COUNT],
            bufs: buffers::Buffers::default(),
            policy_error: None,
            pilot: None,
            watch: None,
            log: Default::default(),
        };
        pg.reset(seed);
        Ok(pg)
    }

    /// [`Playground::configure`]'s work: on error nothing changes.
    pub fn try_configure(&mut self, config_json: &str) -> Result<(), PlaygroundError> {
        let base = parse_config(config_json)?;
        self.rebuild(base, self.driver_name.clone())
    }

    /// [`Playground::set_policy`]'s work: on error nothing changes.
    pub fn try_set_policy(&mut self, name: &str) -> Result<(), PlaygroundError> {
        self.rebuild(self.base.clone(), name.to_string())
    }

    /// [`Playground::load_policy`]'s work: on error nothing changes.
    pub fn try_load_policy(&mut self, bytes: &[u8]) -> Result<String, PlaygroundError> {
        let file = PolicyFile::from_bytes(bytes).map_err(refuse)?;
        let summary = serde_json::json!({
            "algorithm": file.meta.algorithm,
            "actors": file.meta.agents_trained,
            "arch": file.meta.arch,
            "radar_slots": file.meta.layout.radar_slots,
            "obs_scaling": file.meta.obs_scaling,
            "episodes": file.meta.episodes,
            "seed": file.meta.seed,
            "decision_period": file.meta.decision_period,
            "eval": file.meta.eval,
        })
        .to_string();
        let previous = self.file.replace(file);
        if let Err(e) = self.rebuild(self.base.clone(), "file".into()) {
            self.file = previous;
            return Err(e);
        }
        Ok(summary)
    }

    /// [`Playground::set_decision_period`]'s work.
    pub fn try_set_decision_period(&mut self, k: u32) -> Result<(), PlaygroundError> {
        if k > 1000 {
            return Err(refuse(format!("the decision period must be from 0 (as trained) to 1000 steps, got {k}")));
        }
        self.period_override = (k > 0).then_some(k);
        Ok(())
    }

    /// [`Playground::take_controls`]'s work.
    pub fn try_take_controls(&mut self, u: u32) -> Result<(), PlaygroundError> {
        let n = self.env.world().uavs.len();
        if u as usize >= n {
            return Err(refuse(format!("there is no UAV {u} to fly: the UAVs are 0 to {}", n - 1)));
        }
        self.pilot = Some((u as usize, Action::Hover));
        self.apply_pilot();
        Ok(())
    }

    /// [`Playground::set_pilot_action`]'s work.
    pub fn try_set_pilot_action(&mut self, action: u8) -> Result<(), PlaygroundError> {
        let a = Action::from_index(action as usize)
            .ok_or_else(|| refuse(format!("action {action} does not exist: actions are 0 to 6")))?;
        match &mut self.pilot {
            Some((_, held)) => *held = a,
            None => return Err(refuse("no UAV is flown by hand: take the controls of one first")),
        }
        self.apply_pilot();
        Ok(())
    }

    /// Adds the watched UAV's events of the step just taken to the log.
    fn record_events(&mut self) {
        let Some(u) = self.watch else { return };
        let reward = self.env.rewards().get(u).copied().unwrap_or(0.0);
        for e in self.env.events().iter().filter(|e| e.involves(u)) {
            if self.log.len() == LOG_LEN {
                self.log.pop_front();
            }
            self.log.push_back(LogEntry { episode: self.episode, step: self.env.steps(), event: *e, reward });
        }
    }

    /// Swaps in a new environment and driver, or, on error, nothing.
    fn rebuild(&mut self, base: EnvConfig, driver: String) -> Result<(), PlaygroundError> {
        let driver = if driver == "heuristic" { "planner".to_string() } else { driver };
        let (cfg, d, period) = match driver.as_str() {
            "random" => (base.clone(), Driver::Random(RandomPolicy), 1),
            "planner" => (base.clone(), Driver::Heuristic(HeuristicPolicy::new(Scale::for_config(&base))), 1),
            "file" => {
                let file = self.file.as_ref().ok_or_else(|| refuse("no policy file loaded"))?;
                let cfg = file.adapt_env(base.clone());
                cfg.validate().map_err(refuse)?;
                file.check_env(&cfg).map_err(refuse)?;
                (cfg, Driver::Neural(NeuralPolicy::new(file.actors.clone())), file.meta.decision_period)
            }
            other => return Err(refuse(format!("unknown policy {other:?}: use planner, random or file"))),
        };
        let env = Env::new(cfg).map_err(refuse)?;
        let n = base.num_agents;
        self.base = base;
        self.env = env;
        self.driver = d;
        self.driver_name = driver;
        self.own_period = period;
        self.actions = vec![Action::Hover; n];
        self.probs = vec![0.0; n * Action::COUNT];
        self.episode = 0;
        self.policy_error = None;
        self.pilot = self.pilot.filter(|&(u, _)| u < n);
        self.watch = self.watch.filter(|&u| u < n);
        self.log.clear();
        self.reset(self.seed);
        Ok(())
    }
}
