//! `ArmState`: one arm's state within a round — joints, forward kinematics, the tool quaternion
//! with its continuous sign, the arm angle and the target — and the quaternion and angle helpers
//! it keeps. Shared by the round ([`crate::env`]), the safety layer ([`crate::safety`]) and the
//! snapshots ([`crate::snapshot`]).

use nalgebra::{Isometry3, Point3, UnitQuaternion};

use crate::curriculum::Curriculum;
use crate::kinematics::{ArmFk, PoseGeometry};
use crate::observation::ObsInput;
use crate::reward::quat_distance;
use crate::robot::{ArmModel, ArmSide, DualArmRobot};
use crate::task::Task;

/// The state of one arm in a round.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ArmState {
    pub joints: [f64; 7],
    pub fk: ArmFk,
    /// Tool quaternion [w, x, y, z] with its sign kept continuous from cycle to cycle.
    pub quat: [f64; 4],
    pub arm_angle_rad: f64,
    pub target_tool: Isometry3<f64>,
    pub target_quat: [f64; 4],
    /// IK joints at the target with φ = 0 (θ_tar).
    pub target_joints_phi0: [f64; 7],
    /// The task's target joints (θ_tar where none were drawn: deployment, old snapshots).
    pub target_joints: [f64; 7],
    pub reached: bool,
}

impl ArmState {
    /// An arm at `start` with its target, not reached.
    pub fn new(
        arm: &ArmModel,
        start: &[f64; 7],
        target_tool: Isometry3<f64>,
        target_joints: &[f64; 7],
    ) -> Self {
        let fk = arm.fk(start);
        let target_quat = continuous_sign(quat_array(&target_tool.rotation), None);
        // θ_tar: the φ = 0 solution nearest the drawn target joints.
        let target_joints_phi0 = target_joints_phi0(arm, &target_tool, target_joints);
        Self {
            joints: *start,
            fk,
            quat: continuous_sign(quat_array(&fk.tool.rotation), None),
            arm_angle_rad: arm.arm_angle(start),
            target_tool,
            target_quat,
            target_joints_phi0,
            target_joints: *target_joints,
            reached: false,
        }
    }

    /// Both arms at a task's start, [right, left].
    pub fn of_task(robot: &DualArmRobot, task: &Task) -> [Self; 2] {
        [(&robot.right, &task.right), (&robot.left, &task.left)]
            .map(|(arm, t)| Self::new(arm, &t.start_joints, t.target_tool, &t.target_joints))
    }

    /// Moves the arm to `joints`, keeping the tool quaternion's sign continuous.
    pub fn set_joints(&mut self, arm: &ArmModel, joints: &[f64; 7]) {
        self.set_joints_with_fk(arm, joints, arm.fk(joints));
    }

    /// [`Self::set_joints`] with `fk` = `arm.fk(joints)` already computed.
    pub fn set_joints_with_fk(&mut self, arm: &ArmModel, joints: &[f64; 7], fk: ArmFk) {
        self.joints = *joints;
        self.fk = fk;
        self.quat = continuous_sign(quat_array(&self.fk.tool.rotation), Some(&self.quat));
        self.arm_angle_rad = arm.arm_angle(joints);
    }

    /// Moves the target to `tool` (with `joints` as its configuration), keeping the target
    /// quaternion's sign continuous.
    pub fn set_target(&mut self, arm: &ArmModel, tool: Isometry3<f64>, joints: &[f64; 7]) {
        self.target_quat = continuous_sign(quat_array(&tool.rotation), Some(&self.target_quat));
        self.target_joints_phi0 = target_joints_phi0(arm, &tool, joints);
        self.target_tool = tool;
        self.target_joints = *joints;
    }

    /// Tool position error (m).
    pub fn pos_error_m(&self) -> f64 {
        (self.target_tool.translation.vector - self.fk.tool.translation.vector).norm()
    }

    /// Tool orientation error (quaternion distance).
    pub fn quat_error(&self) -> f64 {
        quat_distance(&self.quat, &self.target_quat)
    }

    /// What the observation of this arm is computed from, with its collision indices.
    pub fn obs_input<'a>(
        &'a self,
        arm: &'a ArmModel,
        collision_indices: &'a [f64; 15],
        geometry: &'a PoseGeometry,
    ) -> ObsInput<'a> {
        ObsInput {
            shoulder: arm.shoulder_point(),
            box_half_size_m: arm.upper_arm_length_m()
                + arm.forearm_length_m()
                + arm.end_link_length_m(),
            reach_limit_m: arm.reach_limit_m(),
            tool_position: Point3::from(self.fk.tool.translation.vector),
            tool_quat: self.quat,
            arm_angle_rad: self.arm_angle_rad,
            target_position: Point3::from(self.target_tool.translation.vector),
            target_quat: self.target_quat,
            collision_indices,
            joints_rad: &self.joints,
            limits: arm.limits(),
            elbow: self.fk.elbow,
            wrist: self.fk.wrist,
            target_joints_rad: &self.target_joints_phi0,
            geometry,
        }
    }

    /// Within the curriculum's tolerances of the target ("reached").
    pub fn within_tolerances(&self, curriculum: &Curriculum) -> bool {
        self.pos_error_m() < curriculum.pos_tolerance_m
            && self.quat_error() < curriculum.quat_tolerance
    }
}

/// θ_tar of Table 3: the IK joints at `target_tool` with arm angle φ = 0, the solution nearest
/// `near_rad`; where φ = 0 has no solution, `near_rad` stands in (documented in the observation
/// spec). Training passes the drawn target joints as `near_rad`; allocates nothing.
pub fn target_joints_phi0(
    arm: &ArmModel,
    target_tool: &Isometry3<f64>,
    near_rad: &[f64; 7],
) -> [f64; 7] {
    arm.ik(target_tool, 0.0, near_rad).unwrap_or(*near_rad)
}

/// A unit quaternion as [w, x, y, z].
pub(crate) fn quat_array(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// `q` with its sign chosen to be continuous with `prev` (w ≥ 0 when there is no previous).
pub(crate) fn continuous_sign(q: [f64; 4], prev: Option<&[f64; 4]>) -> [f64; 4] {
    let d = match prev {
        Some(p) => q[0] * p[0] + q[1] * p[1] + q[2] * p[2] + q[3] * p[3],
        None => q[0],
    };
    if d < 0.0 { q.map(|c| -c) } else { q }
}

/// `a` wrapped into (−π, π].
pub(crate) fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + two_pi
    } else {
        w
    }
}

/// The index of an arm in `[right, left]` arrays.
pub(crate) fn index(side: ArmSide) -> usize {
    match side {
        ArmSide::Right => 0,
        ArmSide::Left => 1,
    }
}
