//! `dual_arm_env._core`: the Rust environment for Python. A thin layer: configs load through
//! `dual_arm_env::config_file` (the loader `train` uses), steps run `DualArmEnv` / `VecEnv`
//! unchanged, and every Rust error comes back as a Python exception carrying its message.
//! The PettingZoo and Gymnasium faces are in `dual_arm_env/__init__.py`.

mod render;

use std::path::Path;
use std::sync::Arc;

use dual_arm_env::config::EnvConfig;
use dual_arm_env::config_file::{self, ConfigFile};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::{ArmStep, DualArmEnv, StepResult};
use dual_arm_env::observation::ObservationSpec;
use dual_arm_env::vec_env::{self, VecEnv as RustVecEnv};
use dual_arm_env::{ArmSide, DualArmRobot};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

pyo3::create_exception!(
    _core,
    ConfigError,
    PyValueError,
    "A config file (or an override) that cannot be used; the message names the file and key."
);

const SIDES: [ArmSide; 2] = [ArmSide::Right, ArmSide::Left];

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
fn load(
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
fn with_causes(e: &dyn std::error::Error) -> String {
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

fn env_error(e: dual_arm_env::env::EnvError) -> PyErr {
    match e {
        dual_arm_env::env::EnvError::NonFiniteAction { .. } => PyValueError::new_err(e.to_string()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Checks an action array's shape and finiteness; the error names the expected shape.
fn actions_of(shape: &[usize], expected: &[usize], values: &[f32]) -> PyResult<Vec<[[f32; 8]; 2]>> {
    if shape != expected {
        return Err(PyValueError::new_err(format!(
            "actions have shape {shape:?}, expected {expected:?} float32 (index 0 = right, 1 = left; 8 = Δp 3, Δq 4, Δφ 1)"
        )));
    }
    Ok(values
        .chunks_exact(16)
        .map(|c| std::array::from_fn(|a| std::array::from_fn(|k| c[8 * a + k])))
        .collect())
}

/// The layout facts both classes expose.
fn spec_dict<'py>(py: Python<'py>, spec: &ObservationSpec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "names",
        spec.slots
            .iter()
            .map(|s| s.name.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item("low", spec.slots.iter().map(|s| s.min).collect::<Vec<_>>())?;
    d.set_item("high", spec.slots.iter().map(|s| s.max).collect::<Vec<_>>())?;
    Ok(d)
}

fn curriculum_dict<'py>(py: Python<'py>, c: &Curriculum) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("pos_tolerance_m", c.pos_tolerance_m)?;
    d.set_item("quat_tolerance", c.quat_tolerance)?;
    d.set_item("range", c.range)?;
    d.set_item("rounds_completed", c.rounds_completed)?;
    Ok(d)
}

fn events_row(a: &ArmStep) -> [bool; 4] {
    let e = a.events;
    [e.self_collision, e.joint_limit, e.reach, e.singularity]
}

fn arm(r: &StepResult, i: usize) -> &ArmStep {
    r.arm(SIDES[i])
}

/// One dual-arm environment with its own curriculum (PettingZoo's per-env path).
#[pyclass(module = "dual_arm_env._core")]
struct Env {
    env: DualArmEnv,
    curriculum: Curriculum,
    config: EnvConfig,
    robot: Arc<DualArmRobot>,
}

#[pymethods]
impl Env {
    /// `Env(config, seed, overrides)`: the same environment as environment 0 of a Rust `VecEnv`
    /// built from this config and seed.
    #[new]
    #[pyo3(signature = (config, seed = 0, overrides = None))]
    fn new(config: &str, seed: u64, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let (file, robot) = load(config, overrides, None)?;
        let curriculum = Curriculum::new(file.env.curriculum);
        let env = DualArmEnv::new(
            Arc::clone(&robot),
            &file.env,
            vec_env::env_seed(seed, 0),
            curriculum.range,
        )
        .map_err(env_error)?;
        Ok(Self {
            env,
            curriculum,
            config: file.env,
            robot,
        })
    }

    /// Starts a new round. With a seed, the environment and its curriculum start over from it.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        match seed {
            Some(seed) => {
                self.curriculum = Curriculum::new(self.config.curriculum);
                self.env = DualArmEnv::new(
                    Arc::clone(&self.robot),
                    &self.config,
                    vec_env::env_seed(seed, 0),
                    self.curriculum.range,
                )
                .map_err(env_error)?;
            }
            None => self.env.reset(self.curriculum.range).map_err(env_error)?,
        }
        Ok(self.observations(py))
    }

    /// Both arms' observations, shape (2, obs_dim).
    fn observations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let d = self.env.spec().dim();
        let mut out = Array2::<f32>::zeros((2, d));
        for (i, side) in SIDES.into_iter().enumerate() {
            out.row_mut(i)
                .as_slice_mut()
                .expect("row-major")
                .copy_from_slice(self.env.observation(side));
        }
        out.into_pyarray(py)
    }

    /// One 8 ms cycle. `actions` (2, 8) float32. Returns a dict of arrays: observations (2, d),
    /// rewards, terminated, truncated, active, held, pos_error_m, quat_error (2,), events (2, 4)
    /// and the round's `round_ended`, `round_succeeded`. A round that succeeded advances the
    /// curriculum; the next round starts at `reset`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let view = actions.as_array();
        let values = view.iter().copied().collect::<Vec<f32>>();
        let actions = actions_of(view.shape(), &[2, 8], &values)?;
        let r = self
            .env
            .step(&actions[0], &self.curriculum)
            .map_err(env_error)?;
        if r.round_succeeded {
            self.curriculum.advance();
        }
        let d = self.env.spec().dim();
        let mut obs = Array2::<f32>::zeros((2, d));
        for i in 0..2 {
            obs.row_mut(i)
                .as_slice_mut()
                .expect("row-major")
                .copy_from_slice(&arm(&r, i).observation[..d]);
        }
        let per_arm_f32 = |f: fn(&ArmStep) -> f32| Array1::from_iter((0..2).map(|i| f(arm(&r, i))));
        let per_arm_f64 = |f: fn(&ArmStep) -> f64| Array1::from_iter((0..2).map(|i| f(arm(&r, i))));
        let per_arm_bool =
            |f: fn(&ArmStep) -> bool| Array1::from_iter((0..2).map(|i| f(arm(&r, i))));
        let events = Array2::from_shape_fn((2, 4), |(i, k)| events_row(arm(&r, i))[k]);
        let out = PyDict::new(py);
        out.set_item("observations", obs.into_pyarray(py))?;
        out.set_item("rewards", per_arm_f32(|a| a.reward).into_pyarray(py))?;
        out.set_item(
            "terminated",
            per_arm_bool(|a| a.terminated).into_pyarray(py),
        )?;
        out.set_item("truncated", per_arm_bool(|a| a.truncated).into_pyarray(py))?;
        out.set_item("active", per_arm_bool(|a| a.active).into_pyarray(py))?;
        out.set_item("held", per_arm_bool(|a| a.held).into_pyarray(py))?;
        out.set_item(
            "pos_error_m",
            per_arm_f64(|a| a.pos_error_m).into_pyarray(py),
        )?;
        out.set_item("quat_error", per_arm_f64(|a| a.quat_error).into_pyarray(py))?;
        out.set_item("events", events.into_pyarray(py))?;
        out.set_item("round_ended", r.round_ended)?;
        out.set_item("round_succeeded", r.round_succeeded)?;
        Ok(out)
    }

    /// Current curriculum values.
    fn curriculum<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        curriculum_dict(py, &self.curriculum)
    }

    /// Observation slot names and documented bounds.
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        spec_dict(py, self.env.spec())
    }

    /// Rounds are truncated after this many cycles.
    #[getter]
    fn max_steps(&self) -> usize {
        self.config.max_steps
    }

    /// Both arms' errors to their targets: (pos_error_m, quat_error) per arm, shape (2, 2).
    fn errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        Array2::from_shape_fn((2, 2), |(i, k)| {
            let side = SIDES[i];
            if k == 0 {
                self.env.pos_error_m(side)
            } else {
                self.env.quat_error(side)
            }
        })
        .into_pyarray(py)
    }

    /// A top view (x–y) and a front view (y–z) of the body, both arms' capsules and their
    /// targets, side by side: (height, 2 · height, 3) uint8.
    #[pyo3(signature = (height = 256))]
    fn render<'py>(&self, py: Python<'py>, height: usize) -> PyResult<Bound<'py, PyArray3<u8>>> {
        if !(32..=4096).contains(&height) {
            return Err(PyValueError::new_err(format!(
                "render height {height}: must be 32…4096 pixels"
            )));
        }
        let image = render::render(&self.env, height);
        Ok(image.into_pyarray(py))
    }
}

/// `num_envs` environments sharing one curriculum, stepped as one (the Rust `VecEnv`): ended
/// rounds reset automatically, arrays in and out, the GIL released while Rust runs.
#[pyclass(module = "dual_arm_env._core")]
struct VecEnv {
    inner: RustVecEnv,
    config: EnvConfig,
    robot: Arc<DualArmRobot>,
    actions: Vec<[[f32; 8]; 2]>,
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (num_envs, config, seed = 0, overrides = None))]
    fn new(
        num_envs: usize,
        config: &str,
        seed: u64,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (file, robot) = load(config, overrides, Some(num_envs))?;
        let inner = RustVecEnv::new(Arc::clone(&robot), &file.env, seed).map_err(env_error)?;
        Ok(Self {
            inner,
            actions: vec![[[0.0; 8]; 2]; num_envs],
            config: file.env,
            robot,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.envs()[0].spec().dim()
    }

    /// Starts every environment and the curriculum over from `seed`; observations (n, 2, d).
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray3<f32>>> {
        self.inner =
            RustVecEnv::new(Arc::clone(&self.robot), &self.config, seed).map_err(env_error)?;
        Ok(self.observations(py))
    }

    /// Current observations, (n, 2, d).
    fn observations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f32>> {
        let d = self.obs_dim();
        let mut out = Array3::<f32>::zeros((self.inner.len(), 2, d));
        for (e, env) in self.inner.envs().iter().enumerate() {
            for (i, side) in SIDES.into_iter().enumerate() {
                for (k, v) in env.observation(side).iter().enumerate() {
                    out[(e, i, k)] = *v;
                }
            }
        }
        out.into_pyarray(py)
    }

    /// One cycle of every environment. `actions` (n, 2, 8) float32. Returns (observations
    /// (n, 2, d) — the next round's where a round ended —, rewards (n, 2), terminations (n, 2),
    /// truncations (n, 2), events (n, 2, 4), final_observations (n, 2, d) — each arm's s′ —,
    /// active (n, 2), held (n, 2), round_ended (n,)).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray3<'py, f32>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.inner.len();
        let view = actions.as_array();
        let shape = view.shape().to_vec();
        if shape != [n, 2, 8] {
            return Err(PyValueError::new_err(format!(
                "actions have shape {shape:?}, expected {:?} float32 (index 0 = right, 1 = left; 8 = Δp 3, Δq 4, Δφ 1)",
                [n, 2, 8]
            )));
        }
        for ((e, i, k), v) in view.indexed_iter() {
            self.actions[e][i][k] = *v;
        }
        let inner = &mut self.inner;
        let acts = &self.actions;
        let results: Vec<StepResult> = py
            .detach(|| {
                inner
                    .step(acts)
                    .map(|r| r.iter().flatten().copied().collect())
            })
            .map_err(env_error)?;
        let d = self.inner.envs()[0].spec().dim();
        let mut final_obs = Array3::<f32>::zeros((n, 2, d));
        let mut rewards = Array2::<f32>::zeros((n, 2));
        let mut terminations = Array2::from_elem((n, 2), false);
        let mut truncations = Array2::from_elem((n, 2), false);
        let mut active = Array2::from_elem((n, 2), false);
        let mut held = Array2::from_elem((n, 2), false);
        let mut events = Array3::from_elem((n, 2, 4), false);
        let mut ended = Array1::from_elem(n, false);
        for (e, r) in results.iter().enumerate() {
            ended[e] = r.round_ended;
            for i in 0..2 {
                let a = arm(r, i);
                for k in 0..d {
                    final_obs[(e, i, k)] = a.observation[k];
                }
                rewards[(e, i)] = a.reward;
                terminations[(e, i)] = a.terminated;
                truncations[(e, i)] = a.truncated;
                active[(e, i)] = a.active;
                held[(e, i)] = a.held;
                for (k, v) in events_row(a).into_iter().enumerate() {
                    events[(e, i, k)] = v;
                }
            }
        }
        let obs = self.observations(py);
        PyTuple::new(
            py,
            [
                obs.into_any(),
                rewards.into_pyarray(py).into_any(),
                terminations.into_pyarray(py).into_any(),
                truncations.into_pyarray(py).into_any(),
                events.into_pyarray(py).into_any(),
                final_obs.into_pyarray(py).into_any(),
                active.into_pyarray(py).into_any(),
                held.into_pyarray(py).into_any(),
                ended.into_pyarray(py).into_any(),
            ],
        )
    }

    /// The shared curriculum's values.
    fn curriculum<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        curriculum_dict(py, self.inner.curriculum())
    }

    /// Observation slot names and documented bounds.
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        spec_dict(py, self.inner.envs()[0].spec())
    }
}

/// Fails like any other bad input of the module (for the tests of the exception path).
#[pyfunction]
fn load_config<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let (file, robot) = load(path, None, None)?;
    let d = PyDict::new(py);
    d.set_item("role_map", file.robot.role_map.display().to_string())?;
    d.set_item("robot", robot.name.clone())?;
    d.set_item("num_envs", file.env.num_envs)?;
    d.set_item("max_steps", file.env.max_steps)?;
    d.set_item("obs_dim", ObservationSpec::new(file.env.observation).dim())?;
    Ok(d)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<VecEnv>()?;
    m.add_function(wrap_pyfunction!(load_config, m)?)?;
    m.add("ConfigError", m.py().get_type::<ConfigError>())?;
    Ok(())
}
