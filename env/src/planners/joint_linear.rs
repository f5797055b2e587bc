//! `joint-linear`: the paper's "trajectory planning method in joint space" — each arm moves on
//! the straight line from its start joints to its target joints, all joints synchronised, the
//! fastest one just under the paper's π rad/s (`EnvConfig::planner_joint_step_rad`, never faster
//! than the singularity clamp allows, so the clamp never acts).

use super::planner::{Command, Planner, sync_step};
use crate::env::DualArmEnv;
use crate::robot::ArmSide;
use crate::task::Task;

/// Fraction of the planners' joint step a joint may move per cycle: rounding must not trip the
/// clamp, which acts on steps strictly above its limit (default: 0.99).
pub const SPEED_MARGIN: f64 = 0.99;

/// Joint-space interpolation to the target joints, re-aimed every cycle at the env's target
/// joints (the task's, or a moving target's configuration).
#[derive(Clone, Debug, Default)]
pub struct JointLinear;

impl Planner for JointLinear {
    fn name(&self) -> &str {
        "joint-linear"
    }

    fn takes_turns(&self) -> bool {
        true
    }

    fn plan(&mut self, _env: &DualArmEnv, _task: &Task) -> bool {
        true
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        // From the joints the arm actually has: after a hold (or tracking lag in dynamic mode)
        // it continues on the line to the target instead of jumping ahead in time.
        let max_step = SPEED_MARGIN * env.config().planner_joint_step_rad();
        let step = |side: ArmSide| sync_step(env.joints(side), env.target_joints(side), max_step);
        Command::Joints([step(ArmSide::Right), step(ArmSide::Left)])
    }
}
