//! Analytic inverse kinematics of an SRS arm with the arm angle φ, solved with Paden–Kahan
//! subproblems on the URDF's own axes (`notes/paden-kahan.md`), and φ read back from joints.
//!
//! φ is the swivel of the elbow about the shoulder–wrist line u, zero when the elbow lies in the
//! plane spanned by u and joint 1's axis ω1 (on the side of ω1's part ⟂ u), positive by the
//! right-hand rule about u (shoulder → wrist). Where u ∥ ω1 that plane is undefined and a fixed
//! direction ⟂ ω1 (ω2 at zero joints, made ⟂ ω1) takes ω1's place.

use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Matrix3, Vector3};
use thiserror::Error;

use crate::paden_kahan::{Angle, decompose_spherical, rotate, rotation_matrix};
use crate::robot::ArmModel;

/// The tool quaternion's norm may differ from 1 by this much.
const UNIT_QUATERNION_TOLERANCE: f64 = 1e-6;
/// Within this angle (rad) of a straight or fully folded elbow the arm angle is undefined.
const ELBOW_SINGULAR_RAD: f64 = 1e-6;
/// Below this, ω1's part ⟂ u is too short to define the reference plane.
const REFERENCE_TOLERANCE: f64 = 1e-6;

/// Why no joint angles came back.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum IkError {
    /// An input holds a NaN or an infinity.
    #[error("IK input `{what}` is not finite")]
    NonFinite { what: &'static str },
    /// The tool orientation is not a unit quaternion.
    #[error(
        "tool orientation quaternion has norm {norm}, expected 1 (±{UNIT_QUATERNION_TOLERANCE:e})"
    )]
    NonUnitQuaternion { norm: f64 },
    /// The wrist point the pose implies is too far from (or too near) the shoulder.
    #[error(
        "unreachable: the wrist point is {distance_m:.6} m from the shoulder, the arm reaches {min_m:.6}..{max_m:.6} m"
    )]
    Unreachable {
        distance_m: f64,
        min_m: f64,
        max_m: f64,
    },
    /// The elbow would be (within 1e-6 rad of) straight or fully folded: the arm angle is undefined.
    #[error(
        "elbow singular: the arm would be fully {} (wrist {distance_m:.6} m from the shoulder)",
        if *stretched { "stretched" } else { "folded" }
    )]
    ElbowSingular { stretched: bool, distance_m: f64 },
    /// Non-orthogonal shoulder or wrist axes cannot produce the required rotation.
    #[error(
        "the {group} joints cannot produce the required orientation (their axes are not orthogonal)"
    )]
    OrientationUnreachable { group: &'static str },
}

impl ArmModel {
    /// Joint angles placing the tool at `tool` (world frame) with arm angle `arm_angle_rad`.
    ///
    /// Of the shoulder × wrist branches (and the elbow roots within the elbow's limits) the one
    /// nearest `near` (sum of squared joint differences) is returned, each joint taken among its
    /// 2π-equivalents nearest `near`. The solution is **not** checked against the joint limits:
    /// callers decide what a violation means (see [`ArmModel::within_limits`]); when no elbow root
    /// is within the elbow's limits, the root nearest them is used. At a shoulder (wrist)
    /// singularity, where only a sum of joints 1 and 3 (5 and 7) is defined, joint 1 (5) keeps
    /// `near`'s value. Never returns NaN; never panics.
    pub fn ik(
        &self,
        tool: &Isometry3<f64>,
        arm_angle_rad: f64,
        near: &[f64; 7],
    ) -> Result<[f64; 7], IkError> {
        check_tool(tool)?;
        check_solve_inputs(arm_angle_rad, near)?;
        self.pose_unchecked(tool)?
            .solve_unchecked(arm_angle_rad, near)
    }

    /// The part of [`ArmModel::ik`] that does not depend on the arm angle, for solving one tool
    /// pose at many arm angles ([`PoseIk::solve`]; the same solutions as `ik`, to the bit).
    /// Errs where `ik` errs at every arm angle: a non-finite or non-unit pose, a wrist point out
    /// of reach, a straight or folded elbow.
    pub fn ik_pose(&self, tool: &Isometry3<f64>) -> Result<PoseIk<'_>, IkError> {
        check_tool(tool)?;
        self.pose_unchecked(tool)
    }

    fn pose_unchecked(&self, tool: &Isometry3<f64>) -> Result<PoseIk<'_>, IkError> {
        let quaternion = tool.rotation.quaternion();
        let norm = quaternion.norm();
        if (norm - 1.0).abs() > UNIT_QUATERNION_TOLERANCE {
            return Err(IkError::NonUnitQuaternion { norm });
        }
        let g = &self.srs;
        let rotation = nalgebra::UnitQuaternion::new_unchecked(quaternion / norm);
        // Rigid motion of the whole chain: G = T·T0⁻¹; joints 5–7 fix the wrist point.
        let motion = *(rotation * g.tool0.rotation.inverse())
            .to_rotation_matrix()
            .matrix();
        let wrist =
            tool.translation.vector + motion * (g.wrist0 - g.tool0.translation.vector).coords;
        let shoulder_to_wrist = wrist - g.shoulder.coords;
        let distance_m = shoulder_to_wrist.norm();

        // Elbow (PK3): rotate W0 about axis 4 until it is `distance_m` from S.
        let (u_n, v_n) = (g.elbow_u_norm, g.elbow_v_norm);
        let min_m = ((u_n - v_n).powi(2) + g.elbow_axial_sq).sqrt();
        let max_m = ((u_n + v_n).powi(2) + g.elbow_axial_sq).sqrt();
        let planar_sq = distance_m * distance_m - g.elbow_axial_sq;
        let cos_spread = (u_n * u_n + v_n * v_n - planar_sq) / (2.0 * u_n * v_n);
        // Written so that a NaN is unreachable too.
        if cos_spread.is_nan() || cos_spread.abs() > 1.0 {
            return Err(IkError::Unreachable {
                distance_m,
                min_m,
                max_m,
            });
        }
        let spread = cos_spread.acos();
        if !(ELBOW_SINGULAR_RAD..=PI - ELBOW_SINGULAR_RAD).contains(&spread) {
            return Err(IkError::ElbowSingular {
                stretched: spread > 0.5 * PI,
                distance_m,
            });
        }
        let (lower, upper) = (self.limits.lower_rad[3], self.limits.upper_rad[3]);
        let u = shoulder_to_wrist / distance_m;
        // The elbow point's circle about u (its centre `along` u, its radius), and the φ = 0
        // direction on it.
        let (l_se, l_ew) = (g.upper_arm_m, g.forearm_m);
        let along = (l_se * l_se + distance_m * distance_m - l_ew * l_ew) / (2.0 * distance_m);
        let s = g.shoulder.coords;
        let rads = [g.elbow_theta0 + spread, g.elbow_theta0 - spread];
        let outside = rads.map(|r| distance_outside_mod_tau(r, lower, upper));
        let best_outside = outside[0].min(outside[1]);
        // Both roots compete only when both lie within the elbow's limits; the other one's
        // frames are not built.
        let roots = std::array::from_fn(|i| {
            (outside[i] <= best_outside).then(|| {
                let elbow = Angle::from_rad(rads[i]);
                let wrist_after_elbow =
                    g.elbow0.coords + rotate(&g.axes[3], elbow, &(g.wrist0 - g.elbow0));
                ElbowRoot {
                    rad: rads[i],
                    zero_frame_t: frame(&(g.elbow0.coords - s), &(wrist_after_elbow - s))
                        .transpose(),
                    elbow_rotation_t: rotation_matrix(&g.axes[3], elbow).transpose(),
                }
            })
        });
        Ok(PoseIk {
            arm: self,
            motion,
            u,
            wrist_from_shoulder: u * distance_m,
            along,
            radius: (l_se * l_se - along * along).max(0.0).sqrt(),
            reference: self.reference_direction(&u),
            roots,
        })
    }

    /// The arm angle φ of a configuration (rad, in (−π, π]).
    pub fn arm_angle(&self, q: &[f64; 7]) -> f64 {
        let (elbow, wrist) = self.elbow_wrist(q);
        let g = &self.srs;
        let shoulder_to_wrist = wrist - g.shoulder;
        let distance = shoulder_to_wrist.norm();
        if distance < 1e-12 {
            return 0.0;
        }
        let u = shoulder_to_wrist / distance;
        let n = self.reference_direction(&u);
        let to_elbow = elbow - g.shoulder;
        let b = to_elbow - u * u.dot(&to_elbow);
        u.dot(&n.cross(&b)).atan2(n.dot(&b))
    }

    /// The unit direction ⟂ u towards the φ = 0 elbow.
    fn reference_direction(&self, u: &Vector3<f64>) -> Vector3<f64> {
        let g = &self.srs;
        let n = g.axes[0] - u * u.dot(&g.axes[0]);
        let norm = n.norm();
        if norm >= REFERENCE_TOLERANCE {
            return n / norm;
        }
        let m = g.reference_fallback - u * u.dot(&g.reference_fallback);
        m.normalize()
    }
}

/// One elbow root of a pose and what it fixes whatever the arm angle.
#[derive(Clone, Copy, Debug)]
struct ElbowRoot {
    rad: f64,
    /// The zero-joint frame [E0 − S, W4 − S], transposed, with joint 4 at this root.
    zero_frame_t: Matrix3<f64>,
    /// Joint 4's rotation at this root, transposed.
    elbow_rotation_t: Matrix3<f64>,
}

/// A tool pose prepared for the IK at any arm angle ([`ArmModel::ik_pose`]).
#[derive(Clone, Copy, Debug)]
pub struct PoseIk<'a> {
    arm: &'a ArmModel,
    motion: Matrix3<f64>,
    /// The unit shoulder–wrist direction.
    u: Vector3<f64>,
    wrist_from_shoulder: Vector3<f64>,
    along: f64,
    radius: f64,
    /// The unit direction ⟂ u towards the φ = 0 elbow.
    reference: Vector3<f64>,
    /// The elbow roots that compete (nearest joint 4's limits), in the order tried.
    roots: [Option<ElbowRoot>; 2],
}

impl PoseIk<'_> {
    /// [`ArmModel::ik`] of this pose at `arm_angle_rad`, nearest `near`.
    pub fn solve(&self, arm_angle_rad: f64, near: &[f64; 7]) -> Result<[f64; 7], IkError> {
        check_solve_inputs(arm_angle_rad, near)?;
        self.solve_unchecked(arm_angle_rad, near)
    }

    fn solve_unchecked(&self, arm_angle_rad: f64, near: &[f64; 7]) -> Result<[f64; 7], IkError> {
        let mut best: Option<([f64; 7], f64)> = None;
        let mut error = None;
        for root in self.roots.iter().flatten() {
            match self.solve_with_elbow(root, arm_angle_rad, near) {
                Ok(q) => {
                    let cost = squared_distance(&q, near);
                    if best.as_ref().is_none_or(|(_, c)| cost < *c) {
                        best = Some((q, cost));
                    }
                }
                // The other elbow root may still work (non-orthogonal axes).
                Err(e) => error = Some(e),
            }
        }
        match (best, error) {
            (Some((q, _)), _) => Ok(q),
            (None, Some(e)) => Err(e),
            // Unreachable: one root always has the smallest distance outside the limits.
            (None, None) => Err(IkError::OrientationUnreachable { group: "elbow" }),
        }
    }

    /// The elbow point's offset from the shoulder point in the solution at `arm_angle_rad`: on
    /// its circle about u, swivelled by φ from the reference plane (the same for both roots).
    pub fn elbow_offset(&self, arm_angle_rad: f64) -> Vector3<f64> {
        let (u, n) = (&self.u, &self.reference);
        let swivel = Angle::from_rad(arm_angle_rad);
        u * self.along + (n * swivel.cos + u.cross(n) * swivel.sin) * self.radius
    }

    /// Shoulder and wrist for one elbow root; the best shoulder and wrist branches.
    fn solve_with_elbow(
        &self,
        root: &ElbowRoot,
        arm_angle_rad: f64,
        near: &[f64; 7],
    ) -> Result<[f64; 7], IkError> {
        let g = &self.arm.srs;
        let to_elbow = self.elbow_offset(arm_angle_rad);
        // The shoulder rotation takes (E0 − S, W4 − S) to (E − S, W − S).
        let shoulder_rotation = frame(&to_elbow, &self.wrist_from_shoulder) * root.zero_frame_t;
        let wrist_rotation = root.elbow_rotation_t * shoulder_rotation.transpose() * self.motion;

        let shoulder = decompose_spherical(
            [&g.axes[0], &g.axes[1], &g.axes[2]],
            &g.perp3,
            &shoulder_rotation,
            near[0],
        )
        .map_err(|_| IkError::OrientationUnreachable { group: "shoulder" })?;
        let wrist = decompose_spherical(
            [&g.axes[4], &g.axes[5], &g.axes[6]],
            &g.perp7,
            &wrist_rotation,
            near[4],
        )
        .map_err(|_| IkError::OrientationUnreachable { group: "wrist" })?;

        let mut q = [0.0; 7];
        q[..3].copy_from_slice(&nearest_branch(
            &shoulder.branches[..shoulder.count],
            &near[..3],
        ));
        q[3] = nearest_equivalent(root.rad, near[3]);
        q[4..].copy_from_slice(&nearest_branch(&wrist.branches[..wrist.count], &near[4..]));
        Ok(q)
    }
}

fn check_tool(tool: &Isometry3<f64>) -> Result<(), IkError> {
    if !tool.translation.vector.iter().all(|v| v.is_finite()) {
        return Err(IkError::NonFinite { what: "position" });
    }
    if !tool
        .rotation
        .quaternion()
        .coords
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(IkError::NonFinite { what: "quaternion" });
    }
    Ok(())
}

fn check_solve_inputs(arm_angle_rad: f64, near: &[f64; 7]) -> Result<(), IkError> {
    if !arm_angle_rad.is_finite() {
        return Err(IkError::NonFinite { what: "arm angle" });
    }
    if !near.iter().all(|v| v.is_finite()) {
        return Err(IkError::NonFinite {
            what: "near joints",
        });
    }
    Ok(())
}

/// The orthonormal frame [â, b̂⊥, â × b̂⊥] (a, b not parallel).
fn frame(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    let a_hat = a.normalize();
    let b_perp = (b - a_hat * a_hat.dot(b)).normalize();
    Matrix3::from_columns(&[a_hat, b_perp, a_hat.cross(&b_perp)])
}

/// Of the branches (each joint moved to its 2π-equivalent nearest `near`), the nearest.
fn nearest_branch(branches: &[[f64; 3]], near: &[f64]) -> [f64; 3] {
    let mut best = [near[0], near[1], near[2]];
    let mut best_cost = f64::INFINITY;
    for branch in branches {
        let q: [f64; 3] = std::array::from_fn(|i| nearest_equivalent(branch[i], near[i]));
        let cost: f64 = (0..3).map(|i| (q[i] - near[i]).powi(2)).sum();
        if cost < best_cost {
            best = q;
            best_cost = cost;
        }
    }
    best
}

/// The angle equal to `angle` modulo 2π nearest `near`.
#[inline]
fn nearest_equivalent(angle: f64, near: f64) -> f64 {
    let delta = angle - near;
    near + (delta - TAU * (delta / TAU).round())
}

fn squared_distance(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    (0..7).map(|i| (a[i] - b[i]).powi(2)).sum()
}

/// How far (rad) the nearest 2π-equivalent of `angle` lies outside [lower, upper] (0 inside).
fn distance_outside_mod_tau(angle: f64, lower: f64, upper: f64) -> f64 {
    let t = lower + (angle - lower).rem_euclid(TAU);
    if t <= upper {
        0.0
    } else {
        (t - upper).min(lower + TAU - t)
    }
}
