//! Guide actions for training (`[train.guide]`): the joint-linear baseline's next step written as a
//! tool action in the agents' own action space, so that a classical planner can show the learner
//! what reaching a target looks like (guided exploration: the guide's transitions are ordinary
//! off-policy data). Joint-linear, not workspace-linear, because it is the baseline that reaches
//! (84 % of Table 5 tasks against 1.6 %: straight tool lines run into joint limits).

use super::joint_linear::SPEED_MARGIN;
use super::planner::{Command, Planner, sync_step};
use crate::env::DualArmEnv;
use crate::robot::ArmSide;
use crate::task::Task;

/// The tool action that moves `side` one joint-linear step toward its goal joints: θ_tar (the φ = 0
/// solution the policies observe, so the guide's behaviour is a function of their observation)
/// where it lies within the joint limits, the task's drawn target joints otherwise.
pub fn joint_linear_action(env: &DualArmEnv, side: ArmSide) -> [f32; 8] {
    joint_step_action(env, side, guide_goal(env, side))
}

/// The guide's goal joints: θ_tar where it lies within the limits, else the round's target joints.
pub fn guide_goal(env: &DualArmEnv, side: ArmSide) -> &[f64; 7] {
    let phi0 = env.target_joints_phi0(side);
    if env.robot().arm(side).limits().contains(phi0) {
        phi0
    } else {
        env.target_joints(side)
    }
}

/// The guide as a planner (`joint-linear-tool` in the evaluation): joint-linear written as tool
/// actions through the IK, i.e. the residual policies' base with a zero residual.
#[derive(Clone, Debug, Default)]
pub struct JointLinearTool;

impl Planner for JointLinearTool {
    fn name(&self) -> &str {
        "joint-linear-tool"
    }

    fn plan(&mut self, _env: &DualArmEnv, _task: &Task) -> bool {
        true
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        Command::Actions([
            joint_linear_action(env, ArmSide::Right),
            joint_linear_action(env, ArmSide::Left),
        ])
    }
}

/// The `joint-linear` action base (`env.action_base`): the guide's step, toward θ_tar where it is
/// within the limits, else toward the round's target joints (drawn with the task; in deployment
/// the target joints given to [`DualArmEnv::set_measured_state`]).
pub fn base_action(env: &DualArmEnv, side: ArmSide) -> [f32; 8] {
    joint_linear_action(env, side)
}

/// The action base's step both ways, from one joint-linear step toward [`guide_goal`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseStep {
    /// As a tool action ([`base_action`]): what residuals are added to.
    pub action: [f32; 8],
    /// As joints (`env.fallback_step = "joint"`): the joint step shortened by the factor that
    /// keeps `action` within [-1, 1], so that it moves no faster than the tool action does.
    pub joints: [f64; 7],
}

/// The action base's step of `side`, as a tool action and as joints.
pub fn base_step(env: &DualArmEnv, side: ArmSide) -> BaseStep {
    let (action, next, shrink) = joint_step(env, side, guide_goal(env, side));
    let current = env.joints(side);
    BaseStep {
        action,
        joints: std::array::from_fn(|i| current[i] + (next[i] - current[i]) * shrink),
    }
}

/// The base's step as joints: [`BaseStep::joints`].
pub fn base_joint_step(env: &DualArmEnv, side: ArmSide) -> [f64; 7] {
    base_step(env, side).joints
}

/// The tool action that moves `side` one joint-linear step toward `goal`.
///
/// The step's tool displacement, quaternion change and arm-angle change are divided by the action
/// scales; where a component would leave [-1, 1] the whole action is shrunk by the same factor, so
/// the tool keeps the joint line's direction and only slows down (tool speed, not joint speed, is
/// what the action space bounds). An arm at its goal gets the zero action.
fn joint_step_action(env: &DualArmEnv, side: ArmSide, goal: &[f64; 7]) -> [f32; 8] {
    joint_step(env, side, goal).0
}

/// The tool action of [`joint_step_action`], the unshortened joint step and the shortening factor.
fn joint_step(env: &DualArmEnv, side: ArmSide, goal: &[f64; 7]) -> ([f32; 8], [f64; 7], f64) {
    let c = env.config();
    let arm = env.robot().arm(side);
    let current = env.joints(side);
    let next = sync_step(current, goal, SPEED_MARGIN * c.planner_joint_step_rad());
    let now = env.arm_fk(side);
    let then = arm.fk(&next);
    let dp = then.tool.translation.vector - now.tool.translation.vector;
    // The env continues `tool_quat`'s sign from cycle to cycle; the step's quaternion is taken in
    // the same hemisphere so that the difference is the short way.
    let q = env.tool_quat(side);
    let r = then.tool.rotation;
    let mut q_next = [r.w, r.i, r.j, r.k];
    if q.iter().zip(&q_next).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
        q_next = q_next.map(|v| -v);
    }
    let dphi = wrap(arm.arm_angle(&next) - env.arm_angle_rad(side));
    let mut a = [0.0f64; 8];
    for k in 0..3 {
        a[k] = dp[k] / c.action_pos_scale_m;
    }
    for k in 0..4 {
        a[3 + k] = (q_next[k] - q[k]) / c.action_quat_scale;
    }
    a[7] = dphi / (std::f64::consts::PI * c.action_arm_angle_scale);
    let largest = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let shrink = if largest > 1.0 { 1.0 / largest } else { 1.0 };
    (a.map(|v| (v * shrink) as f32), next, shrink)
}

/// `a` wrapped into (−π, π].
fn wrap(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = a.rem_euclid(two_pi);
    if w > std::f64::consts::PI {
        w - two_pi
    } else {
        w
    }
}
