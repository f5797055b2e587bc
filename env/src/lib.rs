//! `dual-arm-env`: the dual-arm SRS robot model, its analytic kinematics and the planning
//! environment the SAC agents train in. Knows nothing of Burn or tensors: its boundary is plain
//! arrays and the crate's own structs.

pub mod capsule;
pub mod collision;
pub mod config;
pub mod curriculum;
pub mod observation;
pub mod reward;

pub use capsule::Capsule;
