//! `ArmModel`: one 7-DOF SRS arm, everything precomputed at load for FK and analytic IK.

use std::f64::consts::{PI, TAU};
use std::fmt;

use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Which arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmSide {
    /// The arm on the robot's right (y < 0).
    Right,
    /// The arm on the robot's left (y > 0).
    Left,
}

impl ArmSide {
    /// Both arms, right first: the order of every per-arm array.
    pub const BOTH: [ArmSide; 2] = [ArmSide::Right, ArmSide::Left];

    /// The other arm.
    pub fn other(self) -> Self {
        match self {
            ArmSide::Right => ArmSide::Left,
            ArmSide::Left => ArmSide::Right,
        }
    }
}

impl fmt::Display for ArmSide {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ArmSide::Right => "right",
            ArmSide::Left => "left",
        })
    }
}

/// The four moving link roles of an arm (the paper's fifth, the body, is shared).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LinkRole {
    Shoulder,
    UpperArm,
    Forearm,
    End,
}

impl LinkRole {
    /// All four, from the body outwards.
    pub const ALL: [LinkRole; 4] = [
        LinkRole::Shoulder,
        LinkRole::UpperArm,
        LinkRole::Forearm,
        LinkRole::End,
    ];

    /// The role's key in the role map.
    pub fn key(self) -> &'static str {
        match self {
            LinkRole::Shoulder => "shoulder",
            LinkRole::UpperArm => "upper_arm",
            LinkRole::Forearm => "forearm",
            LinkRole::End => "end",
        }
    }
}

/// Joint position limits from the URDF (rad), in the role map's joint order. A `continuous`
/// joint (URDF `type="continuous"`) turns without end: it has no limit to leave, its angle is
/// read modulo 2π, and its range for sampling and normalisation is [−π, π].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    pub lower_rad: [f64; 7],
    pub upper_rad: [f64; 7],
    /// Which joints are continuous (default: none).
    pub continuous: [bool; 7],
}

impl JointLimits {
    /// Whether every joint is within its limits (bounds included; continuous joints always are).
    pub fn contains(&self, q: &[f64; 7]) -> bool {
        (0..7)
            .all(|i| self.continuous[i] || (q[i] >= self.lower_rad[i] && q[i] <= self.upper_rad[i]))
    }

    /// The middle of each joint's range (rad).
    pub fn middle_rad(&self) -> [f64; 7] {
        std::array::from_fn(|i| 0.5 * (self.lower_rad[i] + self.upper_rad[i]))
    }

    /// Joint `i`'s angle as its range reads it: a continuous joint's wrapped into [−π, π), any
    /// other's as it is.
    pub fn in_range_rad(&self, i: usize, angle_rad: f64) -> f64 {
        if self.continuous[i] {
            (angle_rad + PI).rem_euclid(TAU) - PI
        } else {
            angle_rad
        }
    }
}

/// A capsule fixed in one frame of the chain (frame `k` = after joint `k`'s rotation, 0 = world).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ChainCapsule {
    pub frame: usize,
    pub a: Point3<f64>,
    pub b: Point3<f64>,
    pub radius_m: f64,
}

/// Geometry of the arm at zero joints in the world frame, as the Paden–Kahan IK uses it.
#[derive(Clone, Debug)]
pub(crate) struct SrsGeometry {
    /// Joint axes ω1…ω7 (unit, world frame, zero joints).
    pub axes: [Vector3<f64>; 7],
    /// Shoulder point S (axes 1–3 meet here).
    pub shoulder: Point3<f64>,
    /// Elbow point E0 (on axis 4, nearest S).
    pub elbow0: Point3<f64>,
    /// Wrist point W0 (axes 5–7 meet here).
    pub wrist0: Point3<f64>,
    /// Tool pose at zero joints.
    pub tool0: Isometry3<f64>,
    /// |E0 − S| and |W0 − E0| (m).
    pub upper_arm_m: f64,
    pub forearm_m: f64,
    /// Unit vectors ⟂ ω3 and ⟂ ω7, used to read θ3 and θ7 off a rotation.
    pub perp3: Vector3<f64>,
    pub perp7: Vector3<f64>,
    /// Fallback arm-angle reference direction (⟂ ω1) for a wrist on axis 1.
    pub reference_fallback: Vector3<f64>,
    /// PK3 data for the elbow: norms of the parts of W0 − E0 and S − E0 ⟂ ω4,
    /// the squared axial offset between them and the angle θ0 from the first to the second.
    pub elbow_u_norm: f64,
    pub elbow_v_norm: f64,
    pub elbow_axial_sq: f64,
    pub elbow_theta0: f64,
}

/// One 7-DOF SRS arm of a [`DualArmRobot`](super::DualArmRobot).
#[derive(Clone, Debug)]
pub struct ArmModel {
    pub(crate) side: ArmSide,
    pub(crate) joint_names: [String; 7],
    pub(crate) tool_frame: String,
    pub(crate) link_names: [String; 4],
    pub(crate) limits: JointLimits,
    /// Transform from frame k−1 to joint k's frame at zero (frame 0 = world).
    pub(crate) joint_origins: [Isometry3<f64>; 7],
    /// Joint k's axis in its own frame.
    pub(crate) local_axes: [Unit<Vector3<f64>>; 7],
    /// Tool frame in frame 7.
    pub(crate) tool_in_frame7: Isometry3<f64>,
    /// Elbow point E0 in frame 3, wrist point W0 in frame 4.
    pub(crate) elbow_in_frame3: Point3<f64>,
    pub(crate) wrist_in_frame4: Point3<f64>,
    /// Role capsules, in `LinkRole::ALL` order.
    pub(crate) capsules: [ChainCapsule; 4],
    pub(crate) srs: SrsGeometry,
    pub(crate) end_link_m: f64,
}

impl ArmModel {
    /// Which arm this is.
    pub fn side(&self) -> ArmSide {
        self.side
    }

    /// The URDF names of the 7 joints, shoulder to wrist.
    pub fn joint_names(&self) -> &[String; 7] {
        &self.joint_names
    }

    /// The URDF name of the tool frame.
    pub fn tool_frame(&self) -> &str {
        &self.tool_frame
    }

    /// The URDF link carrying a role's capsule.
    pub fn link_name(&self, role: LinkRole) -> &str {
        &self.link_names[role as usize]
    }

    /// Joint limits from the URDF.
    pub fn limits(&self) -> &JointLimits {
        &self.limits
    }

    /// Whether `q` is within the joint limits (bounds included).
    pub fn within_limits(&self, q: &[f64; 7]) -> bool {
        self.limits.contains(q)
    }

    /// The shoulder point (axes 1–3 meet there), fixed in the world frame.
    pub fn shoulder_point(&self) -> Point3<f64> {
        self.srs.shoulder
    }

    /// Shoulder point → elbow point (m).
    pub fn upper_arm_length_m(&self) -> f64 {
        self.srs.upper_arm_m
    }

    /// How far (m) the elbow point can move while joints 1–3 move by at most `steps` (rad):
    /// each turns it about an axis through the shoulder point, so by at most its step times the
    /// point's distance from that axis: |E − S| for joints 1 and 2, and for joint 3 (the
    /// innermost, whose axis the point keeps its distance from) E0's distance from ω3, zero
    /// where the upper arm lies on axis 3 as on an ideal SRS arm.
    pub fn elbow_travel_bound_m(&self, steps: [f64; 3]) -> f64 {
        let g = &self.srs;
        let e = g.elbow0 - g.shoulder;
        let off_axis3 = (e - g.axes[2] * g.axes[2].dot(&e)).norm();
        g.upper_arm_m * (steps[0].abs() + steps[1].abs()) + off_axis3 * steps[2].abs()
    }

    /// Elbow point → wrist point (m).
    pub fn forearm_length_m(&self) -> f64 {
        self.srs.forearm_m
    }

    /// Wrist point → tool point (m).
    pub fn end_link_length_m(&self) -> f64 {
        self.end_link_m
    }

    /// The paper's reach limit r_lim: upper arm + forearm (m), the largest shoulder–wrist distance.
    pub fn reach_limit_m(&self) -> f64 {
        self.srs.upper_arm_m + self.srs.forearm_m
    }

    /// Radius of a role's capsule (m).
    pub fn capsule_radius_m(&self, role: LinkRole) -> f64 {
        self.capsules[role as usize].radius_m
    }

    /// The tool pose at zero joints (world frame).
    pub fn tool_at_zero(&self) -> Isometry3<f64> {
        self.srs.tool0
    }

    /// Joint k's axis in the world frame at zero joints (k = 0..7).
    pub fn axis_at_zero(&self, k: usize) -> Vector3<f64> {
        self.srs.axes[k]
    }

    /// Rotation of a joint's child frame: `UnitQuaternion` about the local axis.
    pub(crate) fn joint_rotation(&self, k: usize, q_rad: f64) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&self.local_axes[k], q_rad)
    }
}
