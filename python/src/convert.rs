//! Rust values as Python objects: JSON-like data, episode metrics, and
//! observation arrays.

use fmaac_core::EpisodeMetrics;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde_json::Value;

/// Any refusal of a call's arguments (a step's actions, an observation
/// batch, a policy that cannot act) as Python's `ValueError`, in the
/// error's own words.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyValueError::new_err(e.to_string())
}

/// A JSON value as the Python object `json.loads` would give.
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_bound_py_any(py)?,
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_bound_py_any(py)?,
            (None, Some(u)) => u.into_bound_py_any(py)?,
            _ => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)?,
        },
        Value::String(s) => s.into_bound_py_any(py)?,
        Value::Array(a) => {
            let items = a.iter().map(|x| json_to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// An episode's metrics under the names the paper and `trainer eval` use:
/// score, small, big, movement (m), collisions, score_per_1000m, steps,
/// and per UAV: returns, pickups, drops.
pub fn metrics<'py>(py: Python<'py>, m: &EpisodeMetrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("score", m.score() as f64)?;
    d.set_item("small", m.small_delivered)?;
    d.set_item("big", m.big_delivered)?;
    d.set_item("movement", m.movement)?;
    d.set_item("collisions", m.collisions)?;
    d.set_item("score_per_1000m", m.score_per_1000m() as f64)?;
    d.set_item("steps", m.steps)?;
    d.set_item("returns", PyArray1::from_slice(py, &m.returns))?;
    d.set_item("pickups", PyArray1::from_slice(py, &m.pickups))?;
    d.set_item("drops", PyArray1::from_slice(py, &m.drops))?;
    Ok(d)
}

/// A fresh float32 array of `shape` holding `data` (row-major).
pub fn array<'py>(py: Python<'py>, data: &[f32], shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_slice(py, data).reshape(shape)?.into_any())
}
