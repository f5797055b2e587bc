//! `VecEnv`: the Rust `VecEnv` for Python, NumPy arrays in and out.

use std::sync::Arc;

use dual_arm_env::config::EnvConfig;
use dual_arm_env::env::StepResult;
use dual_arm_env::vec_env::VecEnv as RustVecEnv;
use dual_arm_env::{ArmSide, DualArmRobot};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray3, PyReadonlyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::boundary::{arm, curriculum_dict, env_error, events_row, spec_dict};
use crate::config::load;

/// `num_envs` environments sharing one curriculum, stepped as one (the Rust `VecEnv`): ended
/// rounds reset automatically, arrays in and out, the GIL released while Rust runs.
#[pyclass(module = "dual_arm_env._core")]
pub struct VecEnv {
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
            for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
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
