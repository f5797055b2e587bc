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

/// Whether `x` lies in `[lo, hi]`, when it is farther than `band` from both ends.
fn clearly_in(x: f64, [lo, hi]: [f64; 2], band: f64) -> Option<bool> {
    if lo > hi || x < lo - band || x > hi + band {
        Some(false)
    } else if x > lo + band && x < hi - band {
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
        let fast = rotate_unnormalised(quat, &self.wrist_in_tool).and_then(|tool_to_wrist| {
            self.clear_answer(position, &tool_to_wrist, test, &Band::KEEPS_MARGIN)
        });
        // Undecided (near a threshold, or NaN): the exact margin; a NaN margin counts as kept,
        // as `f64::min` skips it in `margin_rad`'s callers.
        fast.unwrap_or_else(|| {
            let m = self.margin_rad(position, quat, limits);
            m.is_nan() || m >= test.margin_rad
        })
    }

    /// The fast test of [`Self::keeps_margin`] from the tool position and the tool → wrist
    /// offset (the end link rotated into the world frame): `Some` where every value it compares
    /// is farther than `band` from its threshold, `None` (undecided) where one is not or is NaN.
    fn clear_answer(
        &self,
        position: &Point3<f64>,
        tool_to_wrist: &Vector3<f64>,
        test: &MarginTest,
        band: &Band,
    ) -> Option<bool> {
        let axis = (position - self.shoulder) + tool_to_wrist;
        let d2 = axis.norm_squared();
        let (l1, l2) = (self.upper_arm_m, self.forearm_m);
        // No division on the point's own values (the reciprocals are the geometry's, hoisted out
        // of a path's loop): a rounding apart from margin_rad's, far inside the band.
        let cos4 = (d2 - l1 * l1 - l2 * l2) * (0.5 / (l1 * l2));
        if cos4.is_nan() || cos4.abs() >= 1.0 - band.cos {
            // Out of (or at the edge of) the elbow's reach, or NaN.
            return None;
        }
        if let Some([first, second]) = test.elbow {
            match (
                clearly_in(cos4, first, band.cos),
                clearly_in(cos4, second, band.cos),
            ) {
                (Some(true), _) | (_, Some(true)) => {}
                (Some(false), Some(false)) => return Some(false),
                _ => return None,
            }
        }
        let Some(threshold) = test.wrist_cos else {
            return Some(true);
        };
        // cos(γ − β) = cos γ cos β + sin γ sin β, both angles in [0, π], with d = |axis| and
        // w = |wrist_in_tool| (the end link's length, which the rotation keeps):
        //   cos γ = e / (w d), e = (tool − wrist) · axis;  cos β = a / (2 l2 d), a = l2² + d² − l1²,
        // so cos(γ − β) = (e a + √((w² d² − e²)(4 l2² d² − a²))) / (2 l2 w d²): no √d needed.
        // |cos4| < 1 makes the shoulder–elbow–wrist triangle proper, so |cos β| < 1 here.
        let w2 = self.wrist_in_tool.norm_squared();
        if w2.is_nan() || w2 <= 0.0 {
            return None;
        }
        let e = -tool_to_wrist.dot(&axis);
        let a = l2 * l2 + d2 - l1 * l1;
        let (sin_gamma2, sin_beta2) = (w2 * d2 - e * e, 4.0 * l2 * l2 * d2 - a * a);
        if sin_gamma2 < band.sine_square || sin_beta2 < band.sine_square {
            return None;
        }
        let sines = (sin_gamma2.max(0.0) * sin_beta2.max(0.0)).sqrt();
        // cos(γ − β) = numerator / denominator, compared without the division (d2 > 0 here).
        let numerator = e * a + sines;
        let denominator = 2.0 * l2 * w2.sqrt() * d2;
        if numerator > (threshold + band.cos) * denominator {
            Some(true)
        } else if numerator < (threshold - band.cos) * denominator {
            Some(false)
        } else {
            None
        }
    }

    /// [`Self::keeps_margin`] at the [`SLERP_PATH_SAMPLES`] points of a straight tool path, the
    /// position linear from `position` by `delta` and the orientation slerped from `q0` to `q1`
    /// along the arc through `q1` as given: whether every point keeps the margin, stopping at the
    /// first that does not. `sample(k)` gives point k's pose (k = 1..=N, t = k / N) as the caller
    /// computes it, and the answer is `keeps_margin` at those poses exactly: each point is first
    /// decided from a quadratic form of the slerp weights (one `sin_cos` per path instead of
    /// N + 1 sines, no quaternion per point), with a band wider than the value's error against
    /// `keeps_margin`'s own (~1e-14: [`Band::PATH`]); an undecided point is tested as
    /// `keeps_margin` tests it.
    pub fn path_keeps_margin(
        &self,
        path: &SlerpPath,
        limits: &JointLimits,
        test: &MarginTest,
        sample: impl Fn(usize) -> (Point3<f64>, [f64; 4]),
    ) -> bool {
        let exactly = |k: usize| {
            let (p, q) = sample(k);
            self.keeps_margin(&p, &q, limits, test)
        };
        let Some(sweep) = path.wrist_sweep(&self.wrist_in_tool) else {
            return (1..=SLERP_PATH_SAMPLES).all(exactly);
        };
        let n = SLERP_PATH_SAMPLES as f64;
        (1..=SLERP_PATH_SAMPLES).all(|k| {
            let t = k as f64 / n;
            let position = path.position + path.delta * t;
            sweep
                .at(k)
                .and_then(|w| self.clear_answer(&position, &w, test, &Band::PATH))
                .unwrap_or_else(|| exactly(k))
        })
    }
}

/// Points sampled along a straight tool path by [`PoseGeometry::path_keeps_margin`].
pub const SLERP_PATH_SAMPLES: usize = 32;

/// How far from its threshold a value of the fast margin test must be to decide.
#[derive(Clone, Copy, Debug)]
struct Band {
    /// In cosine.
    cos: f64,
    /// The least sin²γ · (w d)² and sin²β · (2 l2 d)² (m⁴) under the square root: nearer 0, a
    /// rounding error of the squares moves the root by far more than their own error.
    sine_square: f64,
}

impl Band {
    /// [`PoseGeometry::keeps_margin`]'s own band.
    const KEEPS_MARGIN: Self = Self {
        cos: COS_BAND,
        sine_square: f64::NEG_INFINITY,
    };
    /// The path test's band: its values differ from `keeps_margin`'s by rounding (~1e-14 in
    /// cosine, the root's error under 1e-12 above `sine_square`), so 1e-9 more in cosine decides
    /// only where `keeps_margin` decides the same way.
    const PATH: Self = Self {
        cos: COS_BAND + 1e-9,
        sine_square: 1e-12,
    };
}

/// A straight tool path: the position from `position` by `delta`, the orientation slerped from
/// `q0` to `q1` (the arc through `q1` as given).
#[derive(Clone, Copy, Debug)]
pub struct SlerpPath {
    pub position: Point3<f64>,
    pub delta: Vector3<f64>,
    pub q0: [f64; 4],
    pub q1: [f64; 4],
}

impl SlerpPath {
    /// The tool → wrist offsets of the path's points, or `None` where the arc is degenerate
    /// (sin ω < 1e-9) or a value is not finite.
    fn wrist_sweep(&self, wrist_in_tool: &Vector3<f64>) -> Option<WristSweep> {
        let dot = dot4(&self.q0, &self.q1);
        let omega = dot.clamp(-1.0, 1.0).acos();
        let sin_omega = omega.sin();
        if !sin_omega.is_finite() || sin_omega.abs() < 1e-9 {
            return None;
        }
        // sin(j ω / N), j = 0..=N, by rotating (cos, sin) of ω / N: rounding adds ~1e-16 of
        // angle per step, so each weight is within ~N · 1e-16 of the sine.
        let (s1, c1) = (omega / SLERP_PATH_SAMPLES as f64).sin_cos();
        let mut sines = [0.0; SLERP_PATH_SAMPLES + 1];
        let (mut c, mut s) = (1.0, 0.0);
        for v in sines.iter_mut().skip(1) {
            (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
            *v = s;
        }
        let f = |q: &[f64; 4]| rotation_form(q, wrist_in_tool);
        let sum: [f64; 4] = std::array::from_fn(|i| self.q0[i] + self.q1[i]);
        let (f0, f1) = (f(&self.q0), f(&self.q1));
        let sweep = WristSweep {
            f0,
            f1,
            cross: f(&sum) - f0 - f1,
            n00: dot4(&self.q0, &self.q0),
            n11: dot4(&self.q1, &self.q1),
            n01: 2.0 * dot,
            sines,
        };
        let finite = [sweep.f0, sweep.f1, sweep.cross]
            .iter()
            .all(|v| v.iter().all(|c| c.is_finite()));
        finite.then_some(sweep)
    }
}

/// R(q) w along q = a q0 + b q1 (a = sin((1 − t) ω), b = sin(t ω): the slerp's weights up to
/// the common 1 / sin ω that the normalisation takes out) as a quadratic form in (a, b).
struct WristSweep {
    f0: Vector3<f64>,
    f1: Vector3<f64>,
    /// The form's mixed term: F(q0 + q1) − F(q0) − F(q1).
    cross: Vector3<f64>,
    n00: f64,
    n11: f64,
    n01: f64,
    sines: [f64; SLERP_PATH_SAMPLES + 1],
}

impl WristSweep {
    /// The tool → wrist offset at point k (t = k / N), `None` where |q|² is not positive or
    /// cancels: on an arc near a half-turn (q1 ≈ −q0) a q0 + b q1 is a small difference of
    /// large terms, and the slerp itself is that ill-conditioned.
    fn at(&self, k: usize) -> Option<Vector3<f64>> {
        const MAX_CANCELLATION: f64 = 1e3;
        let (a, b) = (self.sines[SLERP_PATH_SAMPLES - k], self.sines[k]);
        let (aa, bb, ab) = (a * a * self.n00, b * b * self.n11, a * b * self.n01);
        let n2 = aa + bb + ab;
        (n2 > 0.0 && aa + bb + ab.abs() <= MAX_CANCELLATION * n2)
            .then(|| (self.f0 * (a * a) + self.f1 * (b * b) + self.cross * (a * b)) / n2)
    }
}

/// |q|² R(q̂) v for any quaternion q = [w, x, y, z] (q̂ = q / |q|): |q|² v + 2w (u × v) +
/// 2 u × (u × v), u = (x, y, z); homogeneous of degree 2 in q.
fn rotation_form(q: &[f64; 4], v: &Vector3<f64>) -> Vector3<f64> {
    let u = Vector3::new(q[1], q[2], q[3]);
    let uv = u.cross(v);
    v * dot4(q, q) + uv * (2.0 * q[0]) + u.cross(&uv) * 2.0
}

/// R(q̂) v for a quaternion q = [w, x, y, z] normalised on the way (v + w·t + u × t, t = 2 u ×
/// v / |q|²), `None` where |q|² is not positive or NaN.
fn rotate_unnormalised(q: &[f64; 4], v: &Vector3<f64>) -> Option<Vector3<f64>> {
    let n2 = dot4(q, q);
    if n2.is_nan() || n2 <= 0.0 {
        return None;
    }
    let u = Vector3::new(q[1], q[2], q[3]);
    let t = (2.0 / n2) * u.cross(v);
    Some(v + q[0] * t + u.cross(&t))
}

/// The dot product of two quaternions (or any four-vectors).
pub(crate) fn dot4(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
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

    /// The path test answers as `keeps_margin` at each of its points does, on random straight
    /// paths near and in the elbow's reach, arcs from 1e-8 rad to nearly a half-turn (short and
    /// long), and margins that most paths keep or most do not.
    #[test]
    fn path_keeps_margin_answers_as_keeps_margin_at_every_point() {
        let geometry = PoseGeometry {
            shoulder: Point3::new(0.1, -0.25, 1.0),
            wrist_in_tool: Vector3::new(0.0, 0.02, -0.12),
            upper_arm_m: 0.35,
            forearm_m: 0.3,
        };
        let limits = test_limits();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let unit = |rng: &mut rand_chacha::ChaCha8Rng| {
            let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            v / v.norm()
        };
        let mut counts = [0usize; 2];
        for margin in [0.0, 5.0 * PI / 180.0, 0.3, 1.0] {
            let test = MarginTest::new(&limits, margin);
            for i in 0..40_000 {
                let position = geometry.shoulder + unit(&mut rng) * rng.random_range(0.2..0.7);
                let delta = unit(&mut rng) * rng.random_range(0.0..0.5);
                let q0 =
                    UnitQuaternion::from_scaled_axis(unit(&mut rng) * rng.random_range(0.0..PI));
                let angle = [1e-8, 1e-4, 0.01, 0.3, 1.5, 3.0, PI - 1e-6][i % 7];
                let turn = UnitQuaternion::from_scaled_axis(unit(&mut rng) * angle);
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                let (a, b) = (q0.into_inner(), (turn * q0).into_inner());
                let q0 = [a.w, a.i, a.j, a.k];
                let q1 = [b.w, b.i, b.j, b.k].map(|c| sign * c);
                // The arc sampled from scratch at t = k / N.
                let omega = dot4(&q0, &q1).clamp(-1.0, 1.0).acos();
                let sample = |k: usize| {
                    let t = k as f64 / SLERP_PATH_SAMPLES as f64;
                    let (w0, w1) = if omega.sin().abs() < 1e-9 {
                        (1.0 - t, t)
                    } else {
                        (((1.0 - t) * omega).sin(), (t * omega).sin())
                    };
                    let q: [f64; 4] = std::array::from_fn(|c| w0 * q0[c] + w1 * q1[c]);
                    let n = dot4(&q, &q).sqrt();
                    (position + delta * t, q.map(|c| c / n))
                };
                let expected = (1..=SLERP_PATH_SAMPLES).all(|k| {
                    let (p, q) = sample(k);
                    geometry.keeps_margin(&p, &q, &limits, &test)
                });
                let path = SlerpPath {
                    position,
                    delta,
                    q0,
                    q1,
                };
                assert_eq!(
                    geometry.path_keeps_margin(&path, &limits, &test, sample),
                    expected,
                    "{path:?} margin {margin}"
                );
                counts[usize::from(expected)] += 1;
            }
        }
        assert!(counts[0] > 20_000 && counts[1] > 20_000, "{counts:?}");
    }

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
