//! `dual_arm_env._core`: the Rust environment for Python. A thin layer: configs load through
//! `dual_arm_env::config_file` (the loader `train` uses), steps run `DualArmEnv` / `VecEnv`
//! unchanged, and every Rust error comes back as a Python exception carrying its message.
//! The PettingZoo and Gymnasium faces are in `dual_arm_env/__init__.py`.

mod boundary;
mod config;
mod env;
mod render;
mod vec_env;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<env::Env>()?;
    m.add_class::<vec_env::VecEnv>()?;
    m.add("ConfigError", m.py().get_type::<config::ConfigError>())?;
    Ok(())
}
