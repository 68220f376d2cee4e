//! `VecEnv`: many environments stepped together on a rayon pool with the
//! GIL released, writing into NumPy arrays allocated once.
//!
//! Autoreset follows Gymnasium's next-step mode: the step that ends an
//! episode returns its last observation with `truncated` set; the next
//! call resets that environment (its action is ignored, its reward is 0)
//! and returns the new episode's first observation. Environment `i` plays
//! the seeds `seed + i`, `seed + i + E`, `seed + i + 2E`, ... (E
//! environments), so one `VecEnv` covers the same seeds as `trainer eval
//! --seed SEED` over E episodes.

use fmaac_core::{Action, EnvConfig};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use rayon::prelude::*;

use crate::{actions, config};

/// Most environments one `VecEnv` holds.
const MAX_ENVS: usize = 1 << 16;

/// One environment's slot: the env, its episode count, and whether the
/// next step starts a new episode.
#[derive(Clone)]
struct Slot {
    env: fmaac_core::Env,
    episode: u64,
    pending_reset: bool,
}

/// `num_envs` environments of one config, stepped together.
///
/// `reset()` and `step(actions)` return the same preallocated arrays every
/// call, overwritten in place: copy them if you keep them past the next
/// call.
#[pyclass(module = "fmaac._fmaac", subclass)]
pub struct VecEnv {
    slots: Vec<Slot>,
    cfg: EnvConfig,
    seed: u64,
    pool: rayon::ThreadPool,
    actions: Vec<Action>,
    obs: Py<PyArray3<f32>>,
    rewards: Py<PyArray2<f32>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    started: bool,
}

#[pymethods]
impl VecEnv {
    /// `num_envs` environments of `config` (a dict of `EnvConfig` fields,
    /// plus keyword overrides); `threads` worker threads (default: one per
    /// core).
    #[new]
    #[pyo3(signature = (num_envs, config = None, seed = 0, threads = None, **overrides))]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        config: Option<&Bound<'_, PyAny>>,
        seed: u64,
        threads: Option<usize>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        if !(1..=MAX_ENVS).contains(&num_envs) {
            return Err(PyValueError::new_err(format!("num_envs must be between 1 and {MAX_ENVS}, got {num_envs}")));
        }
        if threads == Some(0) {
            return Err(PyValueError::new_err("threads must be at least 1 (or None: one per core)"));
        }
        let cfg = config::from_py(config, overrides)?;
        let env = fmaac_core::Env::new(cfg.clone()).map_err(|e| crate::ConfigError::new_err(e.to_string()))?;
        let (n, d) = (cfg.num_agents, env.layout().len());
        let slot = Slot { env, episode: 0, pending_reset: true };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .thread_name(|i| format!("fmaac-vecenv-{i}"))
            .build()
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("cannot start the worker threads: {e}")))?;
        Ok(Self {
            slots: vec![slot; num_envs],
            seed,
            pool,
            actions: vec![Action::Hover; num_envs * n],
            obs: PyArray3::zeros(py, [num_envs, n, d], false).unbind(),
            rewards: PyArray2::zeros(py, [num_envs, n], false).unbind(),
            terminated: PyArray1::from_vec(py, vec![false; num_envs]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; num_envs]).unbind(),
            cfg,
            started: false,
        })
    }

    /// Resets every environment (to episode 0 of its seed sequence, after
    /// replacing the base seed if `seed` is given) and returns the
    /// observations `(E, N, D)`.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        if let Some(s) = seed {
            self.seed = s;
        }
        let base = self.seed;
        let e = self.slots.len() as u64;
        let obs = self.obs.bind(py).clone();
        let mut obs_rw = obs.readwrite();
        let obs_flat = obs_rw.as_slice_mut().map_err(|err| PyValueError::new_err(err.to_string()))?;
        let per = obs_flat.len() / self.slots.len();
        let slots = &mut self.slots;
        py.detach(|| {
            self.pool.install(|| {
                slots.par_iter_mut().zip(obs_flat.par_chunks_mut(per)).enumerate().for_each(|(i, (s, o))| {
                    s.episode = 0;
                    s.pending_reset = false;
                    o.copy_from_slice(s.env.reset(episode_seed(base, i as u64, 0, e)));
                })
            })
        });
        drop(obs_rw);
        self.rewards.bind(py).readwrite().as_slice_mut().map(|r| r.fill(0.0)).ok();
        self.terminated.bind(py).readwrite().as_slice_mut().map(|r| r.fill(false)).ok();
        self.truncated.bind(py).readwrite().as_slice_mut().map(|r| r.fill(false)).ok();
        self.started = true;
        Ok(obs)
    }

    /// Steps every environment with `actions` `(E, N)` integers and returns
    /// `(obs, rewards, terminated, truncated, infos)`. `terminated` is
    /// always false (nothing ends an episode early); `truncated` marks the
    /// time limit. When some episodes ended, `infos["episode"]` holds each
    /// metric as an `(E,)` array and `infos["_episode"]` which entries are
    /// set.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray3<f32>>,
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        if !self.started {
            return Err(pyo3::exceptions::PyRuntimeError::new_err("call reset() before step"));
        }
        let (e, n) = (self.slots.len(), self.cfg.num_agents);
        actions::read(actions, &[e, n], &["env", "UAV"], &mut self.actions)?;
        let (obs, rewards, truncated) =
            (self.obs.bind(py).clone(), self.rewards.bind(py).clone(), self.truncated.bind(py).clone());
        let (mut obs_rw, mut rew_rw, mut trunc_rw) = (obs.readwrite(), rewards.readwrite(), truncated.readwrite());
        let slice_err = |err: numpy::AsSliceError| PyValueError::new_err(err.to_string());
        let obs_flat = obs_rw.as_slice_mut().map_err(slice_err)?;
        let rew_flat = rew_rw.as_slice_mut().map_err(slice_err)?;
        let trunc_flat = trunc_rw.as_slice_mut().map_err(slice_err)?;
        let d = obs_flat.len() / e;
        let (base, acts, slots) = (self.seed, &self.actions, &mut self.slots);
        // One contiguous block of environments per thread: at a few
        // microseconds per env step, finer tasks cost more than they balance.
        let block = e.div_ceil(self.pool.current_num_threads());
        let failed = py.detach(|| {
            self.pool.install(|| {
                slots
                    .par_chunks_mut(block)
                    .zip(obs_flat.par_chunks_mut(block * d))
                    .zip(rew_flat.par_chunks_mut(block * n))
                    .zip(trunc_flat.par_chunks_mut(block))
                    .zip(acts.par_chunks(block * n))
                    .enumerate()
                    .map(|(b, ((((slots, obs), rew), trunc), acts))| {
                        let envs = slots
                            .iter_mut()
                            .zip(obs.chunks_mut(d))
                            .zip(rew.chunks_mut(n))
                            .zip(trunc)
                            .zip(acts.chunks(n));
                        for (j, ((((s, o), r), t), a)) in envs.enumerate() {
                            let i = (b * block + j) as u64;
                            if s.pending_reset {
                                s.episode += 1;
                                s.pending_reset = false;
                                o.copy_from_slice(s.env.reset(episode_seed(base, i, s.episode, e as u64)));
                                r.fill(0.0);
                                *t = false;
                                continue;
                            }
                            let step = s.env.step(a).map_err(|err| format!("env {i}: {err}"))?;
                            o.copy_from_slice(step.observations);
                            r.copy_from_slice(step.rewards);
                            *t = step.done;
                            s.pending_reset = step.done;
                        }
                        Ok(())
                    })
                    .find_any(|r: &Result<(), String>| r.is_err())
            })
        });
        if let Some(Err(msg)) = failed {
            return Err(PyValueError::new_err(msg));
        }
        drop((obs_rw, rew_rw));
        let infos = PyDict::new(py);
        if trunc_flat.iter().any(|&t| t) {
            let done: Vec<bool> = trunc_flat.to_vec();
            drop(trunc_rw);
            infos.set_item("episode", self.episode_metrics(py, &done)?)?;
            infos.set_item("_episode", PyArray1::from_vec(py, done))?;
        } else {
            drop(trunc_rw);
        }
        Ok((obs, rewards, self.terminated.bind(py).clone(), truncated, infos))
    }

    /// Environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// UAVs per environment.
    #[getter]
    fn num_agents(&self) -> usize {
        self.cfg.num_agents
    }

    /// Floats per observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.slots[0].env.layout().len()
    }

    /// Worker threads stepping the environments.
    #[getter]
    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Every config field, defaults included.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        config::to_py(py, &self.cfg)
    }

    /// Lowest and highest value of each observation float, `(D,)` float32
    /// each.
    fn obs_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>) {
        let (low, high) =
            fmaac_core::sensors::bounds(self.slots[0].env.layout(), &fmaac_core::sensors::Scale::for_config(&self.cfg));
        (PyArray1::from_vec(py, low), PyArray1::from_vec(py, high))
    }

    /// Each environment's metrics so far (the current episode), as a list
    /// of dicts.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.slots.iter().map(|s| crate::convert::metrics(py, s.env.metrics())).collect()
    }

    fn __len__(&self) -> usize {
        self.slots.len()
    }

    /// Every environment's whole state, the base seed, and the arrays the
    /// last call returned, as bytes (`fmaac.VecEnv` pickles with it).
    fn _snapshot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let mut out = Vec::with_capacity(4096 * self.slots.len());
        out.extend_from_slice(VEC_MAGIC);
        out.extend_from_slice(&VEC_VERSION.to_le_bytes());
        out.extend_from_slice(&self.seed.to_le_bytes());
        out.push(u8::from(self.started));
        out.extend_from_slice(&(self.slots.len() as u64).to_le_bytes());
        for s in &self.slots {
            let env = s.env.snapshot();
            out.extend_from_slice(&s.episode.to_le_bytes());
            out.push(u8::from(s.pending_reset));
            out.extend_from_slice(&(env.len() as u64).to_le_bytes());
            out.extend_from_slice(&env);
        }
        let obs = self.obs.bind(py).readonly();
        let rewards = self.rewards.bind(py).readonly();
        let truncated = self.truncated.bind(py).readonly();
        let slice_err = |err: numpy::AsSliceError| PyValueError::new_err(err.to_string());
        obs.as_slice().map_err(slice_err)?.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
        rewards.as_slice().map_err(slice_err)?.iter().for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
        out.extend(truncated.as_slice().map_err(slice_err)?.iter().map(|&t| u8::from(t)));
        Ok(PyBytes::new(py, &out))
    }

    /// Replaces every environment's state with `_snapshot()`'s bytes, taken
    /// from a `VecEnv` of the same size and config.
    fn _restore(&mut self, py: Python<'_>, data: &[u8]) -> PyResult<()> {
        let err = |m: String| crate::SnapshotError::new_err(m);
        let mut r = Reader(data);
        if r.take(8).ok() != Some(VEC_MAGIC.as_slice()) {
            return Err(err("not an fmaac.VecEnv snapshot".into()));
        }
        let version = r.u32().map_err(err)?;
        if version != VEC_VERSION {
            return Err(err(format!("a VecEnv snapshot of format version {version}; this build reads {VEC_VERSION}")));
        }
        let seed = r.u64().map_err(err)?;
        let started = r.flag().map_err(err)?;
        let count = r.u64().map_err(err)?;
        if count != self.slots.len() as u64 {
            return Err(err(format!("a snapshot of {count} environments for a VecEnv of {}", self.slots.len())));
        }
        let mut slots = Vec::with_capacity(self.slots.len());
        for i in 0..self.slots.len() {
            let episode = r.u64().map_err(err)?;
            let pending_reset = r.flag().map_err(err)?;
            let len = usize::try_from(r.u64().map_err(err)?).map_err(|e| err(e.to_string()))?;
            let env = fmaac_core::Env::from_snapshot(r.take(len).map_err(err)?)
                .map_err(|e| err(format!("environment {i}: {e}")))?;
            if env.config() != &self.cfg {
                return Err(err(format!("environment {i} has another config than this VecEnv")));
            }
            slots.push(Slot { env, episode, pending_reset });
        }
        let obs = self.obs.bind(py).clone();
        let rewards = self.rewards.bind(py).clone();
        let truncated = self.truncated.bind(py).clone();
        let (mut obs_rw, mut rew_rw, mut trunc_rw) = (obs.readwrite(), rewards.readwrite(), truncated.readwrite());
        let slice_err = |e: numpy::AsSliceError| PyValueError::new_err(e.to_string());
        let (obs_flat, rew_flat, trunc_flat) = (
            obs_rw.as_slice_mut().map_err(slice_err)?,
            rew_rw.as_slice_mut().map_err(slice_err)?,
            trunc_rw.as_slice_mut().map_err(slice_err)?,
        );
        let floats = |r: &mut Reader<'_>, out: &mut [f32]| -> Result<(), String> {
            let bytes = r.take(out.len() * 4)?;
            for (o, b) in out.iter_mut().zip(bytes.chunks_exact(4)) {
                *o = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
            }
            Ok(())
        };
        let (mut obs_new, mut rew_new) = (vec![0.0; obs_flat.len()], vec![0.0; rew_flat.len()]);
        floats(&mut r, &mut obs_new).map_err(err)?;
        floats(&mut r, &mut rew_new).map_err(err)?;
        let trunc_new: Vec<bool> = r.take(trunc_flat.len()).map_err(err)?.iter().map(|&b| b != 0).collect();
        if !r.0.is_empty() {
            return Err(err(format!("{} bytes past the end of the snapshot", r.0.len())));
        }
        // Nothing is replaced until every part has been read.
        obs_flat.copy_from_slice(&obs_new);
        rew_flat.copy_from_slice(&rew_new);
        trunc_flat.copy_from_slice(&trunc_new);
        (self.slots, self.seed, self.started) = (slots, seed, started);
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "fmaac.VecEnv({} envs x {} UAVs, {} threads, seed {})",
            self.slots.len(),
            self.cfg.num_agents,
            self.pool.current_num_threads(),
            self.seed
        )
    }
}

impl VecEnv {
    /// The finished episodes' metrics as `(E,)` arrays (zero where `done`
    /// is false), under the names of `Env.metrics()`.
    fn episode_metrics<'py>(&self, py: Python<'py>, done: &[bool]) -> PyResult<Bound<'py, PyDict>> {
        let pick = |f: &dyn Fn(&fmaac_core::EpisodeMetrics) -> f64| -> Vec<f64> {
            self.slots.iter().zip(done).map(|(s, &d)| if d { f(s.env.metrics()) } else { 0.0 }).collect()
        };
        let d = PyDict::new(py);
        d.set_item("score", PyArray1::from_vec(py, pick(&|m| m.score() as f64)))?;
        d.set_item("small", PyArray1::from_vec(py, pick(&|m| m.small_delivered as f64)))?;
        d.set_item("big", PyArray1::from_vec(py, pick(&|m| m.big_delivered as f64)))?;
        d.set_item("movement", PyArray1::from_vec(py, pick(&|m| m.movement)))?;
        d.set_item("collisions", PyArray1::from_vec(py, pick(&|m| m.collisions as f64)))?;
        d.set_item("score_per_1000m", PyArray1::from_vec(py, pick(&|m| m.score_per_1000m() as f64)))?;
        d.set_item("mean_return", PyArray1::from_vec(py, pick(&|m| m.mean_return())))?;
        d.set_item("seed", PyArray1::from_vec(py, self.slots.iter().map(|s| s.env.seed()).collect::<Vec<u64>>()))?;
        Ok(d)
    }
}

/// The first bytes of a `VecEnv` snapshot, and its format version.
const VEC_MAGIC: &[u8; 8] = b"fmaacvec";
const VEC_VERSION: u32 = 1;

/// Reads a snapshot front to back; every read past its end is an error.
struct Reader<'a>(&'a [u8]);

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let (head, rest) = self.0.split_at_checked(n).ok_or("the VecEnv snapshot ends early")?;
        self.0 = rest;
        Ok(head)
    }

    fn u32(&mut self) -> Result<u32, String> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u64(&mut self) -> Result<u64, String> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Ok(u64::from_le_bytes(a))
    }

    fn flag(&mut self) -> Result<bool, String> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("a flag byte of {b}")),
        }
    }
}

/// The seed of episode `j` of environment `i` among `e`.
fn episode_seed(base: u64, i: u64, j: u64, e: u64) -> u64 {
    base.wrapping_add(i).wrapping_add(j.wrapping_mul(e))
}
