//! `fmaac._fmaac`: the environment, a batched environment and the policies
//! of `fmaac-core`, and the learners of `fmaac-learn`, for Python.
//!
//! The PettingZoo and Gymnasium adapters are plain Python in
//! `python/fmaac/`; this module holds what must be fast or exact: stepping
//! (with the GIL released), the observation bounds, the top-down picture,
//! policy files read by the same code the trainer and the browser use,
//! and training runs written by the same code as `trainer train`'s.
//! Every error on user input is a Python exception; nothing here panics on
//! it.

mod actions;
mod config;
mod convert;
mod env;
mod policy;
mod render;
mod train;
mod vec_env;

use pyo3::prelude::*;

pyo3::create_exception!(
    fmaac,
    ConfigError,
    pyo3::exceptions::PyValueError,
    "An environment config that cannot run; the message names the field."
);
pyo3::create_exception!(
    fmaac,
    PolicyFileError,
    pyo3::exceptions::PyValueError,
    "A policy file that cannot be read or does not fit the environment; the message says why."
);

pyo3::create_exception!(
    fmaac,
    SnapshotError,
    pyo3::exceptions::PyValueError,
    "Bytes that are not an environment snapshot this build can restore (pickle, copy, from_snapshot); the message says why."
);

/// What this build of the module was compiled for: its version, whether it
/// assumes AVX2 (wheels must not), and its pointer width.
#[pyfunction]
fn build_info(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    d.set_item("version", env!("CARGO_PKG_VERSION"))?;
    d.set_item("avx2", cfg!(target_feature = "avx2"))?;
    d.set_item("fma", cfg!(target_feature = "fma"))?;
    d.set_item("target_arch", std::env::consts::ARCH)?;
    d.set_item("debug_assertions", cfg!(debug_assertions))?;
    Ok(d)
}

/// The fmaac environment and policies, implemented in Rust.
#[pymodule]
mod _fmaac {
    #[pymodule_export]
    use super::{ConfigError, PolicyFileError, SnapshotError, build_info};
    #[pymodule_export]
    use crate::env::Env;
    #[pymodule_export]
    use crate::policy::{PlannerPolicy, Policy, RandomPolicy};
    #[pymodule_export]
    use crate::train::{resolve_config, train};
    #[pymodule_export]
    use crate::vec_env::VecEnv;
    #[pymodule_export]
    const NUM_ACTIONS: usize = fmaac_core::Action::COUNT;
}
