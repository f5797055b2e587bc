//! URDF + role map → validated [`ArmModel`]s and the body capsule (SPEC §3).
//!
//! Everything the kinematics needs is computed here once, at load, from the URDF's own joint
//! origins and axes: no link or joint name, length, axis direction or limit is hard-coded.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use urdf_rs::{Geometry, JointType, Robot};

use super::arm::{ChainCapsule, SrsGeometry};
use super::{ArmModel, ArmRoles, ArmSide, JointLimits, LinkRole, RobotError};
use crate::Capsule;

/// Axes of a spherical joint group must meet within this distance (m).
const INTERSECTION_TOLERANCE_M: f64 = 1e-9;
/// Two axes whose directions differ by less than this (sin of the angle) count as parallel.
const PARALLEL_TOLERANCE: f64 = 1e-6;
/// The shoulder and wrist points must be at least this far from the elbow axis (m).
const MIN_ELBOW_LEVER_M: f64 = 1e-6;

/// The URDF parsed and indexed by name, with every link's pose at zero joints.
pub(crate) struct UrdfTree {
    path: PathBuf,
    robot: Robot,
    /// Link name → index of the joint whose child it is.
    parent_joint: HashMap<String, usize>,
    /// Joint name → index.
    joint_index: HashMap<String, usize>,
    /// Link name → world pose at zero joints.
    zero_pose: HashMap<String, Isometry3<f64>>,
}

impl UrdfTree {
    pub(crate) fn read(path: &Path) -> Result<Self, RobotError> {
        let robot = urdf_rs::read_file(path).map_err(|source| RobotError::Urdf {
            path: path.to_path_buf(),
            source,
        })?;
        let parent_joint = robot
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.child.link.clone(), i))
            .collect();
        let joint_index = robot
            .joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.name.clone(), i))
            .collect();
        let mut tree = UrdfTree {
            path: path.to_path_buf(),
            robot,
            parent_joint,
            joint_index,
            zero_pose: HashMap::new(),
        };
        let link_names: Vec<String> = tree.robot.links.iter().map(|l| l.name.clone()).collect();
        for name in link_names {
            let pose = tree.compute_zero_pose(&name)?;
            tree.zero_pose.insert(name, pose);
        }
        Ok(tree)
    }

    pub(crate) fn robot_name(&self) -> &str {
        &self.robot.name
    }

    fn compute_zero_pose(&self, link: &str) -> Result<Isometry3<f64>, RobotError> {
        let mut pose = Isometry3::identity();
        let mut current = link.to_string();
        // A tree has at most as many joints above a link as it has joints.
        for _ in 0..=self.robot.joints.len() {
            match self.parent_joint.get(&current) {
                None => return Ok(pose),
                Some(&j) => {
                    let joint = &self.robot.joints[j];
                    pose = origin_isometry(&joint.origin) * pose;
                    current = joint.parent.link.clone();
                }
            }
        }
        Err(RobotError::Malformed {
            path: self.path.clone(),
            message: format!("the joints above link `{link}` form a cycle"),
        })
    }

    fn has_link(&self, name: &str) -> bool {
        self.zero_pose.contains_key(name)
    }

    fn require_link(&self, name: &str, referenced_by: String) -> Result<(), RobotError> {
        if self.has_link(name) {
            Ok(())
        } else {
            Err(RobotError::MissingLink {
                path: self.path.clone(),
                link: name.to_string(),
                referenced_by,
            })
        }
    }

    /// The nearest non-fixed joint above `link` (None: the link is fixed to the world).
    fn moving_ancestor(&self, link: &str) -> Option<usize> {
        let mut current = link;
        for _ in 0..=self.robot.joints.len() {
            let &j = self.parent_joint.get(current)?;
            let joint = &self.robot.joints[j];
            if !matches!(joint.joint_type, JointType::Fixed) {
                return Some(j);
            }
            current = &joint.parent.link;
        }
        None
    }

    /// The single collision cylinder (or capsule) of `link` as a capsule in the world frame at zero.
    fn collision_capsule(&self, link: &str, role: &str) -> Result<Capsule, RobotError> {
        let bad = |message: String| RobotError::BadCollision {
            path: self.path.clone(),
            link: link.to_string(),
            role: role.to_string(),
            message,
        };
        let l = self
            .robot
            .links
            .iter()
            .find(|l| l.name == link)
            .ok_or_else(|| RobotError::MissingLink {
                path: self.path.clone(),
                link: link.to_string(),
                referenced_by: role.to_string(),
            })?;
        let [collision] = l.collision.as_slice() else {
            return Err(bad(format!(
                "needs exactly one <collision> (a cylinder or capsule), found {}",
                l.collision.len()
            )));
        };
        let (radius, length) = match collision.geometry {
            Geometry::Cylinder { radius, length } | Geometry::Capsule { radius, length } => {
                (radius, length)
            }
            ref other => {
                return Err(bad(format!(
                    "collision geometry must be a cylinder or capsule, found {other:?}"
                )));
            }
        };
        if !(radius.is_finite() && radius > 0.0 && length.is_finite() && length >= 0.0) {
            return Err(bad(format!(
                "collision cylinder needs radius > 0 and length >= 0, found radius {radius}, length {length}"
            )));
        }
        // The cylinder's axis is its local z: the capsule's core segment.
        let to_world = self.zero_pose[link] * origin_isometry(&collision.origin);
        Ok(Capsule {
            a: to_world * Point3::new(0.0, 0.0, -0.5 * length),
            b: to_world * Point3::new(0.0, 0.0, 0.5 * length),
            radius_m: radius,
        })
    }

    /// The body capsule in the world frame; the body must be fixed to the world.
    pub(crate) fn body_capsule(&self, body_link: &str) -> Result<Capsule, RobotError> {
        self.require_link(body_link, "body_link".into())?;
        if let Some(j) = self.moving_ancestor(body_link) {
            return Err(RobotError::BodyNotFixed {
                path: self.path.clone(),
                link: body_link.to_string(),
                joint: self.robot.joints[j].name.clone(),
            });
        }
        self.collision_capsule(body_link, "body")
    }

    /// Builds and validates one arm.
    pub(crate) fn arm(&self, side: ArmSide, roles: &ArmRoles) -> Result<ArmModel, RobotError> {
        let path = &self.path;
        let not_chain = |message: String| RobotError::NotAChain {
            path: path.clone(),
            side,
            message,
        };
        let not_srs = |message: String| RobotError::NotSrs {
            path: path.clone(),
            side,
            message,
        };

        // Joints: present, revolute (limited) or continuous, with an axis.
        let mut joint_ids = [0usize; 7];
        let mut limits = JointLimits {
            lower_rad: [0.0; 7],
            upper_rad: [0.0; 7],
            continuous: [false; 7],
        };
        let mut local_axes = [Vector3::z_axis(); 7];
        for (k, name) in roles.joints.iter().enumerate() {
            let &j = self
                .joint_index
                .get(name)
                .ok_or_else(|| RobotError::MissingJoint {
                    path: path.clone(),
                    joint: name.clone(),
                    referenced_by: format!("arms.{side}.joints[{k}]"),
                })?;
            let joint = &self.robot.joints[j];
            let continuous = match joint.joint_type {
                JointType::Revolute => false,
                JointType::Continuous => true,
                _ => {
                    return Err(RobotError::NotRevolute {
                        path: path.clone(),
                        joint: name.clone(),
                        side,
                        index: k + 1,
                        found: format!("{:?}", joint.joint_type).to_lowercase(),
                    });
                }
            };
            // A continuous joint's range is one turn, for sampling and normalisation.
            let (lower, upper) = if continuous {
                (-std::f64::consts::PI, std::f64::consts::PI)
            } else {
                (joint.limit.lower, joint.limit.upper)
            };
            limits.continuous[k] = continuous;
            if !(lower.is_finite() && upper.is_finite() && lower < upper) {
                return Err(RobotError::MissingLimit {
                    path: path.clone(),
                    joint: name.clone(),
                    lower,
                    upper,
                });
            }
            limits.lower_rad[k] = lower;
            limits.upper_rad[k] = upper;
            let axis = Vector3::from(joint.axis.xyz.0);
            if !(axis.iter().all(|v| v.is_finite()) && axis.norm() > 1e-12) {
                return Err(RobotError::BadAxis {
                    path: path.clone(),
                    joint: name.clone(),
                });
            }
            local_axes[k] = Unit::new_normalize(axis);
            joint_ids[k] = j;
        }

        // One serial chain: world —fixed→ j1 → … → j7 —fixed→ tool.
        for k in 0..7 {
            let joint = &self.robot.joints[joint_ids[k]];
            let above = self.moving_ancestor(&joint.parent.link);
            let expected = if k == 0 { None } else { Some(joint_ids[k - 1]) };
            if above != expected {
                let above_name = above.map_or("none (fixed to the world)".to_string(), |a| {
                    format!("`{}`", self.robot.joints[a].name)
                });
                return Err(not_chain(match expected {
                    None => format!(
                        "joint 1 `{}` must hang off the fixed base, but the moving joint above it is {above_name}",
                        joint.name
                    ),
                    Some(e) => format!(
                        "joint {} `{}` must follow joint {} `{}`, but the moving joint above it is {above_name}",
                        k + 1,
                        joint.name,
                        k,
                        self.robot.joints[e].name
                    ),
                }));
            }
        }
        self.require_link(&roles.tool_frame, format!("arms.{side}.tool_frame"))?;
        if self.moving_ancestor(&roles.tool_frame) != Some(joint_ids[6]) {
            return Err(not_chain(format!(
                "tool frame `{}` must be fixed to the child of joint 7 `{}`",
                roles.tool_frame, roles.joints[6]
            )));
        }

        // Frame k at zero joints = joint k's frame (its rotation is the identity there).
        let mut frames = [Isometry3::identity(); 8];
        let mut joint_origins = [Isometry3::identity(); 7];
        for k in 0..7 {
            let joint = &self.robot.joints[joint_ids[k]];
            frames[k + 1] = self.zero_pose[&joint.child.link];
            joint_origins[k] = frames[k].inverse() * frames[k + 1];
        }
        let tool0 = self.zero_pose[&roles.tool_frame];
        let tool_in_frame7 = frames[7].inverse() * tool0;
        let axes: [Vector3<f64>; 7] =
            std::array::from_fn(|k| frames[k + 1].rotation * local_axes[k].into_inner());
        let points: [Point3<f64>; 7] =
            std::array::from_fn(|k| Point3::from(frames[k + 1].translation.vector));

        // Spherical shoulder and wrist, and an elbow that changes the shoulder–wrist distance.
        for (a, b) in [(0, 1), (1, 2), (4, 5), (5, 6)] {
            if axes[a].cross(&axes[b]).norm() < PARALLEL_TOLERANCE {
                return Err(not_srs(format!(
                    "axes of joints {} `{}` and {} `{}` are parallel",
                    a + 1,
                    roles.joints[a],
                    b + 1,
                    roles.joints[b]
                )));
            }
        }
        let shoulder = common_point(&axes[0..3], &points[0..3]).map_err(|distance| {
            not_srs(format!(
                "axes of joints 1–3 ({}, {}, {}) do not meet in a point: {distance:.3e} m apart (tolerance {INTERSECTION_TOLERANCE_M:e} m)",
                roles.joints[0], roles.joints[1], roles.joints[2]
            ))
        })?;
        let wrist0 = common_point(&axes[4..7], &points[4..7]).map_err(|distance| {
            not_srs(format!(
                "axes of joints 5–7 ({}, {}, {}) do not meet in a point: {distance:.3e} m apart (tolerance {INTERSECTION_TOLERANCE_M:e} m)",
                roles.joints[4], roles.joints[5], roles.joints[6]
            ))
        })?;
        let w4 = axes[3];
        let elbow0 = points[3] + w4 * w4.dot(&(shoulder - points[3]));
        let elbow_u = wrist0 - elbow0;
        let elbow_v = shoulder - elbow0;
        let elbow_u_perp = elbow_u - w4 * w4.dot(&elbow_u);
        let elbow_v_perp = elbow_v - w4 * w4.dot(&elbow_v);
        if elbow_v_perp.norm() < MIN_ELBOW_LEVER_M || elbow_u_perp.norm() < MIN_ELBOW_LEVER_M {
            return Err(not_srs(format!(
                "the axis of joint 4 `{}` passes through the shoulder or wrist point, so it cannot act as an elbow",
                roles.joints[3]
            )));
        }

        // Role capsules, each in the frame of the last arm joint above its link.
        let mut capsules = [ChainCapsule {
            frame: 0,
            a: Point3::origin(),
            b: Point3::origin(),
            radius_m: 0.0,
        }; 4];
        let link_names = [
            roles.links.shoulder.clone(),
            roles.links.upper_arm.clone(),
            roles.links.forearm.clone(),
            roles.links.end.clone(),
        ];
        for (role, link) in LinkRole::ALL.iter().zip(&link_names) {
            self.require_link(link, format!("arms.{side}.links.{}", role.key()))?;
            let frame = match self.moving_ancestor(link) {
                None => 0,
                Some(j) => match joint_ids.iter().position(|&id| id == j) {
                    Some(k) => k + 1,
                    None => {
                        return Err(not_chain(format!(
                            "link `{link}` ({}) is moved by joint `{}`, which is not one of this arm's joints",
                            role.key(),
                            self.robot.joints[j].name
                        )));
                    }
                },
            };
            let world = self.collision_capsule(link, role.key())?;
            let to_frame = frames[frame].inverse();
            capsules[*role as usize] = ChainCapsule {
                frame,
                a: to_frame * world.a,
                b: to_frame * world.b,
                radius_m: world.radius_m,
            };
        }

        let reference_fallback = (axes[1] - axes[0] * axes[0].dot(&axes[1])).normalize();
        let srs = SrsGeometry {
            axes,
            shoulder,
            elbow0,
            wrist0,
            tool0,
            upper_arm_m: (elbow0 - shoulder).norm(),
            forearm_m: (wrist0 - elbow0).norm(),
            perp3: perpendicular(&axes[2]),
            perp7: perpendicular(&axes[6]),
            reference_fallback,
            elbow_u_norm: elbow_u_perp.norm(),
            elbow_v_norm: elbow_v_perp.norm(),
            elbow_axial_sq: w4.dot(&(elbow_u - elbow_v)).powi(2),
            elbow_theta0: w4
                .dot(&elbow_u_perp.cross(&elbow_v_perp))
                .atan2(elbow_u_perp.dot(&elbow_v_perp)),
        };
        Ok(ArmModel {
            side,
            joint_names: std::array::from_fn(|k| roles.joints[k].clone()),
            tool_frame: roles.tool_frame.clone(),
            link_names,
            limits,
            joint_origins,
            local_axes,
            tool_in_frame7,
            elbow_in_frame3: frames[3].inverse() * elbow0,
            wrist_in_frame4: frames[4].inverse() * wrist0,
            capsules,
            end_link_m: (Point3::from(tool0.translation.vector) - wrist0).norm(),
            srs,
        })
    }
}

/// The URDF `<origin>` as an isometry (rpy: R = Rz(yaw)·Ry(pitch)·Rx(roll)).
fn origin_isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

/// The point nearest (least squares) to the lines through `points` along unit `axes`;
/// `Err(largest distance)` if some line misses it by more than the tolerance.
fn common_point(axes: &[Vector3<f64>], points: &[Point3<f64>]) -> Result<Point3<f64>, f64> {
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for (w, r) in axes.iter().zip(points) {
        let projector = Matrix3::identity() - w * w.transpose();
        a += projector;
        b += projector * r.coords;
    }
    let x = Point3::from(a.try_inverse().ok_or(f64::INFINITY)? * b);
    let distance = axes
        .iter()
        .zip(points)
        .map(|(w, r)| {
            let d = x - r;
            (d - w * w.dot(&d)).norm()
        })
        .fold(0.0, f64::max);
    if distance <= INTERSECTION_TOLERANCE_M {
        Ok(x)
    } else {
        Err(distance)
    }
}

/// A unit vector perpendicular to the unit vector `w`.
fn perpendicular(w: &Vector3<f64>) -> Vector3<f64> {
    let least_aligned = if w.x.abs() <= w.y.abs() && w.x.abs() <= w.z.abs() {
        Vector3::x()
    } else if w.y.abs() <= w.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    w.cross(&least_aligned).normalize()
}
