//! `rrt-teacher`: RRT-Connect's collision-free path driven through the learned planner's own
//! action space (issue 28's demonstrations). Each cycle the RRT executor's joint target is
//! turned into the tool action that reaches it (Δposition, Δquaternion, Δarm angle in action
//! units), the whole 8-vector scaled down together where a component exceeds 1, so the tool
//! moves toward the target along a straight segment at most at the action-speed limit; the RRT
//! cursor waits while the arm lags. The env's IK and safety layer then judge the action as they
//! judge the policy's, so the transitions are the env's own.

use std::f64::consts::{PI, TAU};

use super::planner::{Command, Planner};
use super::rrt_connect::{RrtConfig, RrtConnect};
use crate::env::DualArmEnv;
use crate::robot::ArmSide;
use crate::task::Task;

/// RRT-Connect as a teacher in the policy's action space.
#[derive(Clone, Debug, Default)]
pub struct RrtTeacher {
    rrt: RrtConnect,
}

impl RrtTeacher {
    /// A teacher planning with these settings.
    pub fn new(config: RrtConfig) -> Self {
        Self {
            rrt: RrtConnect::new(config),
        }
    }
}

/// The action of one arm that moves its tool from the current pose to the pose of `joints`,
/// scaled so that no component exceeds 1.
pub fn action_toward(env: &DualArmEnv, side: ArmSide, joints: &[f64; 7]) -> [f32; 8] {
    let c = env.config();
    let arm = env.robot().arm(side);
    let goal = arm.fk(joints).tool;
    let dp = goal.translation.vector - env.arm_fk(side).tool.translation.vector;
    let q = env.tool_quat(side);
    let r = goal.rotation;
    let mut q_goal = [r.w, r.i, r.j, r.k];
    // The env adds the action to the observed quaternion: aim at the goal's sign nearest it.
    if q.iter().zip(&q_goal).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
        q_goal = q_goal.map(|v| -v);
    }
    let dphi = (arm.arm_angle(joints) - env.arm_angle_rad(side) + PI).rem_euclid(TAU) - PI;
    let mut a = [0.0f64; 8];
    for k in 0..3 {
        a[k] = dp[k] / c.action_pos_scale_m;
    }
    for k in 0..4 {
        a[3 + k] = (q_goal[k] - q[k]) / c.action_quat_scale;
    }
    a[7] = dphi / (PI * c.action_arm_angle_scale);
    let largest = a.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.map(|v| (v / largest) as f32)
}

impl Planner for RrtTeacher {
    fn name(&self) -> &str {
        "rrt-teacher"
    }

    fn plan(&mut self, env: &DualArmEnv, task: &Task) -> bool {
        self.rrt.plan(env, task)
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        match self.rrt.command(env) {
            Command::Joints([r, l]) => Command::Actions([
                action_toward(env, ArmSide::Right, &r),
                action_toward(env, ArmSide::Left, &l),
            ]),
            actions @ Command::Actions(_) => actions,
        }
    }
}
