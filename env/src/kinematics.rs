//! Forward kinematics of an SRS arm from its URDF joint tree: tool pose, shoulder / elbow /
//! wrist points and the role capsules, all in the world frame.

use nalgebra::{Isometry3, Point3, Quaternion, UnitQuaternion, Vector3};

use std::f64::consts::PI;

use crate::Capsule;
use crate::robot::{ArmModel, JointLimits};

/// Joint 4 (the elbow) of an SRS arm.
const ELBOW: usize = 3;
/// Joint 6 (the wrist pitch) of an SRS arm.
const WRIST: usize = 5;

/// What decides, from a tool pose alone, whether some arm angle reaches it inside the limits of
/// joints 4 and 6 (the ones the arm angle does not free: joints 1, 3, 5, 7 of the lab arm are
/// continuous, and joint 2's 240° always leave a branch).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseGeometry {
    /// Shoulder point (world frame).
    pub shoulder: Point3<f64>,
    /// Wrist point in the tool frame (fixed: joints 5–7 meet there).
    pub wrist_in_tool: Vector3<f64>,
    /// Shoulder → elbow point (m).
    pub upper_arm_m: f64,
    /// Elbow point → wrist (m).
    pub forearm_m: f64,
}

impl PoseGeometry {
    /// The geometry of `arm`, read off its forward kinematics at zero joints.
    pub fn of(arm: &ArmModel) -> Self {
        let fk = arm.fk(&[0.0; 7]);
        Self {
            shoulder: fk.shoulder,
            wrist_in_tool: (fk.tool.inverse() * fk.wrist).coords,
            upper_arm_m: (fk.elbow - fk.shoulder).norm(),
            forearm_m: (fk.wrist - fk.elbow).norm(),
        }
    }

    /// Whether some arm angle places the tool at (`position`, `quat` [w, x, y, z]) with joints 4
    /// and 6 inside `limits`. |θ4| is the angle between upper arm and forearm, fixed by the
    /// shoulder–wrist distance (law of cosines; either sign). |θ6| is the angle between forearm
    /// and end link: as φ turns, the forearm sweeps a cone of half-angle β about the
    /// shoulder–wrist line, so the smallest |θ6| is |γ − β|, γ the end link's angle to that line;
    /// θ6's sign flips with joints 5 and 7 turned by π, so the larger bound counts.
    pub fn reachable(&self, position: &Point3<f64>, quat: &[f64; 4], limits: &JointLimits) -> bool {
        self.margin_rad(position, quat, limits) >= 0.0
    }

    /// The shoulder–elbow–wrist triangle of a tool pose: the wrist point, the shoulder–wrist
    /// axis, its length and cos θ4 (law of cosines; outside [−1, 1] out of the elbow's reach).
    fn elbow_triangle(
        &self,
        position: &Point3<f64>,
        quat: &[f64; 4],
    ) -> (Point3<f64>, Vector3<f64>, f64, f64) {
        let r =
            UnitQuaternion::from_quaternion(Quaternion::new(quat[0], quat[1], quat[2], quat[3]));
        let wrist = position + r * self.wrist_in_tool;
        let axis = wrist - self.shoulder;
        let d = axis.norm();
        let (l1, l2) = (self.upper_arm_m, self.forearm_m);
        (
            wrist,
            axis,
            d,
            (d * d - l1 * l1 - l2 * l2) / (2.0 * l1 * l2),
        )
    }

    /// How far (rad) joints 4 and 6 stay inside their limits at the best arm angle for this
    /// tool pose (the smaller of the two; negative outside, −π where the wrist is out of the
    /// elbow's reach). See [`Self::reachable`].
    pub fn margin_rad(&self, position: &Point3<f64>, quat: &[f64; 4], limits: &JointLimits) -> f64 {
        let (wrist, axis, d, cos4) = self.elbow_triangle(position, quat);
        let (l1, l2) = (self.upper_arm_m, self.forearm_m);
        if !(-1.0..=1.0).contains(&cos4) {
            return -PI;
        }
        let elbow = if limits.continuous[ELBOW] {
            PI
        } else {
            let q4 = cos4.acos();
            let inside = |q: f64| (q - limits.lower_rad[ELBOW]).min(limits.upper_rad[ELBOW] - q);
            inside(q4).max(inside(-q4))
        };
        let wrist_margin = if limits.continuous[WRIST] {
            PI
        } else {
            let beta = ((l2 * l2 + d * d - l1 * l1) / (2.0 * l2 * d))
                .clamp(-1.0, 1.0)
                .acos();
            let gamma = (position - wrist).angle(&axis);
            let bound = limits.lower_rad[WRIST]
                .abs()
                .max(limits.upper_rad[WRIST].abs());
            bound - (gamma - beta).abs()
        };
        elbow.min(wrist_margin)
    }
}

/// Thresholds that decide `margin_rad ≥ m` from cosines, without the three `acos` of
/// [`PoseGeometry::margin_rad`] ([`PoseGeometry::keeps_margin`]): for one set of limits and one m.
#[derive(Clone, Copy, Debug)]
pub struct MarginTest {
    margin_rad: f64,
    /// Joint 4: |θ4| = acos(cos4) keeps the margin on either sign's interval, as cosine ranges
    /// `[lo, hi]` (empty where lo > hi); `None` for a continuous joint.
    elbow: Option<[[f64; 2]; 2]>,
    /// Joint 6: |γ − β| ≤ bound − m, as cos(γ − β) ≥ this; `None` for a continuous joint.
    wrist_cos: Option<f64>,
}

/// How far (in cosine) a value must be from a threshold for the fast test to decide; closer,
/// [`PoseGeometry::margin_rad`] decides. The cosines are exact to ~1e-8 (sin = √(1 − cos²) near
/// cos = ±1), so 1e-6 is a wide safety band and only ~1e-6 of the poses fall inside it.
const COS_BAND: f64 = 1e-6;

impl MarginTest {
    /// The thresholds of `margin_rad ≥ margin_rad` for `limits`.
    pub fn new(limits: &JointLimits, margin_rad: f64) -> Self {
        // acos(c) ∈ [a, b] ⇔ c ∈ [cos b, cos a], with [a, b] clipped to acos's range [0, π].
        let cos_range = |a: f64, b: f64| {
            let (a, b) = (a.max(0.0), b.min(PI));
            if a > b {
                [1.0, -1.0]
            } else {
                [b.cos(), a.cos()]
            }
        };
        let elbow = (!limits.continuous[ELBOW]).then(|| {
            let (lo, hi) = (limits.lower_rad[ELBOW], limits.upper_rad[ELBOW]);
            // inside(q) = min(q − lo, hi − q) ≥ m for q = |θ4| or q = −|θ4|.
            [
                cos_range(lo + margin_rad, hi - margin_rad),
                cos_range(-(hi - margin_rad), -(lo + margin_rad)),
            ]
        });
        let wrist_cos = (!limits.continuous[WRIST]).then(|| {
            let bound = limits.lower_rad[WRIST]
                .abs()
                .max(limits.upper_rad[WRIST].abs());
            let c = bound - margin_rad;
            // |γ − β| ∈ [0, π]: a negative c is never met, c ≥ π always.
            if c < 0.0 {
                2.0
            } else if c >= PI {
                -2.0
            } else {
                c.cos()
            }
        });
        Self {
            margin_rad,
            elbow,
            wrist_cos,
        }
    }
}

/// Whether `x` lies in `[lo, hi]`, when it is farther than [`COS_BAND`] from both ends.
fn clearly_in(x: f64, [lo, hi]: [f64; 2]) -> Option<bool> {
    if lo > hi || x < lo - COS_BAND || x > hi + COS_BAND {
        Some(false)
    } else if x > lo + COS_BAND && x < hi - COS_BAND {
        Some(true)
    } else {
        None
    }
}

impl PoseGeometry {
    /// `margin_rad(position, quat, limits) ≥ test`'s margin (a NaN margin counts as kept), decided
    /// from squared lengths and dot products where they are clear of the thresholds and by
    /// [`Self::margin_rad`] where not: the same answer at a fraction of the cost (no `acos`, two
    /// square roots). `quat` is [w, x, y, z], normalised here as in `margin_rad`.
    pub fn keeps_margin(
        &self,
        position: &Point3<f64>,
        quat: &[f64; 4],
        limits: &JointLimits,
        test: &MarginTest,
    ) -> bool {
        // A NaN margin counts as kept, as `f64::min` skips it in `margin_rad`'s callers.
        let exact = || {
            let m = self.margin_rad(position, quat, limits);
            m.is_nan() || m >= test.margin_rad
        };
        // The tool → wrist offset rotated by the quaternion (normalised on the way):
        // v + w·t + u × t, t = 2 u × v / |q|².
        let n2 = quat.iter().map(|c| c * c).sum::<f64>();
        if n2.is_nan() || n2 <= 0.0 {
            return exact();
        }
        let (u, v) = (Vector3::new(quat[1], quat[2], quat[3]), self.wrist_in_tool);
        let t = (2.0 / n2) * u.cross(&v);
        let tool_to_wrist = v + quat[0] * t + u.cross(&t);
        let axis = (position - self.shoulder) + tool_to_wrist;
        let d2 = axis.norm_squared();
        let (l1, l2) = (self.upper_arm_m, self.forearm_m);
        let cos4 = (d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
        if cos4.is_nan() || cos4.abs() >= 1.0 - COS_BAND {
            // Out of (or at the edge of) the elbow's reach, or NaN.
            return exact();
        }
        if let Some([first, second]) = test.elbow {
            match (clearly_in(cos4, first), clearly_in(cos4, second)) {
                (Some(true), _) | (_, Some(true)) => {}
                (Some(false), Some(false)) => return false,
                _ => return exact(),
            }
        }
        let Some(threshold) = test.wrist_cos else {
            return true;
        };
        // cos(γ − β) = cos γ cos β + sin γ sin β, both angles in [0, π], with d = |axis| and
        // w = |wrist_in_tool| (the end link's length, which the rotation keeps):
        //   cos γ = e / (w d), e = (tool − wrist) · axis;  cos β = a / (2 l2 d), a = l2² + d² − l1²,
        // so cos(γ − β) = (e a + √((w² d² − e²)(4 l2² d² − a²))) / (2 l2 w d²): no √d needed.
        // |cos4| < 1 makes the shoulder–elbow–wrist triangle proper, so |cos β| < 1 here.
        let w2 = v.norm_squared();
        if w2.is_nan() || w2 <= 0.0 {
            return exact();
        }
        let e = -tool_to_wrist.dot(&axis);
        let a = l2 * l2 + d2 - l1 * l1;
        let sines = ((w2 * d2 - e * e).max(0.0) * (4.0 * l2 * l2 * d2 - a * a).max(0.0)).sqrt();
        let cos_diff = (e * a + sines) / (2.0 * l2 * w2.sqrt() * d2);
        if cos_diff > threshold + COS_BAND {
            true
        } else if cos_diff < threshold - COS_BAND {
            false
        } else {
            exact()
        }
    }
}

/// Forward kinematics of one arm at one configuration (world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmFk {
    /// Tool frame pose.
    pub tool: Isometry3<f64>,
    /// Shoulder point (fixed).
    pub shoulder: Point3<f64>,
    /// Elbow point: on the elbow axis, nearest the shoulder point.
    pub elbow: Point3<f64>,
    /// Wrist point (axes 5–7 meet here).
    pub wrist: Point3<f64>,
    pub shoulder_link: Capsule,
    pub upper_arm: Capsule,
    pub forearm: Capsule,
    pub end_link: Capsule,
}

impl ArmModel {
    /// Forward kinematics for any finite joints (limits are not checked). Allocates nothing.
    pub fn fk(&self, q: &[f64; 7]) -> ArmFk {
        let frames = self.frames(q);
        let capsule = |i: usize| {
            let c = &self.capsules[i];
            let frame = &frames[c.frame];
            Capsule {
                a: frame * c.a,
                b: frame * c.b,
                radius_m: c.radius_m,
            }
        };
        ArmFk {
            tool: frames[7] * self.tool_in_frame7,
            shoulder: self.srs.shoulder,
            elbow: frames[3] * self.elbow_in_frame3,
            wrist: frames[4] * self.wrist_in_frame4,
            shoulder_link: capsule(0),
            upper_arm: capsule(1),
            forearm: capsule(2),
            end_link: capsule(3),
        }
    }

    /// Elbow and wrist points only (joints 1–4 place them).
    pub(crate) fn elbow_wrist(&self, q: &[f64; 7]) -> (Point3<f64>, Point3<f64>) {
        let mut frame = Isometry3::identity();
        let mut elbow = Point3::origin();
        for (k, &q_k) in q.iter().enumerate().take(4) {
            frame = self.child_frame(&frame, k, q_k);
            if k == 2 {
                elbow = frame * self.elbow_in_frame3;
            }
        }
        (elbow, frame * self.wrist_in_frame4)
    }

    /// World poses of frames 0 (world) to 7 (after joint 7).
    fn frames(&self, q: &[f64; 7]) -> [Isometry3<f64>; 8] {
        let mut frames = [Isometry3::identity(); 8];
        for k in 0..7 {
            frames[k + 1] = self.child_frame(&frames[k], k, q[k]);
        }
        frames
    }

    /// Frame k+1 from frame k: the joint's fixed origin, then its rotation about its local axis.
    #[inline]
    fn child_frame(&self, parent: &Isometry3<f64>, k: usize, q_rad: f64) -> Isometry3<f64> {
        let mut frame = parent * self.joint_origins[k];
        frame.rotation *= self.joint_rotation(k, q_rad);
        frame
    }
}

/// Joint limits of the shipped arm's kind (joints 4 and 6 bounded), for unit tests.
#[cfg(test)]
pub(crate) fn test_limits() -> JointLimits {
    let deg = PI / 180.0;
    JointLimits {
        lower_rad: [-PI, -30.0 * deg, -PI, 5.0 * deg, -PI, -130.0 * deg, -PI],
        upper_rad: [PI, 210.0 * deg, PI, 175.0 * deg, PI, 130.0 * deg, PI],
        continuous: [true, false, true, false, true, false, true],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The cosine test answers as `margin_rad ≥ m` on random poses (in and out of reach), for
    /// margins from negative to beyond either joint's range.
    #[test]
    fn keeps_margin_answers_as_margin_rad() {
        let geometry = PoseGeometry {
            shoulder: Point3::new(0.1, -0.25, 1.0),
            wrist_in_tool: Vector3::new(0.0, 0.02, -0.12),
            upper_arm_m: 0.35,
            forearm_m: 0.3,
        };
        let deg = PI / 180.0;
        let limits = test_limits();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut counts = [0usize; 2];
        for margin in [-0.5, 0.0, 5.0 * deg, 0.5, 1.6, 2.5] {
            let test = MarginTest::new(&limits, margin);
            for _ in 0..100_000 {
                let p = geometry.shoulder + Vector3::from_fn(|_, _| rng.random_range(-0.8..0.8));
                let q: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                let expected = geometry.margin_rad(&p, &q, &limits) >= margin;
                assert_eq!(
                    geometry.keeps_margin(&p, &q, &limits, &test),
                    expected,
                    "{p:?} {q:?} margin {margin}"
                );
                counts[usize::from(expected)] += 1;
            }
        }
        assert!(counts[0] > 50_000 && counts[1] > 50_000, "{counts:?}");
    }
}
