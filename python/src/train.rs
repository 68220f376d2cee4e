//! `fmaac.train`: the Rust learners from Python. A run trains through
//! [`fmaac_learn::folder::train`], the code behind `trainer train`, so the
//! same config and seed give the same run folder (config, metrics log,
//! checkpoints, policy file) from either.
//!
//! The run plays on its own thread with the GIL released. The calling
//! (main) thread wakes every 50 ms to let Python handle signals: Ctrl-C
//! asks the run to stop after its current batch, which writes a checkpoint
//! first, and then raises `KeyboardInterrupt`; `resume=True` continues.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use burn::tensor::Device;
use fmaac_learn::folder::{BatchView, Flow, Watch};
use fmaac_learn::{Algo, TrainConfig, config_file};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// What the run's thread shares with the waiting caller.
struct PyWatch<'a> {
    /// Set by the caller on Ctrl-C.
    stop: &'a AtomicBool,
    /// Called after each batch with the batch as JSON.
    callback: Option<Py<PyAny>>,
    /// The callback's exception, which stops the run.
    error: Option<PyErr>,
}

impl Watch for PyWatch<'_> {
    fn batch(&mut self, v: &BatchView<'_>) -> Flow {
        if let Some(cb) = &self.callback {
            let json = serde_json::json!({
                "episodes": v.progress.episodes,
                "total": v.episodes,
                "env_steps": v.progress.env_steps,
                "updates": v.progress.updates,
                "wall_seconds": v.progress.wall_seconds,
                "env_steps_per_sec": v.env_steps_per_sec,
                "recent_mean_reward": v.recent_mean_reward,
                "records": v.records,
            });
            if let Err(e) = Python::attach(|py| cb.call1(py, (json.to_string(),))) {
                self.error = Some(e);
                return Flow::Stop;
            }
        }
        if self.stop.load(Ordering::SeqCst) { Flow::Stop } else { Flow::Continue }
    }
}

/// A learner by its `trainer train --algo` name.
fn algo_of(name: &str) -> PyResult<Algo> {
    Algo::from_name(name).map_err(|e| PyValueError::new_err(format!("algo {e}")))
}

/// The resolved config of a run, as `trainer train --algo A --config C
/// --set K=V ... --seed S --episodes E` resolves it, as TOML.
#[pyfunction]
#[pyo3(signature = (algo = None, config = "default", set = Vec::new(), seed = None, episodes = None))]
pub fn resolve_config(
    algo: Option<&str>,
    config: &str,
    set: Vec<String>,
    seed: Option<u64>,
    episodes: Option<u64>,
) -> PyResult<String> {
    let cfg = resolve(algo, config, &set, seed, episodes)?;
    config_file::to_toml(&cfg).map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))
}

fn resolve(
    algo: Option<&str>,
    config: &str,
    set: &[String],
    seed: Option<u64>,
    episodes: Option<u64>,
) -> PyResult<TrainConfig> {
    let algo = algo.map(algo_of).transpose()?;
    let mut cfg = config_file::resolve(algo, config, set).map_err(|e| crate::ConfigError::new_err(format!("{e:#}")))?;
    if let Some(s) = seed {
        cfg.seed = s;
    }
    if let Some(e) = episodes {
        cfg.episodes = e;
    }
    cfg.validate().map_err(|e| crate::ConfigError::new_err(format!("{e:#}")))?;
    Ok(cfg)
}

/// Trains the run of `config` (see [`resolve_config`]) in the folder
/// `out` (default `runs/ALGO-sSEED`, as `trainer train`'s), or continues
/// the run there with `resume` (its own config; only `episodes` may change
/// its budget). `callback(json)` is called after
/// every batch of episodes. Returns the run's summary as a dict.
#[pyfunction]
#[pyo3(signature = (out = None, algo = None, config = "default", set = Vec::new(), seed = None, episodes = None, resume = false, callback = None))]
#[allow(clippy::too_many_arguments)]
pub fn train<'py>(
    py: Python<'py>,
    out: Option<PathBuf>,
    algo: Option<&str>,
    config: &str,
    set: Vec<String>,
    seed: Option<u64>,
    episodes: Option<u64>,
    resume: bool,
    callback: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    // On resume the folder's config is the run's; this one only has to
    // be valid (and `episodes` is the new budget).
    let fresh = resolve(algo, config, &set, seed, episodes)?;
    let out = out.unwrap_or_else(|| format!("runs/{}-s{}", fresh.algo.name(), fresh.seed).into());
    let stop = AtomicBool::new(false);
    let mut watch = PyWatch { stop: &stop, callback, error: None };
    let mut interrupt: Option<PyErr> = None;
    let result = py.detach(|| {
        std::thread::scope(|s| {
            let run = s.spawn(|| {
                let budget = resume.then_some(episodes).flatten();
                fmaac_learn::folder::train(&out, fresh, budget, resume, &Device::flex(), &mut watch)
            });
            while !run.is_finished() {
                std::thread::sleep(Duration::from_millis(50));
                if interrupt.is_none()
                    && let Err(e) = Python::attach(|py| py.check_signals())
                {
                    interrupt = Some(e);
                    stop.store(true, Ordering::SeqCst);
                }
            }
            run.join()
        })
    });
    let summary = match result {
        Ok(r) => r.map_err(|e| PyRuntimeError::new_err(format!("{e:#}")))?,
        Err(_) => return Err(PyRuntimeError::new_err("the training thread panicked")),
    };
    if let Some(e) = watch.error.take().or(interrupt) {
        return Err(e);
    }
    let json = serde_json::to_value(&summary).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    crate::convert::json_to_py(py, &json)?.cast_into::<PyDict>().map_err(|e| PyRuntimeError::new_err(e.to_string()))
}
