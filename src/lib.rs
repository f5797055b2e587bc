//! `dual-arm-sac`: the SAC-v1 learner (Burn), trainer, evaluation and deployment export for the
//! dual-arm planner whose environment lives in `dual-arm-env`.

pub mod deploy;
mod durable;
pub mod evaluate;
mod random_action;
pub mod robot_files;
pub mod sac;
pub mod train;
pub mod utc;
