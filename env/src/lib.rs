//! `dual-arm-env`: the dual-arm SRS robot model, its analytic kinematics and the planning
//! environment the SAC agents train in. Knows nothing of Burn or tensors: its boundary is plain
//! arrays and the crate's own structs.

pub mod alloc_count;
pub mod arm_state;
pub mod capsule;
pub mod collision;
pub mod config;
pub mod config_file;
pub mod curriculum;
pub mod env;
pub mod error;
pub mod hindsight;
pub mod ik;
pub mod kinematics;
pub mod moving_target;
pub mod observation;
mod paden_kahan;
pub mod pick_place;
pub mod planners;
pub mod report;
pub mod reward;
pub mod robot;
pub mod safety;
pub mod sampler;
pub mod snapshot;
pub mod step_result;
pub mod task;
pub mod vec_env;
pub mod world;

pub use capsule::Capsule;
pub use ik::{IkError, PoseIk};
pub use kinematics::ArmFk;
pub use robot::{ArmModel, ArmSide, DualArmRobot, JointLimits, RobotConfig, RobotError};
