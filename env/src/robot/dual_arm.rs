//! `DualArmRobot`: the body and the two arms, loaded from a role map (or a config file).

use std::path::{Path, PathBuf};

use super::loader::UrdfTree;
use super::{ArmModel, ArmSide, RobotConfig, RobotError, RoleMap};
use crate::Capsule;

/// A dual-arm SRS robot: a torso fixed to the world and two 7-DOF arms.
#[derive(Clone, Debug)]
pub struct DualArmRobot {
    /// The URDF's robot name.
    pub name: String,
    pub right: ArmModel,
    pub left: ArmModel,
    /// The body (torso) capsule, world frame.
    pub body: Capsule,
    /// The role map it was loaded from.
    pub role_map_path: PathBuf,
    /// The URDF the role map names (resolved).
    pub urdf_path: PathBuf,
}

impl DualArmRobot {
    /// Role map TOML → URDF → validated arm models.
    pub fn load(role_map_path: &Path) -> Result<Self, RobotError> {
        let map = RoleMap::from_file(role_map_path)?;
        let tree = UrdfTree::read(&map.urdf)?;
        Ok(DualArmRobot {
            name: tree.robot_name().to_string(),
            body: tree.body_capsule(&map.body_link)?,
            right: tree.arm(ArmSide::Right, map.arm(ArmSide::Right))?,
            left: tree.arm(ArmSide::Left, map.arm(ArmSide::Left))?,
            role_map_path: role_map_path.to_path_buf(),
            urdf_path: map.urdf,
        })
    }

    /// Loads the robot a config file's `[robot]` table points at (other tables are ignored).
    pub fn from_config_file(config_path: &Path) -> Result<Self, RobotError> {
        let config = RobotConfig::from_config_file(config_path)?;
        Self::load(&config.role_map).map_err(|source| RobotError::Config {
            config: config_path.to_path_buf(),
            role_map: config.role_map.clone(),
            source: Box::new(source),
        })
    }

    /// One arm.
    pub fn arm(&self, side: ArmSide) -> &ArmModel {
        match side {
            ArmSide::Right => &self.right,
            ArmSide::Left => &self.left,
        }
    }
}
