//! Config files from Python: the TOML file `train` reads, `[env]` keys overridden by keyword
//! arguments, through `dual_arm_env::config_file` (the one loader); its errors as `ConfigError`
//! with the whole cause chain, as `train` prints it (`report::error_chain`).

use std::path::Path;
use std::sync::Arc;

use dual_arm_env::DualArmRobot;
use dual_arm_env::config_file::{self, ConfigFile};
use dual_arm_env::report::error_chain;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

pyo3::create_exception!(
    _core,
    ConfigError,
    PyValueError,
    "A config file (or an override) that cannot be used; the message names the file and key."
);

/// A Python value as a TOML value (overrides of `[env]` keys); NumPy scalars count as numbers.
fn to_toml(key: &str, value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    // bool before int: Python's bool is an int.
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
    }
    let not_a_float = !value.is_instance_of::<PyFloat>();
    if value.is_instance_of::<PyInt>() || (not_a_float && value.hasattr("__index__")?) {
        let i = value.call_method0("__index__")?;
        return i.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            ConfigError::new_err(format!(
                "override env.{key} = {i}: does not fit a 64-bit integer"
            ))
        });
    }
    if value.is_instance_of::<PyFloat>() || value.hasattr("__float__")? {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items = value
            .try_iter()?
            .map(|item| to_toml(key, &item?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            let v = to_toml(&format!("{key}.{k}"), &v)?;
            table.insert(k, v);
        }
        return Ok(toml::Value::Table(table));
    }
    Err(ConfigError::new_err(format!(
        "override env.{key}: {} is not a TOML value (bool, int, float, str, list or dict)",
        value.get_type().name()?
    )))
}

/// Merges `value` into `table[key]`: tables key by key (so `curriculum={"range_start": 0.9}`
/// keeps the other curriculum keys), anything else replaced.
fn merge(table: &mut toml::Table, key: &str, value: toml::Value) {
    match (table.get_mut(key), value) {
        (Some(toml::Value::Table(old)), toml::Value::Table(new)) => {
            for (k, v) in new {
                merge(old, &k, v);
            }
        }
        (_, value) => {
            table.insert(key.to_string(), value);
        }
    }
}

/// The config file at `path` through the one loader, then `overrides` applied to its `[env]`
/// table and `num_envs` set; also returns the robot. The file is checked as written first, so its
/// errors are word for word `train`'s; an override's error says it came from an override.
pub fn load(
    path: &str,
    overrides: Option<&Bound<'_, PyDict>>,
    num_envs: Option<usize>,
) -> PyResult<(ConfigFile, Arc<DualArmRobot>)> {
    let path = Path::new(path);
    let err = |e: config_file::ConfigFileError| ConfigError::new_err(error_chain(&e));
    let text = config_file::read(path).map_err(err)?;
    let (mut file, robot) = ConfigFile::from_toml_str(&text, path).map_err(err)?;
    let from_overrides = |e: &dyn std::fmt::Display| {
        ConfigError::new_err(format!(
            "config {}: keyword overrides of [env]: {e}",
            path.display()
        ))
    };
    if let Some(d) = overrides.filter(|d| !d.is_empty()) {
        let toml::Value::Table(mut env) =
            toml::Value::try_from(&file.env).map_err(|e| from_overrides(&e))?
        else {
            unreachable!("EnvConfig serialises as a table")
        };
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            let v = to_toml(&k, &v)?;
            merge(&mut env, &k, v);
        }
        file.env = toml::Value::Table(env)
            .try_into()
            .map_err(|e| from_overrides(&e))?;
    }
    if let Some(n) = num_envs {
        file.env.num_envs = n;
    }
    file.env.validate().map_err(|e| from_overrides(&e))?;
    Ok((file, Arc::new(robot)))
}
