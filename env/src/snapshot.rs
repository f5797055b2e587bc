//! The environment's state outside it: [`EnvSnapshot`] to continue a round exactly where it was
//! (checkpoints), and [`MeasuredArm`], a robot's measured joints with a target (deployment).

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::arm_state::{ArmState, continuous_sign, quat_array};
use crate::error::EnvError;
use crate::robot::{ArmModel, ArmSide};

/// One arm as measured on a robot, with its target: the input of
/// [`crate::env::DualArmEnv::set_measured_state`] (deployment, where no task is drawn).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredArm {
    /// Measured joints (rad).
    pub joints_rad: [f64; 7],
    /// Target tool pose (world frame).
    pub target_tool: Isometry3<f64>,
    /// θ_tar (rad), e.g. from [`crate::arm_state::target_joints_phi0`].
    pub target_joints_phi0: [f64; 7],
}

impl MeasuredArm {
    /// [`EnvError::NonFiniteJoints`] / [`EnvError::NonFiniteTarget`] where a value is NaN or
    /// infinite.
    pub(crate) fn check_finite(&self, side: ArmSide) -> Result<(), EnvError> {
        if self.joints_rad.iter().any(|v| !v.is_finite()) {
            return Err(EnvError::NonFiniteJoints {
                side,
                joints: self.joints_rad,
            });
        }
        let t = &self.target_tool;
        let finite = t.translation.vector.iter().all(|v| v.is_finite())
            && t.rotation.coords.iter().all(|v| v.is_finite())
            && self.target_joints_phi0.iter().all(|v| v.is_finite());
        if finite {
            Ok(())
        } else {
            Err(EnvError::NonFiniteTarget { side })
        }
    }

    /// `state` set to these joints and this target, not reached; `keep_quat_sign` keeps the
    /// tool quaternion's sign continuous with the state's previous one.
    pub(crate) fn apply_to(&self, arm: &ArmModel, state: &mut ArmState, keep_quat_sign: bool) {
        let previous_quat = state.quat;
        state.joints = self.joints_rad;
        state.fk = arm.fk(&self.joints_rad);
        state.quat = continuous_sign(
            quat_array(&state.fk.tool.rotation),
            keep_quat_sign.then_some(&previous_quat),
        );
        state.arm_angle_rad = arm.arm_angle(&self.joints_rad);
        state.target_tool = self.target_tool;
        state.target_quat = continuous_sign(quat_array(&self.target_tool.rotation), None);
        state.target_joints_phi0 = self.target_joints_phi0;
        // No target joints are drawn in deployment: θ_tar stands in for them.
        state.target_joints = self.target_joints_phi0;
        state.reached = false;
    }
}

/// One arm's part of an [`EnvSnapshot`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmSnapshot {
    /// Joints (rad).
    pub joints: [f64; 7],
    /// Tool quaternion [w, x, y, z] with its continuous sign.
    pub quat: [f64; 4],
    /// Target tool position (m).
    pub target_position: [f64; 3],
    /// Target tool quaternion [w, x, y, z].
    pub target_quat: [f64; 4],
    /// θ_tar (rad).
    pub target_joints_phi0: [f64; 7],
    /// The task's target joints (rad); absent in snapshots written before it existed.
    #[serde(default)]
    pub target_joints: Option<[f64; 7]>,
    /// Reached in this round.
    pub reached: bool,
}

impl ArmSnapshot {
    /// The snapshot of one arm's state.
    pub(crate) fn of(s: &ArmState) -> Self {
        Self {
            joints: s.joints,
            quat: s.quat,
            target_position: s.target_tool.translation.vector.into(),
            target_quat: s.target_quat,
            target_joints_phi0: s.target_joints_phi0,
            target_joints: Some(s.target_joints),
            reached: s.reached,
        }
    }

    /// `state` as this snapshot left it (forward kinematics and arm angle recomputed).
    pub(crate) fn restore_into(&self, arm: &ArmModel, state: &mut ArmState) {
        state.joints = self.joints;
        state.fk = arm.fk(&self.joints);
        state.quat = self.quat;
        state.arm_angle_rad = arm.arm_angle(&self.joints);
        let q = self.target_quat;
        state.target_tool = Isometry3::from_parts(
            Translation3::from(Vector3::from(self.target_position)),
            UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3])),
        );
        state.target_quat = self.target_quat;
        state.target_joints_phi0 = self.target_joints_phi0;
        state.target_joints = self.target_joints.unwrap_or(self.target_joints_phi0);
        state.reached = self.reached;
    }
}

/// Everything needed to continue a `kinematic` environment exactly where it was (checkpoints).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvSnapshot {
    /// Right, left.
    pub arms: [ArmSnapshot; 2],
    /// Cycles since the round started.
    pub cycle_in_round: usize,
    /// The round has ended and waits for a reset.
    pub round_over: bool,
    /// The task sampler's RNG.
    pub rng: ChaCha8Rng,
    /// A round with moving targets: its task's start and target joints [right start, right
    /// target, left start, left target], from which its target path is rebuilt.
    #[serde(default)]
    pub moving_task: Option<[[f64; 7]; 4]>,
    /// A pick-place round's progress.
    #[serde(default)]
    pub pick_place: Option<crate::pick_place::PickPlaceRound>,
}
