//! `ConfigFile`: the parts of a config file the environment reads — `[robot]` and `[env]` —
//! parsed strictly, validated, the role map resolved against the file's folder and loaded once so
//! that a bad robot fails here, naming the file. The one loader behind `train`, `evaluate`,
//! `export` and the Python package; `[sac]` and `[train]` belong to the learner, which checks them.
//!
//! A config may build on another: `extends = "default.toml"` (relative to the file) takes every
//! key of that file and changes only what this one writes; tables merge key by key, any other
//! value replaces the base's. [`resolve_extends`] is the one place that does it.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::config::EnvConfig;
use crate::robot::{DualArmRobot, RobotConfig, RobotError};

/// A config file that cannot be used; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ConfigFileError {
    /// The file cannot be read.
    #[error("config {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The TOML does not parse into a config (unknown key, wrong type, missing `[robot]`).
    #[error("config {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message, naming the key and line.
        message: String,
    },
    /// A value is out of range.
    #[error("config {path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Names the key and value.
        message: String,
    },
    /// `extends` names a file that does not resolve (missing, unreadable, not TOML, or a cycle).
    #[error("config {path}: extends: {message}")]
    Extends {
        /// The config file.
        path: PathBuf,
        /// What went wrong, naming the base file.
        message: String,
    },
    /// The role map the config names does not load.
    #[error("config {path}: robot.role_map: {source}")]
    Robot {
        /// The config file.
        path: PathBuf,
        /// Why the robot does not load.
        source: Box<RobotError>,
    },
}

impl ConfigFileError {
    /// A parse error of the text that came from `path`.
    pub fn parse(path: &Path, error: &toml::de::Error) -> Self {
        Self::Parse {
            path: path.to_path_buf(),
            message: error.to_string(),
        }
    }

    /// An out-of-range value in the file at `path`.
    pub fn invalid(path: &Path, message: impl ToString) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            message: message.to_string(),
        }
    }
}

/// The environment's view of a config file.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigFile {
    /// The robot; `role_map` resolved (absolute where the file exists).
    pub robot: RobotConfig,
    /// The environment.
    #[serde(default)]
    pub env: EnvConfig,
    /// The learner's table, not read here (its keys are checked by `train`).
    #[serde(default, rename = "sac")]
    _sac: Option<toml::Table>,
    /// The training loop's table, not read here.
    #[serde(default, rename = "train")]
    _train: Option<toml::Table>,
}

impl ConfigFile {
    /// Reads, parses and validates `[robot]` and `[env]` of a config file; also returns the robot
    /// it names.
    pub fn load(path: &Path) -> Result<(Self, DualArmRobot), ConfigFileError> {
        Self::from_toml_str(&read(path)?, path)
    }

    /// As [`Self::load`], from text that came from `path`.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<(Self, DualArmRobot), ConfigFileError> {
        let (mut file, _): (Self, _) = deserialize(text, path)?;
        let (robot_config, robot) = check_robot_and_env(file.robot, &file.env, path)?;
        file.robot = robot_config;
        Ok((file, robot))
    }
}

/// Reads a config file's text; the error names the file.
pub fn read(path: &Path) -> Result<String, ConfigFileError> {
    std::fs::read_to_string(path).map_err(|source| ConfigFileError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The top-level key naming the file a config builds on.
pub const EXTENDS_KEY: &str = "extends";

/// The config text that came from `path`, `extends` resolved, as `T`; also the resolved table
/// (to tell which keys were written). A file without `extends` is parsed from its own text, so
/// that errors give its line and column.
pub fn deserialize<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
) -> Result<(T, toml::Table), ConfigFileError> {
    let table = resolve_extends(text, path)?;
    let parsed = if text
        .parse::<toml::Table>()
        .is_ok_and(|t| !t.contains_key(EXTENDS_KEY))
    {
        toml::from_str(text)
    } else {
        table.clone().try_into()
    };
    Ok((parsed.map_err(|e| ConfigFileError::parse(path, &e))?, table))
}

/// How many files deep `extends` may chain (a longer chain is taken for a cycle).
const MAX_EXTENDS_DEPTH: usize = 8;

/// The config text that came from `path` as one table, `extends` resolved: the base file's
/// table (itself resolved) with this file's keys merged over it, tables key by key. A relative
/// `robot.role_map` of a base file is made absolute against the base's folder, so that it names
/// the same robot from the extending file.
pub fn resolve_extends(text: &str, path: &Path) -> Result<toml::Table, ConfigFileError> {
    resolve_at_depth(text, path, 0)
}

fn resolve_at_depth(text: &str, path: &Path, depth: usize) -> Result<toml::Table, ConfigFileError> {
    let mut table: toml::Table = text.parse().map_err(|e| ConfigFileError::parse(path, &e))?;
    let Some(base) = table.remove(EXTENDS_KEY) else {
        return Ok(table);
    };
    let extends_error = |message: String| ConfigFileError::Extends {
        path: path.to_path_buf(),
        message,
    };
    let toml::Value::String(base) = base else {
        return Err(extends_error(format!(
            "expected a file name (a string), found {base}"
        )));
    };
    if depth >= MAX_EXTENDS_DEPTH {
        return Err(extends_error(format!(
            "more than {MAX_EXTENDS_DEPTH} files deep at {base} (a cycle?)"
        )));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let base_path = std::path::absolute(dir.join(&base)).unwrap_or_else(|_| dir.join(&base));
    let base_text = read(&base_path).map_err(|e| extends_error(e.to_string()))?;
    let mut merged = resolve_at_depth(&base_text, &base_path, depth + 1)
        .map_err(|e| extends_error(e.to_string()))?;
    absolute_role_map(&mut merged, base_path.parent().unwrap_or(Path::new(".")));
    merge_into(&mut merged, table);
    Ok(merged)
}

/// `robot.role_map`, where relative, joined to `dir`.
fn absolute_role_map(table: &mut toml::Table, dir: &Path) {
    let role_map = table
        .get_mut("robot")
        .and_then(toml::Value::as_table_mut)
        .and_then(|robot| robot.get_mut("role_map"));
    if let Some(toml::Value::String(file)) = role_map
        && Path::new(file.as_str()).is_relative()
    {
        *file = dir.join(file.as_str()).to_string_lossy().into_owned();
    }
}

/// `over`'s keys written into `base`: a table into a table key by key, anything else replaces.
fn merge_into(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_into(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// The checks every loader of the file at `path` shares: `robot.role_map` resolved against the
/// file's folder (absolute, so that a config saved with a run resolves from any directory),
/// `[env]`'s ranges, and the robot loaded (returned) so that it fails here rather than deep in a
/// run.
pub fn check_robot_and_env(
    mut robot: RobotConfig,
    env: &EnvConfig,
    path: &Path,
) -> Result<(RobotConfig, DualArmRobot), ConfigFileError> {
    if robot.role_map.is_relative() {
        let dir = path.parent().unwrap_or(Path::new("."));
        robot.role_map = dir.join(&robot.role_map);
    }
    if let Ok(abs) = std::fs::canonicalize(&robot.role_map) {
        robot.role_map = abs;
    }
    env.validate()
        .map_err(|e| ConfigFileError::invalid(path, e))?;
    let loaded = DualArmRobot::load(&robot.role_map).map_err(|source| ConfigFileError::Robot {
        path: path.to_path_buf(),
        source: Box::new(source),
    })?;
    env.validate_for_robot(&loaded)
        .map_err(|e| ConfigFileError::invalid(path, e))?;
    Ok((robot, loaded))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn configs() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs")
    }

    #[test]
    fn the_default_config_loads_and_its_robot_resolves() {
        let (file, robot) = ConfigFile::load(&configs().join("default.toml")).unwrap();
        assert!(file.robot.role_map.is_absolute());
        assert!(file.robot.role_map.ends_with("models/dual_arm.toml"));
        assert_eq!(file.env.num_envs, 4);
        assert_eq!(file.env.max_steps, 1000);
        assert_eq!(robot.role_map_path, file.robot.role_map);
    }

    #[test]
    fn errors_name_the_file_and_the_key() {
        let path = configs().join("default.toml");
        let text = std::fs::read_to_string(&path).unwrap();
        let unknown = text.replace("max_steps = 1000", "max_stepz = 1000");
        let e = ConfigFile::from_toml_str(&unknown, &path)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&format!("config {}:", path.display())), "{e}");
        assert!(e.contains("unknown field `max_stepz`"), "{e}");
        let top = format!("{text}\n[trian]\nseed = 1\n");
        let e = ConfigFile::from_toml_str(&top, &path)
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `trian`"), "{e}");
        let range = text.replace("max_steps = 1000", "max_steps = 0");
        let e = ConfigFile::from_toml_str(&range, &path)
            .unwrap_err()
            .to_string();
        assert!(e.contains("env.max_steps = 0"), "{e}");
        let robot = text.replace("../models/dual_arm.toml", "../models/none.toml");
        let e = ConfigFile::from_toml_str(&robot, &path)
            .unwrap_err()
            .to_string();
        assert!(e.contains("robot.role_map"), "{e}");
        // Eq. 25's ranges (default.toml's joint 4: 32…175°): min > max is caught before the
        // robot loads, a range outside the joint limits (joint 4: 5…175°) once it has.
        assert!(text.contains("task_joint_ranges_deg") && text.contains("[32, 175]"));
        for bad in [
            text.replace("[32, 175]", "[175, 32]"),
            text.replace("[32, 175]", "[0, 175]"),
        ] {
            let e = ConfigFile::from_toml_str(&bad, &path)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("config {}:", path.display())), "{e}");
            assert!(e.contains("env.task_joint_ranges_deg"), "{e}");
        }
        let missing = ConfigFile::load(&configs().join("missing.toml"));
        assert!(matches!(missing, Err(ConfigFileError::Io { .. })));
    }
}
