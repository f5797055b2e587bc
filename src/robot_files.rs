//! A robot's files — its role map and URDF — copied beside what was made with it (a run
//! directory, an export bundle), so that the copy is self-contained and can move.

use std::path::{Path, PathBuf};

use dual_arm_env::DualArmRobot;

/// The URDF's name in a copy.
pub const URDF_FILE: &str = "robot.urdf";
/// The role map's name in a copy; its `urdf` key names [`URDF_FILE`].
pub const ROLE_MAP_FILE: &str = "role_map.toml";

/// Why a robot's files cannot be copied: the file and what went wrong.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct RobotFilesError {
    /// The file.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// The robot of `role_map` as the two files of a copy: the URDF's bytes and the role map's text
/// with its `urdf` key pointing at [`URDF_FILE`], headed by a comment naming `what` the copy
/// belongs to.
pub fn robot_files(role_map: &Path, what: &str) -> Result<(Vec<u8>, String), RobotFilesError> {
    let error = |path: &Path| {
        let path = path.to_path_buf();
        move |e: &dyn std::fmt::Display| RobotFilesError {
            path,
            message: e.to_string(),
        }
    };
    let robot = DualArmRobot::load(role_map).map_err(|e| error(role_map)(&e))?;
    let urdf = std::fs::read(&robot.urdf_path).map_err(|e| error(&robot.urdf_path)(&e))?;
    let text = std::fs::read_to_string(role_map).map_err(|e| error(role_map)(&e))?;
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| error(role_map)(&e))?;
    table.insert("urdf".into(), toml::Value::String(URDF_FILE.into()));
    let body = toml::to_string_pretty(&table).map_err(|e| error(role_map)(&e))?;
    let map = format!(
        "# Role map of this {what} (copied from {}); `urdf` names the copy beside it.\n{body}",
        role_map.file_name().unwrap_or_default().to_string_lossy()
    );
    Ok((urdf, map))
}
