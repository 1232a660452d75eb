//! Settings from Python: `None`, a dict, or the path of a TOML file, layered over defaults.

use std::path::PathBuf;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;

/// The settings `value` as JSON: `None` is an empty table, a dict is taken as is, a `str` or
/// `os.PathLike` is read as a TOML file.
pub fn settings_json(what: &str, value: Option<&Bound<'_, PyAny>>) -> PyResult<Value> {
    let Some(value) = value.filter(|v| !v.is_none()) else {
        return Ok(Value::Object(Default::default()));
    };
    if let Ok(dict) = value.cast::<PyDict>() {
        return pythonize::depythonize::<Value>(dict.as_any())
            .map_err(|e| PyValueError::new_err(format!("{what}: {e}")));
    }
    let path: PathBuf = if value.is_instance_of::<PyString>() || value.hasattr("__fspath__")? {
        value.extract()?
    } else {
        return Err(PyValueError::new_err(format!(
            "{what}: expected None, a dict or the path of a TOML file"
        )));
    };
    let text = std::fs::read_to_string(&path).map_err(|e| {
        PyValueError::new_err(format!("{what}: cannot read {}: {e}", path.display()))
    })?;
    toml::from_str::<Value>(&text)
        .map_err(|e| PyValueError::new_err(format!("{what}: {}: {e}", path.display())))
}

/// Overlays `overrides` onto `base`: tables merge key by key, anything else replaces.
pub fn merge(base: &mut Value, overrides: Value) {
    match (base, overrides) {
        (Value::Object(base), Value::Object(overrides)) => {
            for (key, value) in overrides {
                match base.get_mut(&key) {
                    Some(slot) => merge(slot, value),
                    None => {
                        base.insert(key, value);
                    }
                }
            }
        }
        (slot, value) => *slot = value,
    }
}

/// `defaults` with `overrides` laid over it, read back as `T` (errors name the key and its
/// path, e.g. `habitat_start.yaw_rad`).
pub fn layered<T: Serialize + DeserializeOwned>(
    what: &str,
    defaults: &T,
    overrides: Value,
) -> PyResult<T> {
    let mut value = serde_json::to_value(defaults)
        .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
    merge(&mut value, overrides);
    serde_path_to_error::deserialize(value)
        .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))
}

/// Removes and returns the table `key` of a settings object (empty when absent).
pub fn take_table(value: &mut Value, key: &str) -> Value {
    match value {
        Value::Object(map) => map
            .remove(key)
            .unwrap_or_else(|| Value::Object(Default::default())),
        _ => Value::Object(Default::default()),
    }
}
