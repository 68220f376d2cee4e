//! Policies over batches of observations: trained policy files, the
//! scripted planner and random play, each with `act` and `probs`.
//!
//! Observations are float32 arrays `(..., num_agents, obs_dim)`: any number
//! of leading batch axes, then one row per UAV of one environment, in UAV
//! order (a file with fewer actors than UAVs lends them round-robin, as in
//! `trainer eval` and the playground).

use fmaac_core::policy_file::PolicyFile;
use fmaac_core::sensors::{ObsLayout, RADAR_FIXED_LEN, RADAR_SLOT_LEN, Scale};
use fmaac_core::{ActMode, Action, EnvRng};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{PolicyFileError, config, convert};

/// Runs `policy` over every environment of a batch of observations and
/// returns the actions `(..., N)` (int64) or, with `probs`, the
/// probabilities `(..., N, 7)` (float32).
fn batch<'py>(
    policy: &mut dyn fmaac_core::Policy,
    layout_for: impl Fn(usize) -> PyResult<ObsLayout>,
    obs: &Bound<'py, PyAny>,
    mode: Option<(ActMode, &mut EnvRng)>,
) -> PyResult<Bound<'py, PyAny>> {
    let py = obs.py();
    let np = py.import("numpy")?;
    let array = np.call_method1("ascontiguousarray", (obs, "float32"))?.cast_into::<PyArrayDyn<f32>>()?;
    let shape = array.shape().to_vec();
    if shape.len() < 2 {
        return Err(PyValueError::new_err(format!(
            "observations must have shape (..., num_agents, obs_dim), got {shape:?}"
        )));
    }
    let (n, d) = (shape[shape.len() - 2], shape[shape.len() - 1]);
    let layout = layout_for(d)?;
    if n == 0 {
        return Err(PyValueError::new_err("observations must hold at least one UAV row"));
    }
    let view = array.readonly();
    let flat = view.as_slice().map_err(convert::value_error)?;
    if flat.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err("observations must be finite (no NaN or inf)"));
    }
    let envs = if n == 0 { 0 } else { flat.len() / (n * d) };
    let mut probs = vec![0.0f32; envs * n * Action::COUNT];
    match mode {
        None => {
            for (o, p) in flat.chunks_exact(n * d).zip(probs.chunks_exact_mut(n * Action::COUNT)) {
                policy.probabilities(o, &layout, p).map_err(convert::value_error)?;
            }
            let mut out = shape.clone();
            out[shape.len() - 1] = Action::COUNT;
            Ok(PyArray1::from_vec(py, probs).reshape(out)?.into_any())
        }
        Some((mode, rng)) => {
            let mut actions = vec![Action::Hover; envs * n];
            for ((o, p), a) in
                flat.chunks_exact(n * d).zip(probs.chunks_exact_mut(n * Action::COUNT)).zip(actions.chunks_exact_mut(n))
            {
                policy.act(o, &layout, mode, rng, p, a).map_err(convert::value_error)?;
            }
            let ints: Vec<i64> = actions.iter().map(|&a| a as i64).collect();
            Ok(PyArray1::from_vec(py, ints).reshape(&shape[..shape.len() - 1])?.into_any())
        }
    }
}

fn mode(greedy: bool) -> ActMode {
    if greedy { ActMode::Greedy } else { ActMode::Sample }
}

/// The layout of `d`-float observations (the planner and random play read
/// any RADAR slot count).
fn layout_of(d: usize) -> PyResult<ObsLayout> {
    let fixed = fmaac_core::sensors::RAYCAST_LEN + fmaac_core::sensors::INS_LEN + RADAR_FIXED_LEN;
    if d < fixed || (d - fixed) % RADAR_SLOT_LEN != 0 {
        return Err(PyValueError::new_err(format!(
            "observations of {d} floats are not an fmaac layout ({fixed} + 7 per RADAR slot)"
        )));
    }
    Ok(ObsLayout::new((d - fixed) / RADAR_SLOT_LEN))
}

/// A trained policy file: the decentralised actors a `trainer` run wrote
/// (or any file in the same format), read by the same code that the
/// trainer and the playground use.
#[pyclass(module = "fmaac._fmaac")]
pub struct Policy {
    file: PolicyFile,
    actors: fmaac_core::NeuralPolicy,
    rng: EnvRng,
}

#[pymethods]
impl Policy {
    /// Reads a policy file; `seed` seeds the draws of `act(greedy=False)`.
    #[staticmethod]
    #[pyo3(signature = (path, seed = 0))]
    fn load(path: std::path::PathBuf, seed: u64) -> PyResult<Self> {
        let bytes = std::fs::read(&path)?;
        Self::from_file(
            PolicyFile::from_bytes(&bytes).map_err(|e| PolicyFileError::new_err(format!("{}: {e}", path.display())))?,
            seed,
        )
    }

    /// A policy from the bytes of a policy file.
    #[staticmethod]
    #[pyo3(signature = (data, seed = 0))]
    fn from_bytes(data: &[u8], seed: u64) -> PyResult<Self> {
        Self::from_file(PolicyFile::from_bytes(data).map_err(|e| PolicyFileError::new_err(e.to_string()))?, seed)
    }

    /// Each UAV's action, `(..., N)` int64: the most probable with
    /// `greedy` (the paper's evaluation), else a draw.
    #[pyo3(signature = (obs, greedy = true))]
    fn act<'py>(&mut self, obs: &Bound<'py, PyAny>, greedy: bool) -> PyResult<Bound<'py, PyAny>> {
        let layout = self.file.meta.layout;
        batch(&mut self.actors, |d| check_dim(&layout, d), obs, Some((mode(greedy), &mut self.rng)))
    }

    /// Each UAV's action probabilities, `(..., N, 7)` float32.
    fn probs<'py>(&mut self, obs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let layout = self.file.meta.layout;
        batch(&mut self.actors, |d| check_dim(&layout, d), obs, None)
    }

    /// Re-seeds the draws of `act(greedy=False)`.
    fn seed(&mut self, seed: u64) {
        self.rng = EnvRng::new(seed);
    }

    /// `config` (a dict, or the defaults) with the observation settings
    /// these actors read (RADAR slots and scaling), so an `Env`,
    /// `parallel_env` or `VecEnv` built
    /// from it feeds them, for any number of UAVs.
    #[pyo3(signature = (config = None, **overrides))]
    fn env_config<'py>(
        &self,
        py: Python<'py>,
        config: Option<&Bound<'py, PyAny>>,
        overrides: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let cfg = self.file.adapt_env(config::from_py(config, overrides)?);
        config::to_py(py, &cfg)
    }

    /// Plays whole episodes as `trainer eval --policy FILE` does: episode i
    /// from seed `seed + i`, `steps` physics steps, greedily (or sampled),
    /// at the file's decision period, on `config` (a dict, or the defaults)
    /// under the paper's rules, adapted to these actors. Returns one dict
    /// per episode with the keys of `trainer eval --json`'s `per_episode`
    /// (seed, small, big, score, movement, collisions, score_per_1000m,
    /// mean_return). The episodes run on every core with the GIL released.
    #[pyo3(signature = (episodes = 100, steps = 3000, seed = 0, greedy = true, config = None, **overrides))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        episodes: u64,
        steps: u32,
        seed: u64,
        greedy: bool,
        config: Option<&Bound<'py, PyAny>>,
        overrides: Option<&Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        use rayon::prelude::*;
        let base = fmaac_core::EnvConfig { episode_len: steps, ..config::from_py(config, overrides)?.paper_rules() };
        let cfg = self.file.adapt_env(base);
        cfg.validate().map_err(|e| crate::ConfigError::new_err(e.to_string()))?;
        self.file.check_env(&cfg).map_err(|e| PolicyFileError::new_err(e.to_string()))?;
        let (actors, period) = (&self.file.actors, self.file.meta.decision_period);
        let results: Result<Vec<fmaac_core::EpisodeResult>, String> = py.detach(|| {
            (0..episodes)
                .into_par_iter()
                .map(|i| {
                    let seed = seed.wrapping_add(i);
                    let mut env = fmaac_core::Env::new(cfg.clone()).map_err(|e| e.to_string())?;
                    let mut policy = fmaac_core::NeuralPolicy::new(actors.clone());
                    fmaac_core::policy::play_episode(&mut env, &mut policy, mode(greedy), seed, period)
                        .map_err(|e| e.to_string())?;
                    Ok(fmaac_core::EpisodeResult::of(seed, env.metrics()))
                })
                .collect()
        });
        let v = serde_json::to_value(results.map_err(convert::value_error)?).map_err(convert::value_error)?;
        convert::json_to_py(py, &v)
    }

    /// Physics steps per decision: query the policy at steps 0, k, 2k, ...
    /// and hold its actions in between, as it was trained.
    #[getter]
    fn decision_period(&self) -> u32 {
        self.file.meta.decision_period
    }

    /// Actors in the file (1 with shared parameters).
    #[getter]
    fn num_actors(&self) -> usize {
        self.file.actors.len()
    }

    /// Floats per observation the actors read.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.file.meta.layout.len()
    }

    /// The learner that trained it (`fmaac`, `maac`, ...).
    #[getter]
    fn algorithm(&self) -> &str {
        &self.file.meta.algorithm
    }

    /// The file's metadata: architecture, layout, training env and seed,
    /// episodes, evaluation at export time.
    #[getter]
    fn meta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.file.meta).map_err(|e| PolicyFileError::new_err(e.to_string()))?;
        crate::convert::json_to_py(py, &v)
    }

    fn __repr__(&self) -> String {
        let m = &self.file.meta;
        format!(
            "fmaac.Policy({}, {} actor(s), trained on {} UAVs for {} episodes, decision period {})",
            m.algorithm,
            self.file.actors.len(),
            m.env.num_agents,
            m.episodes,
            m.decision_period
        )
    }
}

impl Policy {
    fn from_file(file: PolicyFile, seed: u64) -> PyResult<Self> {
        let actors = fmaac_core::NeuralPolicy::new(file.actors.clone());
        Ok(Self { file, actors, rng: EnvRng::new(seed) })
    }
}

fn check_dim(layout: &ObsLayout, d: usize) -> PyResult<ObsLayout> {
    if d != layout.len() {
        return Err(PolicyFileError::new_err(format!(
            "the actors read {} floats ({} RADAR slots), the observations have {d}; build the env from \
             policy.env_config(...)",
            layout.len(),
            layout.radar_slots
        )));
    }
    Ok(*layout)
}

/// The scripted planner (the paper has none; ours delivers small and big
/// cargo), for comparing a learned policy with it on the same episodes.
#[pyclass(module = "fmaac._fmaac")]
pub struct PlannerPolicy {
    planner: fmaac_core::HeuristicPolicy,
    rng: EnvRng,
}

#[pymethods]
impl PlannerPolicy {
    /// The planner for observations of `config` (only its scaling and map
    /// size matter); `seed` seeds `act(greedy=False)`.
    #[new]
    #[pyo3(signature = (config = None, seed = 0, **overrides))]
    fn new(config: Option<&Bound<'_, PyAny>>, seed: u64, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let cfg = config::from_py(config, overrides)?;
        Ok(Self { planner: fmaac_core::HeuristicPolicy::new(Scale::for_config(&cfg)), rng: EnvRng::new(seed) })
    }

    /// Each UAV's action, `(..., N)` int64.
    #[pyo3(signature = (obs, greedy = true))]
    fn act<'py>(&mut self, obs: &Bound<'py, PyAny>, greedy: bool) -> PyResult<Bound<'py, PyAny>> {
        batch(&mut self.planner, layout_of, obs, Some((mode(greedy), &mut self.rng)))
    }

    /// Each UAV's action probabilities, `(..., N, 7)` float32.
    fn probs<'py>(&mut self, obs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        batch(&mut self.planner, layout_of, obs, None)
    }

    /// Always 1: the planner decides every physics step.
    #[getter]
    fn decision_period(&self) -> u32 {
        1
    }
}

/// Uniformly random actions, always drawn (the floor any learner must
/// beat).
#[pyclass(module = "fmaac._fmaac")]
pub struct RandomPolicy {
    rng: EnvRng,
}

#[pymethods]
impl RandomPolicy {
    /// Random play whose draws follow from `seed`.
    #[new]
    #[pyo3(signature = (seed = 0))]
    fn new(seed: u64) -> Self {
        Self { rng: EnvRng::new(seed) }
    }

    /// A random action per UAV, `(..., N)` int64 (`greedy` is ignored:
    /// a uniform distribution has no most probable action).
    #[pyo3(signature = (obs, greedy = true))]
    fn act<'py>(&mut self, obs: &Bound<'py, PyAny>, greedy: bool) -> PyResult<Bound<'py, PyAny>> {
        batch(&mut fmaac_core::RandomPolicy, layout_of, obs, Some((mode(greedy), &mut self.rng)))
    }

    /// 1/7 for every action, `(..., N, 7)` float32.
    fn probs<'py>(&mut self, obs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        batch(&mut fmaac_core::RandomPolicy, layout_of, obs, None)
    }

    /// Always 1.
    #[getter]
    fn decision_period(&self) -> u32 {
        1
    }
}
