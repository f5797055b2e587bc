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

/// Joint-space interpolation to the target joints.
#[derive(Clone, Debug, Default)]
pub struct JointLinear {
    targets_rad: [[f64; 7]; 2],
}

impl Planner for JointLinear {
    fn name(&self) -> &str {
        "joint-linear"
    }

    fn plan(&mut self, _env: &DualArmEnv, task: &Task) -> bool {
        self.targets_rad = [task.right.target_joints, task.left.target_joints];
        true
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        // From the joints the arm actually has: after a hold (or tracking lag in dynamic mode)
        // it continues on the line to the target instead of jumping ahead in time.
        let max_step = SPEED_MARGIN * env.config().planner_joint_step_rad();
        let step =
            |side: ArmSide, i: usize| sync_step(env.joints(side), &self.targets_rad[i], max_step);
        Command::Joints([step(ArmSide::Right, 0), step(ArmSide::Left, 1)])
    }
}
