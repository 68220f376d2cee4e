//! Environment configs from Python: a dict of `EnvConfig` fields (missing
//! fields keep their defaults) plus keyword overrides.
//!
//! Each field is read on its own first, so a wrong type names its field
//! (serde's own message would only give a column), then the whole config
//! is validated by core, whose errors name the field too.

use fmaac_core::EnvConfig;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyString};
use serde_json::{Map, Value};

use crate::ConfigError;

/// The config that `config` (a dict or None) and `overrides` describe.
pub fn from_py(config: Option<&Bound<'_, PyAny>>, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<EnvConfig> {
    let mut fields = Map::new();
    if let Some(c) = config.filter(|c| !c.is_none()) {
        let dict = c.cast::<PyDict>().map_err(|_| {
            ConfigError::new_err(format!("config must be a dict of EnvConfig fields (or None), got {}", type_name(c)))
        })?;
        read_into(dict, &mut fields)?;
    }
    if let Some(o) = overrides {
        read_into(o, &mut fields)?;
    }
    from_fields(fields)
}

/// The config with these JSON fields over the defaults, validated.
pub fn from_fields(fields: Map<String, Value>) -> PyResult<EnvConfig> {
    for (key, value) in &fields {
        let one = Map::from_iter([(key.clone(), value.clone())]);
        if let Err(e) = serde_json::from_value::<EnvConfig>(Value::Object(one)) {
            return Err(ConfigError::new_err(format!("config field `{key}`: {}", plain(&e))));
        }
    }
    let cfg: EnvConfig = serde_json::from_value(Value::Object(fields))
        .map_err(|e| ConfigError::new_err(format!("invalid config: {}", plain(&e))))?;
    cfg.validate().map_err(|e| ConfigError::new_err(e.to_string()))?;
    Ok(cfg)
}

/// A config as a Python dict (every field, defaults included).
pub fn to_py<'py>(py: Python<'py>, cfg: &EnvConfig) -> PyResult<Bound<'py, PyAny>> {
    crate::convert::json_to_py(py, &serde_json::to_value(cfg).map_err(|e| ConfigError::new_err(e.to_string()))?)
}

fn read_into(dict: &Bound<'_, PyDict>, fields: &mut Map<String, Value>) -> PyResult<()> {
    for (k, v) in dict.iter() {
        let key: String = k
            .extract()
            .map_err(|_| ConfigError::new_err(format!("config keys must be strings, got {}", type_name(&k))))?;
        let value = scalar(&v).ok_or_else(|| {
            ConfigError::new_err(format!("config field `{key}`: unsupported value of type {}", type_name(&v)))
        })?;
        fields.insert(key, value);
    }
    Ok(())
}

/// A config value: None, a bool, an integer (NumPy's too), a float or a
/// string.
fn scalar(v: &Bound<'_, PyAny>) -> Option<Value> {
    if v.is_none() {
        return Some(Value::Null);
    }
    if v.is_instance_of::<PyBool>() {
        return v.extract::<bool>().ok().map(Value::Bool);
    }
    if v.is_instance_of::<PyInt>() || v.hasattr("__index__").unwrap_or(false) && !v.is_instance_of::<PyFloat>() {
        if let Ok(i) = v.extract::<i64>() {
            return Some(Value::from(i));
        }
        if let Ok(u) = v.extract::<u64>() {
            return Some(Value::from(u));
        }
        return None;
    }
    if v.is_instance_of::<PyString>() {
        return v.extract::<String>().ok().map(Value::String);
    }
    let f = v.extract::<f64>().ok()?;
    serde_json::Number::from_f64(f).map(Value::Number)
}

fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
}

/// serde's message without its " at line 1 column N" (there is no file).
fn plain(e: &serde_json::Error) -> String {
    let s = e.to_string();
    match s.find(" at line ") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}
