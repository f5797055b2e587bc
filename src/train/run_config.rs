//! The config a run goes on with: a fresh run's, with its own copy of the robot, or a resumed
//! run's, as its checkpoint saved it.

use std::path::Path;

use super::config::TrainConfig;
use super::error::{TrainError, io_error};
use super::run_dir::{CONFIG_FILE, ROBOT_DIR};
use crate::robot_files::{ROLE_MAP_FILE, URDF_FILE, robot_files};

/// The config a resumed run continues with: the one its checkpoint saved, with `config`'s step
/// budget, the only thing that may change. The robot is the checkpoint's (a fresh run's own copy),
/// whatever `config` names.
pub(crate) fn resumed_config(
    config: &TrainConfig,
    checkpoint_dir: &Path,
    run_dir: &Path,
) -> Result<TrainConfig, TrainError> {
    let path = checkpoint_dir.join(CONFIG_FILE);
    let text = std::fs::read_to_string(&path).map_err(io_error(&path))?;
    let differs = |message: String| TrainError::Resume {
        run_dir: run_dir.to_path_buf(),
        message,
    };
    let mut saved = TrainConfig::from_toml_str(&text, &path).map_err(|e| differs(e.to_string()))?;
    saved.train.total_steps = config.train.total_steps;
    let mut given = config.clone();
    given.robot = saved.robot.clone();
    if given != saved {
        return Err(differs(
            "the config differs from the one the run was started with (see checkpoint/config.toml)"
                .into(),
        ));
    }
    Ok(saved)
}

/// `config` with its robot copied into `run_dir/robot/` (role map and URDF) and `robot.role_map`
/// pointing at the copy.
pub(crate) fn with_robot_copy(
    config: &TrainConfig,
    run_dir: &Path,
) -> Result<TrainConfig, TrainError> {
    let dir = run_dir.join(ROBOT_DIR);
    let (urdf, role_map) =
        robot_files(&config.robot.role_map, "run").map_err(|e| TrainError::Io {
            path: e.path,
            source: std::io::Error::other(e.message),
        })?;
    std::fs::create_dir_all(&dir).map_err(io_error(&dir))?;
    for (name, bytes) in [(URDF_FILE, urdf), (ROLE_MAP_FILE, role_map.into_bytes())] {
        let path = dir.join(name);
        crate::durable::write_file(&path, &bytes).map_err(io_error(&path))?;
    }
    let path = dir.join(ROLE_MAP_FILE);
    let mut copy = config.clone();
    copy.robot.role_map = std::fs::canonicalize(&path).map_err(io_error(&path))?;
    Ok(copy)
}
