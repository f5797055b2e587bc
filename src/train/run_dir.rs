//! The run folder: the names of the files a run leaves (one place for all of them) and the config
//! as saved with it. A leaf: what opens a run's config (and fails with a `TrainError`) is in
//! [`super::run_config`].
//!
//! `<run>/`: `config.toml` (the resolved config), `robot/` (the robot's role map and URDF),
//! `checkpoint/` (everything `--resume` needs, see [`super::checkpoint`]), `policies/<step>/`
//! (both policies of every checkpoint), `average/` (the deployable policy, see
//! [`super::policies::write_average`]), `evaluations.csv` and `best/` (see
//! [`super::evaluation`]), `metrics.csv`, `rounds.csv`, the TensorBoard event file
//! and `learning_curves.png`.

use std::path::{Path, PathBuf};

use super::config::TrainConfig;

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
/// The evaluation during training: one row per checkpoint and scenario.
pub const EVALUATIONS_FILE: &str = "evaluations.csv";
/// Folder of a run that holds `average/` as it was at the best evaluation so far.
pub const BEST_DIR: &str = "best";
/// Folder of a run that holds the deployable policy: the average of the latest snapshots, a
/// policy-only run folder of its own (`config.toml`, `robot/`, `checkpoint/`).
pub const AVERAGE_DIR: &str = "average";
/// The two agents' folders inside a checkpoint or a policy snapshot.
pub const AGENT_DIRS: [&str; 2] = ["right", "left"];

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
