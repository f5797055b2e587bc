//! The role map (TOML beside the URDF) and the `[robot]` table of a config file.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{ArmSide, RobotError};

/// The `[robot]` table of a config file. Other top-level tables belong to other parts.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// Role map of the robot, relative to the config file's folder.
    pub role_map: PathBuf,
}

impl RobotConfig {
    /// Reads only the `[robot]` table of the config file at `config_path`; `role_map` is returned
    /// resolved against the config file's folder.
    pub fn from_config_file(config_path: &Path) -> Result<Self, RobotError> {
        let text = read(config_path)?;
        let mut table: toml::Table = toml::from_str(&text).map_err(|source| RobotError::Toml {
            path: config_path.to_path_buf(),
            source,
        })?;
        let robot = table.remove("robot").ok_or_else(|| RobotError::Field {
            path: config_path.to_path_buf(),
            key: "robot".into(),
            message: "missing table [robot] (with role_map = \"...\")".into(),
        })?;
        let mut config: RobotConfig =
            robot
                .try_into()
                .map_err(|e: toml::de::Error| RobotError::Field {
                    path: config_path.to_path_buf(),
                    key: "robot".into(),
                    message: e.message().trim().to_string(),
                })?;
        config.role_map = resolve(config_path, &config.role_map);
        Ok(config)
    }
}

/// A robot's role map: which URDF links and joints play which part (SPEC §3).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RoleMap {
    /// The URDF, relative to the role map file (resolved by [`RoleMap::from_file`]).
    pub urdf: PathBuf,
    /// The torso link, fixed to the world; its collision cylinder is the body capsule.
    pub body_link: String,
    /// The two arms.
    pub arms: ArmRoleMaps,
}

/// `[arms.right]` and `[arms.left]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmRoleMaps {
    pub right: ArmRoles,
    pub left: ArmRoles,
}

/// One arm of the role map.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmRoles {
    /// The 7 revolute joints from the shoulder to the wrist, in order.
    pub joints: Vec<String>,
    /// The tool frame (a link) whose pose the planner controls.
    pub tool_frame: String,
    /// The link carrying each role's collision cylinder.
    pub links: LinkRoles,
}

/// The links of an arm's four moving link roles (the body is shared).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LinkRoles {
    pub shoulder: String,
    pub upper_arm: String,
    pub forearm: String,
    pub end: String,
}

impl RoleMap {
    /// Parses and checks the role map at `path`; `urdf` comes back resolved against its folder.
    pub fn from_file(path: &Path) -> Result<Self, RobotError> {
        let text = read(path)?;
        let mut map: RoleMap = toml::from_str(&text).map_err(|source| RobotError::Toml {
            path: path.to_path_buf(),
            source,
        })?;
        map.validate(path)?;
        map.urdf = resolve(path, &map.urdf);
        Ok(map)
    }

    /// The roles of one arm.
    pub fn arm(&self, side: ArmSide) -> &ArmRoles {
        match side {
            ArmSide::Right => &self.arms.right,
            ArmSide::Left => &self.arms.left,
        }
    }

    fn validate(&self, path: &Path) -> Result<(), RobotError> {
        let field = |key: String, message: String| RobotError::Field {
            path: path.to_path_buf(),
            key,
            message,
        };
        let mut seen = HashSet::new();
        for side in ArmSide::BOTH {
            let arm = self.arm(side);
            if arm.joints.len() != 7 {
                return Err(field(
                    format!("arms.{side}.joints"),
                    format!("an SRS arm has 7 joints, {} given", arm.joints.len()),
                ));
            }
            for joint in &arm.joints {
                if !seen.insert(joint.as_str()) {
                    return Err(field(
                        format!("arms.{side}.joints"),
                        format!("joint `{joint}` is listed twice"),
                    ));
                }
            }
        }
        Ok(())
    }
}

fn read(path: &Path) -> Result<String, RobotError> {
    std::fs::read_to_string(path).map_err(|source| RobotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// `relative` resolved against the folder of `file` (absolute paths are kept).
fn resolve(file: &Path, relative: &Path) -> PathBuf {
    match file.parent() {
        Some(dir) if relative.is_relative() => dir.join(relative),
        _ => relative.to_path_buf(),
    }
}
