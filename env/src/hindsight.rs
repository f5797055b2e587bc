//! Hindsight goals (HER, Andrychowicz et al. 2017): one arm's transition rewritten as if its
//! target had been another pose — the goal-dependent observation slots (T_vec, quat_rev, θ_tar),
//! the reward and "reached" — so that replay can be relabelled with poses the arm did reach.
//! Everything else an observation holds does not depend on the target and is kept.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::arm_state::target_joints_phi0;
use crate::config::EnvConfig;
use crate::curriculum::Curriculum;
use crate::kinematics::PoseGeometry;
use crate::observation::{GoalInput, ObservationSpec};
use crate::reward::{dense_reward, quat_distance};
use crate::robot::ArmModel;

/// A tool pose as the environment observes it: position (m) and quaternion [w, x, y, z] with the
/// sign the observation shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ToolPose {
    /// Tool position (world frame, m).
    pub position_m: [f64; 3],
    /// Tool quaternion [w, x, y, z].
    pub quat: [f64; 4],
}

impl ToolPose {
    fn point(&self) -> Point3<f64> {
        Point3::new(self.position_m[0], self.position_m[1], self.position_m[2])
    }

    fn vector(&self) -> Vector3<f64> {
        self.point().coords
    }
}

/// What one arm's transition needs, besides its observations, to be rewritten for another goal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ArmTransitionPoses {
    /// The tool before the cycle.
    pub before: ToolPose,
    /// The tool after the cycle.
    pub after: ToolPose,
    /// The arm's joints after the cycle (rad).
    pub joints_after: [f64; 7],
    /// The cycle had a safety-layer event (its reward is the event penalty, whatever the goal).
    pub event: bool,
}

/// A target for relabelling: a tool pose and its θ_tar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HindsightGoal {
    /// Target tool pose.
    pub pose: ToolPose,
    /// IK joints at the target with φ = 0 (θ_tar).
    pub target_joints_phi0: [f64; 7],
}

impl HindsightGoal {
    /// The goal "be where the arm was after a cycle": that cycle's tool pose, with θ_tar the φ = 0
    /// solution nearest the joints the arm had there (as a drawn target's θ_tar is nearest the
    /// drawn target joints).
    pub fn reached(arm: &ArmModel, poses: &ArmTransitionPoses) -> Self {
        let p = poses.after;
        let tool = Isometry3::from_parts(
            Translation3::from(p.vector()),
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                p.quat[0], p.quat[1], p.quat[2], p.quat[3],
            )),
        );
        Self {
            pose: p,
            target_joints_phi0: target_joints_phi0(arm, &tool, &poses.joints_after),
        }
    }
}

/// One transition rewritten for a goal: `obs` and `next_obs` (as written by the environment) are
/// changed in place; returns the reward and whether the arm reached the goal in that cycle. With
/// the round's own target (its pose and θ_tar) everything comes back as the environment wrote
/// it.
#[allow(clippy::too_many_arguments)]
pub fn relabel(
    arm: &ArmModel,
    spec: &ObservationSpec,
    config: &EnvConfig,
    curriculum: &Curriculum,
    poses: &ArmTransitionPoses,
    goal: &HindsightGoal,
    obs: &mut [f32],
    next_obs: &mut [f32],
) -> (f32, bool) {
    let geometry = PoseGeometry::of(arm);
    let goal_input = |tool: &ToolPose| GoalInput {
        shoulder: arm.shoulder_point(),
        box_half_size_m: arm.upper_arm_length_m()
            + arm.forearm_length_m()
            + arm.end_link_length_m(),
        tool_position: tool.point(),
        tool_quat: tool.quat,
        target_position: goal.pose.point(),
        target_quat: goal.pose.quat,
        target_joints_rad: &goal.target_joints_phi0,
        limits: arm.limits(),
        geometry: &geometry,
    };
    spec.write_goal(&goal_input(&poses.before), obs);
    spec.write_goal(&goal_input(&poses.after), next_obs);
    let reward = if poses.event {
        config.reward.event_penalty
    } else {
        dense_reward(
            &poses.before.vector(),
            &poses.after.vector(),
            &goal.pose.vector(),
            &poses.after.quat,
            &goal.pose.quat,
            &config.reward,
        )
        .total
    } as f32;
    let reached = (goal.pose.vector() - poses.after.vector()).norm() < curriculum.pos_tolerance_m
        && quat_distance(&poses.after.quat, &goal.pose.quat) < curriculum.quat_tolerance;
    (reward, reached)
}
