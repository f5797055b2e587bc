//! The run folder: the names of the files a run leaves (one place for all of them), the run's
//! own copy of the robot, and the config saved with it.
//!
//! `<run>/`: `config.toml` (the resolved config), `robot/` (the robot's role map and URDF),
//! `checkpoint/` (everything `--resume` needs, see [`super::checkpoint`]), `policies/<step>/`
//! (both policies of every checkpoint), `metrics.csv`, `rounds.csv`, the TensorBoard event file
//! and `learning_curves.png`.

use std::path::{Path, PathBuf};

use super::config::TrainConfig;
use super::error::{TrainError, io_error};
use crate::robot_files::{ROLE_MAP_FILE, URDF_FILE, robot_files};

/// Name of the checkpoint folder inside a run directory.
pub const CHECKPOINT_DIR: &str = "checkpoint";
/// Name of the folder inside a run directory that holds its copy of the robot.
pub const ROBOT_DIR: &str = "robot";
/// Name of the learning-curve plot inside a run directory.
pub const PLOT_FILE: &str = "learning_curves.png";
/// Name of the resolved config, in a run directory and in its checkpoint.
pub const CONFIG_FILE: &str = "config.toml";
/// One row per `log_every` vector steps.
pub const METRICS_FILE: &str = "metrics.csv";
/// One row per finished round.
pub const ROUNDS_FILE: &str = "rounds.csv";
/// The TensorBoard scalars.
pub const EVENTS_FILE: &str = "events.out.tfevents.dual-arm-sac";
/// Folder of a run that holds the policy snapshots.
pub const POLICIES_DIR: &str = "policies";
/// The two agents' folders inside a checkpoint or a policy snapshot.
pub const AGENT_DIRS: [&str; 2] = ["right", "left"];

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

/// The resolved config as saved in `folder` (the run directory or its checkpoint): a role map
/// inside the run's robot copy is written relative to `folder`, so the saved config resolves
/// wherever the run directory goes; any other stays absolute (runs from before the copy).
pub(crate) fn saved_config_toml(config: &TrainConfig, run_dir: &Path, folder: &Path) -> String {
    let robot_dir = std::fs::canonicalize(run_dir.join(ROBOT_DIR)).ok();
    match robot_dir.and_then(|d| {
        config
            .robot
            .role_map
            .strip_prefix(d)
            .ok()
            .map(Path::to_path_buf)
    }) {
        Some(inside) => {
            let up = if folder == run_dir {
                PathBuf::new()
            } else {
                PathBuf::from("..")
            };
            let mut relative = config.clone();
            relative.robot.role_map = up.join(ROBOT_DIR).join(inside);
            relative.to_toml()
        }
        None => config.to_toml(),
    }
}
