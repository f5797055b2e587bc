//! Config files from Python: the TOML file `train` reads, `[env]` keys overridden by keyword
//! arguments, through `dual_arm_env::config_file` (the one loader); its errors as `ConfigError`
//! with the whole cause chain, as `train` prints it.

use std::path::Path;
use std::sync::Arc;

use dual_arm_env::DualArmRobot;
use dual_arm_env::config_file::{self, ConfigFile};
use dual_arm_env::observation::ObservationSpec;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

pyo3::create_exception!(
    _core,
    ConfigError,
    PyValueError,
    "A config file (or an override) that cannot be used; the message names the file and key."
);

/// A Python value as a TOML value (overrides of `[env]` keys).
fn to_toml(key: &str, value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    // bool before int: Python's bool is an int.
    if let Ok(b) = value.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(value.extract()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(toml::Value::String(s.extract::<String>()?));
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

/// The config file at `path` with `overrides` applied to its `[env]` table, through the one
/// loader; also returns the robot.
pub fn load(
    path: &str,
    overrides: Option<&Bound<'_, PyDict>>,
    num_envs: Option<usize>,
) -> PyResult<(ConfigFile, Arc<DualArmRobot>)> {
    let path = Path::new(path);
    let err = |e: config_file::ConfigFileError| ConfigError::new_err(with_causes(&e));
    let text = config_file::read(path).map_err(err)?;
    let mut env_overrides = toml::Table::new();
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            let v = to_toml(&k, &v)?;
            env_overrides.insert(k, v);
        }
    }
    if let Some(n) = num_envs {
        let n = i64::try_from(n).map_err(|_| ConfigError::new_err("num_envs is too large"))?;
        env_overrides.insert("num_envs".to_string(), toml::Value::Integer(n));
    }
    // Without overrides the file's own text is parsed, so errors are word for word `train`'s.
    let file = if env_overrides.is_empty() {
        ConfigFile::from_toml_str(&text, path)
    } else {
        let mut table: toml::Table = toml::from_str(&text)
            .map_err(|e| err(config_file::ConfigFileError::parse(path, &e)))?;
        let env = table
            .entry("env")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let toml::Value::Table(env) = env else {
            return Err(ConfigError::new_err(format!(
                "config {}: env is not a table",
                path.display()
            )));
        };
        for (k, v) in env_overrides {
            merge(env, &k, v);
        }
        let text = toml::to_string(&table).map_err(|e| {
            ConfigError::new_err(format!("config {}: overrides: {e}", path.display()))
        })?;
        ConfigFile::from_toml_str(&text, path)
    }
    .map_err(err)?;
    let robot = file.load_robot().map_err(err)?;
    Ok((file, Arc::new(robot)))
}

/// An error's message followed by its causes' (e.g. the TOML parser's line and key behind "invalid
/// TOML"), as `train` prints them.
pub fn with_causes(e: &dyn std::error::Error) -> String {
    let mut message = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        // thiserror's `{source}` already shows the first cause in most messages.
        let text = s.to_string();
        if !message.ends_with(&text) {
            message.push_str(&format!(": {text}"));
        }
        source = s.source();
    }
    message
}

/// Fails like any other bad input of the module (for the tests of the exception path).
#[pyfunction]
pub fn load_config<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let (file, robot) = load(path, None, None)?;
    let d = PyDict::new(py);
    d.set_item("role_map", file.robot.role_map.display().to_string())?;
    d.set_item("robot", robot.name.clone())?;
    d.set_item("num_envs", file.env.num_envs)?;
    d.set_item("max_steps", file.env.max_steps)?;
    d.set_item("obs_dim", ObservationSpec::new(file.env.observation).dim())?;
    Ok(d)
}
