//! `Env`: one dual-arm environment and its own curriculum, the face behind PettingZoo's
//! `parallel_env` (`dual_arm_env/__init__.py`).

use std::sync::Arc;

use dual_arm_env::config::EnvConfig;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::vec_env;
use dual_arm_env::{ArmSide, DualArmRobot};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::boundary::{
    actions_of, arm, curriculum_dict, env_error, events_row, per_arm, spec_dict,
};
use crate::config::load;
use crate::render;

/// One dual-arm environment with its own curriculum (PettingZoo's per-env path).
#[pyclass(module = "dual_arm_env._core")]
pub struct Env {
    env: DualArmEnv,
    curriculum: Curriculum,
    config: EnvConfig,
    robot: Arc<DualArmRobot>,
}

#[pymethods]
impl Env {
    /// `Env(config, seed, overrides)`: the same environment as a one-environment Rust `VecEnv`
    /// built from this config and seed (with more environments, as its environment 0 until the
    /// shared curriculum first moves).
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
                // Both replaced only once the new environment exists.
                let curriculum = Curriculum::new(self.config.curriculum);
                self.env = DualArmEnv::new(
                    Arc::clone(&self.robot),
                    &self.config,
                    vec_env::env_seed(seed, 0),
                    curriculum.range,
                )
                .map_err(env_error)?;
                self.curriculum = curriculum;
            }
            None => self.env.reset(self.curriculum.range).map_err(env_error)?,
        }
        Ok(self.observations(py))
    }

    /// Both arms' observations, shape (2, obs_dim).
    fn observations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let d = self.env.spec().dim();
        let mut out = Array2::<f32>::zeros((2, d));
        for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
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
        let events = Array2::from_shape_fn((2, 4), |(i, k)| events_row(arm(&r, i))[k]);
        let out = PyDict::new(py);
        out.set_item("observations", obs.into_pyarray(py))?;
        out.set_item("rewards", per_arm(&r, |a| a.reward).into_pyarray(py))?;
        out.set_item("terminated", per_arm(&r, |a| a.terminated).into_pyarray(py))?;
        out.set_item("truncated", per_arm(&r, |a| a.truncated).into_pyarray(py))?;
        out.set_item("active", per_arm(&r, |a| a.active).into_pyarray(py))?;
        out.set_item("held", per_arm(&r, |a| a.held).into_pyarray(py))?;
        out.set_item(
            "pos_error_m",
            per_arm(&r, |a| a.pos_error_m).into_pyarray(py),
        )?;
        out.set_item("quat_error", per_arm(&r, |a| a.quat_error).into_pyarray(py))?;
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
            let side = ArmSide::BOTH[i];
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
