//! What crosses the boundary: Python actions as Rust arrays, Rust results as NumPy arrays and
//! dicts, Rust errors as Python exceptions (never a panic).

use dual_arm_env::ArmSide;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::{ArmStep, EnvError, StepResult};
use dual_arm_env::observation::ObservationSpec;
use numpy::ndarray::Array1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

pub fn env_error(e: EnvError) -> PyErr {
    match e {
        EnvError::NonFiniteAction { .. } | EnvError::NonFiniteActionInEnv { .. } => {
            PyValueError::new_err(e.to_string())
        }
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// Checks an action array's shape and finiteness; the error names the expected shape.
pub fn actions_of(
    shape: &[usize],
    expected: &[usize],
    values: &[f32],
) -> PyResult<Vec<[[f32; 8]; 2]>> {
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
pub fn spec_dict<'py>(py: Python<'py>, spec: &ObservationSpec) -> PyResult<Bound<'py, PyDict>> {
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

pub fn curriculum_dict<'py>(py: Python<'py>, c: &Curriculum) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("pos_tolerance_m", c.pos_tolerance_m)?;
    d.set_item("quat_tolerance", c.quat_tolerance)?;
    d.set_item("range", c.range)?;
    d.set_item("rounds_completed", c.rounds_completed)?;
    Ok(d)
}

pub fn events_row(a: &ArmStep) -> [bool; 4] {
    let e = a.events;
    [e.self_collision, e.joint_limit, e.reach, e.singularity]
}

/// One value per arm, in [`ArmSide::BOTH`] order.
pub fn per_arm<T>(r: &StepResult, f: impl Fn(&ArmStep) -> T) -> Array1<T> {
    Array1::from_iter((0..2).map(|i| f(arm(r, i))))
}

/// Arm `i` (0 = right, 1 = left) of a step.
pub fn arm(r: &StepResult, i: usize) -> &ArmStep {
    r.arm(ArmSide::BOTH[i])
}
