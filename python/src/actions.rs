//! Reading actions from Python: integer arrays (or anything NumPy turns
//! into one) of an exact shape, each value one of the 7 actions.

use fmaac_core::Action;
use numpy::{PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The actions' names in index order, for error messages.
const NAMES: &str = "0 hover, 1 forward (+z), 2 backward (-z), 3 right (+x), 4 left (-x), 5 up, 6 down";

/// Fills `out` (the product of `shape` actions, row-major) from `actions`.
/// `what` names the axes for messages, e.g. `["env", "UAV"]`.
pub fn read(actions: &Bound<'_, PyAny>, shape: &[usize], what: &[&str], out: &mut [Action]) -> PyResult<()> {
    let py = actions.py();
    let owned;
    let array = match actions.cast::<PyArrayDyn<i64>>() {
        Ok(a) => a,
        Err(_) => {
            let np = py.import("numpy")?;
            let any = np.call_method1("asarray", (actions,))?;
            let untyped = any.cast::<PyUntypedArray>()?;
            let kind = untyped.dtype().kind();
            if kind != b'i' && kind != b'u' {
                return Err(PyValueError::new_err(format!(
                    "actions must be integers ({NAMES}), got an array of dtype {}",
                    untyped.dtype()
                )));
            }
            owned = any.call_method1("astype", ("int64",))?.cast_into::<PyArrayDyn<i64>>()?;
            &owned
        }
    };
    if array.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "actions must have shape {} ({}), got {}",
            tuple(shape),
            what.join(", "),
            tuple(array.shape())
        )));
    }
    let view = array.readonly();
    let values = view.as_array();
    let fits = |a: i64| (0..Action::COUNT as i64).contains(&a);
    if let Some(flat) = values.as_slice().filter(|f| f.iter().all(|&a| fits(a))) {
        // The common case: a contiguous array of valid actions.
        for (slot, &a) in out.iter_mut().zip(flat) {
            *slot = Action::ALL[a as usize];
        }
        return Ok(());
    }
    for (i, (slot, &a)) in out.iter_mut().zip(values.iter()).enumerate() {
        *slot = usize::try_from(a).ok().and_then(Action::from_index).ok_or_else(|| {
            PyValueError::new_err(format!("action {a} at {} is not one of {NAMES}", position(i, shape, what)))
        })?;
    }
    Ok(())
}

fn tuple(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// "env 3, UAV 2" for flat index `i` of an array of `shape`.
fn position(mut i: usize, shape: &[usize], what: &[&str]) -> String {
    let mut parts = Vec::with_capacity(shape.len());
    for (d, name) in shape.iter().zip(what).rev() {
        parts.push(format!("{name} {}", i % d.max(&1)));
        i /= d.max(&1);
    }
    parts.reverse();
    parts.join(", ")
}
