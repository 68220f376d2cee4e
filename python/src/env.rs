//! `Env`: one environment, arrays in and out. `fmaac.parallel_env` wraps it
//! in PettingZoo's dict API.

use fmaac_core::sensors::Scale;
use fmaac_core::{Action, EnvConfig};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};

use crate::{actions, config, convert, render};

/// One UAV delivery environment: `reset(seed)`, then `step(actions)` with
/// one integer action per UAV until `done`.
///
/// Observations are float32 arrays `(num_agents, obs_dim)`, rewards
/// `(num_agents,)`. An episode is a pure function of the config, the seed
/// and the actions, bit for bit the same as the native and browser builds.
#[pyclass(module = "fmaac._fmaac")]
pub struct Env {
    env: fmaac_core::Env,
    actions: Vec<Action>,
    reset_once: bool,
}

#[pymethods]
impl Env {
    /// An environment from `config` (a dict of `EnvConfig` fields) and
    /// keyword overrides; missing fields keep the paper's defaults.
    #[new]
    #[pyo3(signature = (config = None, **overrides))]
    fn new(config: Option<&Bound<'_, PyAny>>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let cfg = config::from_py(config, overrides)?;
        Self::from_config(cfg)
    }

    /// Starts an episode with `seed` and returns its observations.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyAny>> {
        self.env.reset(seed);
        self.reset_once = true;
        self.observations(py)
    }

    /// One step: returns `(observations, rewards, done)`; `done` is true
    /// when the episode reached its length (a time limit: truncation).
    fn step<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        if !self.reset_once {
            return Err(pyo3::exceptions::PyRuntimeError::new_err("call reset(seed) before step"));
        }
        if self.env.is_done() {
            return Err(pyo3::exceptions::PyRuntimeError::new_err(format!(
                "the episode is over ({} steps); call reset(seed)",
                self.env.config().episode_len
            )));
        }
        let n = self.env.config().num_agents;
        actions::read(actions, &[n], &["UAV"], &mut self.actions)?;
        let step = self.env.step(&self.actions).map_err(convert::value_error)?;
        let done = step.done;
        let obs = self.observations(py)?;
        let rewards = PyArray1::from_slice(py, self.env.rewards());
        PyTuple::new(py, [obs, rewards.into_any(), pyo3::types::PyBool::new(py, done).to_owned().into_any()])
    }

    /// The current observations, `(num_agents, obs_dim)` float32 (a copy).
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::array(py, self.env.observations(), &[self.env.config().num_agents, self.env.layout().len()])
    }

    /// The global state for a centralised critic: every UAV's observation,
    /// concatenated in UAV order (`num_agents * obs_dim` floats), which is
    /// what the attention critic of MAAC and F-MAAC reads.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::array(py, self.env.observations(), &[self.env.observations().len()])
    }

    /// The last step's rewards, `(num_agents,)` float32.
    fn rewards<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.env.rewards())
    }

    /// The last step's events (pick-ups, deliveries, drops, collisions) as
    /// dicts with a `type` key, in the order they happened.
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(self.env.events()).map_err(convert::value_error)?;
        convert::json_to_py(py, &v)
    }

    /// The episode's metrics so far: score, small, big, movement,
    /// collisions, score_per_1000m, steps, and per-UAV returns, pickups and
    /// drops.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::metrics(py, self.env.metrics())
    }

    /// A top-down picture, `(height, width, 3)` uint8: buildings, the two
    /// hubs, waiting cargo, the pads of held cargo, and the UAVs (numbered
    /// colours; a dot of the cargo's colour when holding).
    #[pyo3(signature = (pixels_per_metre = 32))]
    fn render<'py>(&self, py: Python<'py>, pixels_per_metre: usize) -> PyResult<Bound<'py, PyAny>> {
        if !(4..=256).contains(&pixels_per_metre) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "pixels_per_metre must be between 4 and 256, got {pixels_per_metre}"
            )));
        }
        let picture = render::top_down(self.env.world(), pixels_per_metre);
        let (h, w) = (picture.height, picture.width);
        Ok(numpy::PyArray1::from_vec(py, picture.rgb).reshape([h, w, 3])?.into_any())
    }

    /// Lowest and highest value of each observation float, `(obs_dim,)`
    /// float32 each (±inf where unbounded).
    fn obs_bounds<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (low, high) = fmaac_core::sensors::bounds(self.env.layout(), &Scale::for_config(self.env.config()));
        Ok((PyArray1::from_vec(py, low).into_any(), PyArray1::from_vec(py, high).into_any()))
    }

    /// A copy of this environment in its current state (the env is a value:
    /// the copy plays on exactly as the original would).
    fn clone(&self) -> Self {
        Self { env: self.env.clone(), actions: self.actions.clone(), reset_once: self.reset_once }
    }

    /// The whole state as bytes (config, world, random generator, step,
    /// metrics, the last step's arrays): `Env.from_snapshot` continues
    /// from it bit for bit, in this process or another. `pickle` and
    /// `copy` use it.
    fn snapshot<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let mut bytes = self.env.snapshot();
        bytes.push(u8::from(self.reset_once));
        PyBytes::new(py, &bytes)
    }

    /// An environment restored from `snapshot()`'s bytes; raises
    /// `SnapshotError` for bytes that are not one.
    #[staticmethod]
    fn from_snapshot(data: &[u8]) -> PyResult<Self> {
        let (reset_once, state) = match data.split_last() {
            Some((&flag @ (0 | 1), state)) => (flag == 1, state),
            _ => return Err(crate::SnapshotError::new_err("not an fmaac.Env snapshot (too short or no reset flag)")),
        };
        let env = fmaac_core::Env::from_snapshot(state).map_err(|e| crate::SnapshotError::new_err(e.to_string()))?;
        let n = env.config().num_agents;
        Ok(Self { env, actions: vec![Action::Hover; n], reset_once })
    }

    /// Pickling by value: `Env(config)`, then `__setstate__(snapshot())`.
    fn __getnewargs__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>,)> {
        Ok((self.config(py)?,))
    }

    fn __getstate__<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        self.snapshot(py)
    }

    fn __setstate__(&mut self, state: &[u8]) -> PyResult<()> {
        *self = Self::from_snapshot(state)?;
        Ok(())
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    /// Every config field, defaults included.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        config::to_py(py, self.env.config())
    }

    /// UAVs in the environment.
    #[getter]
    fn num_agents(&self) -> usize {
        self.env.config().num_agents
    }

    /// Floats per observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.layout().len()
    }

    /// Steps per episode.
    #[getter]
    fn episode_len(&self) -> u32 {
        self.env.config().episode_len
    }

    /// Steps taken in this episode.
    #[getter]
    fn steps(&self) -> u32 {
        self.env.steps()
    }

    /// Whether the episode reached its length.
    #[getter]
    fn done(&self) -> bool {
        self.env.is_done()
    }

    /// Where each sensor sits in an observation: `{"raycast": (start,
    /// len), "ins": ..., "radar": ...}`, the fusion actor's slices.
    #[getter]
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, span) in self.env.layout().sensors() {
            d.set_item(name, (span.start, span.len))?;
        }
        d.set_item("radar_slots", self.env.layout().radar_slots)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let c = self.env.config();
        format!(
            "fmaac.Env({} UAVs, {} buildings, {}x{} map, {} steps, {} obs floats)",
            c.num_agents,
            c.num_buildings,
            c.map_size,
            c.map_size,
            c.episode_len,
            self.env.layout().len()
        )
    }
}

impl Env {
    /// An environment for a validated config.
    pub fn from_config(cfg: EnvConfig) -> PyResult<Self> {
        let n = cfg.num_agents;
        let env = fmaac_core::Env::new(cfg).map_err(|e| crate::ConfigError::new_err(e.to_string()))?;
        Ok(Self { env, actions: vec![Action::Hover; n], reset_once: false })
    }
}
