//! The dual-arm robot model: role map, URDF loading and validation, per-arm SRS models.

mod arm;
mod dual_arm;
mod error;
mod loader;
mod reach_overlap;
mod role_map;

pub use arm::{ArmModel, ArmSide, JointLimits, LinkRole};
pub use dual_arm::DualArmRobot;
pub use error::RobotError;
pub use reach_overlap::{ReachOverlap, measure_reach_overlap};
pub use role_map::{ArmRoles, LinkRoles, RobotConfig, RoleMap};
