//! The 55 observations of Table 3 per arm, their layout (`ObservationSpec`) and how they are
//! computed from kinematic quantities.
//!
//! Order: S_curr (8), T_vec (pos_vec 3, quat_vec 4, quat_rev 4), C_indx (15), J_info (7 joint-limit
//! indices, elbow 3, wrist 3), R_lim (1), θ_tar (7). Switched-off groups are left out, shrinking the
//! vector; the spec then lists only the slots present.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::config::{
    ArcChoice, C_INDX_SOFTENING_M, CIndxScale, ObservationGroups, POS_VEC_SOFTENING_M, PosVecScale,
    QUAT_VEC_SOFTENING, QuatVecScale,
};
use crate::kinematics::{MarginTest, PoseGeometry, SLERP_PATH_SAMPLES, SlerpPath, dot4};
use crate::robot::JointLimits;

/// The full observation length of Table 3.
pub const FULL_OBS_DIM: usize = 55;

/// Scale of quat_vec and quat_rev: the first of 10 slerp steps changes a quaternion by at most
/// 2·sin(π/40) ≈ 0.157 (short arc) or 2·sin(π/20) ≈ 0.313 (long arc); ×5 makes them O(1).
pub const QUAT_STEP_SCALE: f64 = 5.0;
/// Slerp steps from the current toward the target orientation; q1 is the first of them.
pub const SLERP_STEPS: f64 = 10.0;
/// θ_tar is clamped to this magnitude, since the φ = 0 target solution may leave the limits.
pub const THETA_TAR_BOUND: f64 = 2.0;

/// One slot of the observation vector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObsSlot {
    /// e.g. `s_curr.pos_x`.
    pub name: String,
    /// Group as in the config (`s_curr`, `t_vec`, `quat_rev`, `c_indx`, `j_info`, `r_lim`, `theta_tar`).
    pub group: String,
    /// How the raw quantity is normalised.
    pub normalisation: String,
    /// Documented lower bound of the value.
    pub min: f32,
    /// Documented upper bound of the value.
    pub max: f32,
}

/// The layout of one arm's observation vector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObservationSpec {
    /// Groups switched on.
    pub groups: ObservationGroups,
    /// The slots in order.
    pub slots: Vec<ObsSlot>,
}

/// Everything an observation is computed from, for one arm (world frame, metres, radians).
#[derive(Clone, Copy, Debug)]
pub struct ObsInput<'a> {
    /// The arm's shoulder point (centre of the normalisation box).
    pub shoulder: Point3<f64>,
    /// Half size of the normalisation box: upper arm + forearm + end link (m).
    pub box_half_size_m: f64,
    /// Upper arm + forearm, the paper's r_lim (m).
    pub reach_limit_m: f64,
    /// Tool position.
    pub tool_position: Point3<f64>,
    /// Tool quaternion [w, x, y, z], hemisphere kept continuous by the caller.
    pub tool_quat: [f64; 4],
    /// Arm angle φ (rad).
    pub arm_angle_rad: f64,
    /// Target tool position.
    pub target_position: Point3<f64>,
    /// Target tool quaternion [w, x, y, z].
    pub target_quat: [f64; 4],
    /// The 15 collision indices.
    pub collision_indices: &'a [f64; 15],
    /// Current joints.
    pub joints_rad: &'a [f64; 7],
    /// Joint limits (continuous joints are read modulo 2π).
    pub limits: &'a JointLimits,
    /// Elbow point.
    pub elbow: Point3<f64>,
    /// Wrist point.
    pub wrist: Point3<f64>,
    /// IK joints at the target with φ = 0.
    pub target_joints_rad: &'a [f64; 7],
    /// The arm's geometry, for [`ArcChoice::Feasible`].
    pub geometry: &'a PoseGeometry,
}

impl<'a> ObsInput<'a> {
    /// The part of the input the goal-dependent slots are computed from.
    pub fn goal(&self) -> GoalInput<'a> {
        GoalInput {
            shoulder: self.shoulder,
            box_half_size_m: self.box_half_size_m,
            tool_position: self.tool_position,
            tool_quat: self.tool_quat,
            target_position: self.target_position,
            target_quat: self.target_quat,
            target_joints_rad: self.target_joints_rad,
            limits: self.limits,
            geometry: self.geometry,
        }
    }
}

/// What the goal-dependent slots (T_vec, quat_rev, θ_tar) are computed from: the arm's tool pose
/// and a target, as [`ObservationSpec::write_goal`] rewrites them for another target (hindsight
/// goals).
#[derive(Clone, Copy, Debug)]
pub struct GoalInput<'a> {
    /// The arm's shoulder point (centre of the normalisation box).
    pub shoulder: Point3<f64>,
    /// Half size of the normalisation box (m).
    pub box_half_size_m: f64,
    /// Tool position.
    pub tool_position: Point3<f64>,
    /// Tool quaternion [w, x, y, z], as observed.
    pub tool_quat: [f64; 4],
    /// Target tool position.
    pub target_position: Point3<f64>,
    /// Target tool quaternion [w, x, y, z].
    pub target_quat: [f64; 4],
    /// IK joints at the target with φ = 0.
    pub target_joints_rad: &'a [f64; 7],
    /// Joint limits (continuous joints are read modulo 2π).
    pub limits: &'a JointLimits,
    /// The arm's geometry, for [`ArcChoice::Feasible`].
    pub geometry: &'a PoseGeometry,
}

/// Tool poses checked along a straight path to the target by [`ArcChoice::Feasible`].
pub const ARC_PATH_SAMPLES: usize = SLERP_PATH_SAMPLES;
/// The margin to joint 4's and joint 6's limits that [`ArcChoice::Feasible`] asks of a straight
/// path (5°; chosen on 3 000 Table 5 tasks of seeds 1–3 among 0°, 5°, 10°: docs/experiments.md,
/// session 15).
pub const ARC_MARGIN_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// Whether the straight path from the tool to the target — position linear, orientation slerped
/// along the arc through `q_end` (±q_tar) — keeps [`ARC_MARGIN_RAD`] of [`PoseGeometry::margin_rad`]
/// at all [`ARC_PATH_SAMPLES`] points after the current pose. It stops at the first point that
/// does not (a NaN margin counts as kept, as `f64::min` skips it).
fn straight_path_keeps_margin(g: &GoalInput, q_end: &[f64; 4]) -> bool {
    let slerp = Slerp::new(&g.tool_quat, q_end);
    let test = MarginTest::new(g.limits, ARC_MARGIN_RAD);
    let d = g.target_position - g.tool_position;
    let path = SlerpPath {
        position: g.tool_position,
        delta: d,
        q0: g.tool_quat,
        q1: *q_end,
    };
    g.geometry.path_keeps_margin(&path, g.limits, &test, |k| {
        let (t, q) = slerp.path_sample(k);
        (g.tool_position + d * t, q)
    })
}

/// The first slerp steps of the arc that quat_vec follows and of the other one (quat_rev): the
/// short and the long arc (eqs. 12–13), swapped by [`ArcChoice::Feasible`] where the straight
/// path along the short arc comes within [`ARC_MARGIN_RAD`] of joint 4's or joint 6's limits (at
/// the best arm angle) and the one along the long arc does not.
fn arc_steps(g: &GoalInput, groups: &ObservationGroups) -> ([f64; 4], [f64; 4]) {
    let (short, long) = slerp_first_steps(&g.tool_quat, &g.target_quat);
    if groups.arc == ArcChoice::Feasible {
        let neg = g.target_quat.map(|c| -c);
        let (short_end, long_end) = if dot4(&g.tool_quat, &g.target_quat) >= 0.0 {
            (g.target_quat, neg)
        } else {
            (neg, g.target_quat)
        };
        // The long arc only where its path keeps the margin the short arc's does not.
        if !straight_path_keeps_margin(g, &short_end) && straight_path_keeps_margin(g, &long_end) {
            return (long, short);
        }
    }
    (short, long)
}

/// T_vec without quat_rev: pos_vec (3) and quat_vec (4), `q1` the first step of quat_vec's arc.
fn t_vec_values(g: &GoalInput, groups: &ObservationGroups, q1: &[f64; 4]) -> [f64; 7] {
    let d = g.tool_position - g.target_position;
    let v = match groups.pos_vec {
        PosVecScale::Box => d / g.box_half_size_m,
        PosVecScale::Softened => d / (d.norm() + POS_VEC_SOFTENING_M),
    };
    let step: [f64; 4] = std::array::from_fn(|i| q1[i] - g.tool_quat[i]);
    let scale = match groups.quat_vec {
        QuatVecScale::Step => QUAT_STEP_SCALE,
        QuatVecScale::Softened => 1.0 / (dot4(&step, &step).sqrt() + QUAT_VEC_SOFTENING),
    };
    [
        v.x,
        v.y,
        v.z,
        scale * step[0],
        scale * step[1],
        scale * step[2],
        scale * step[3],
    ]
}

/// quat_rev (4), `q_rev` the first step of the other arc.
fn quat_rev_values(g: &GoalInput, q_rev: &[f64; 4]) -> [f64; 4] {
    std::array::from_fn(|i| QUAT_STEP_SCALE * (q_rev[i] - g.tool_quat[i]))
}

/// θ_tar (7), clamped.
fn theta_tar_values(g: &GoalInput) -> [f64; 7] {
    std::array::from_fn(|i| {
        index_of(g.limits, i, g.target_joints_rad[i]).clamp(-THETA_TAR_BOUND, THETA_TAR_BOUND)
    })
}

/// One C_indx value from eq. 15's index c = 1 − g (g the gap d_curr − d_lim, m). c arrives
/// clamped to [0, 2], so a gap beyond 1 m reads as 1 m here too.
fn c_indx_value(c: f64, scale: CIndxScale) -> f64 {
    match scale {
        CIndxScale::Linear => c,
        CIndxScale::Softened => {
            let gap = 1.0 - c;
            1.0 - gap / (gap.abs() + C_INDX_SOFTENING_M)
        }
    }
}

/// Eq. 17 with θ_mu = 1: 2(θ − θmin)/|θmax − θmin| − 1, in [−1, 1] inside the limits.
pub fn joint_limit_index(theta: f64, lower: f64, upper: f64) -> f64 {
    2.0 * (theta - lower) / (upper - lower).abs() - 1.0
}

/// Joint `i`'s joint-limit index, a continuous joint's angle wrapped into its one-turn range.
fn index_of(limits: &JointLimits, i: usize, theta: f64) -> f64 {
    joint_limit_index(
        limits.in_range_rad(i, theta),
        limits.lower_rad[i],
        limits.upper_rad[i],
    )
}

/// Slerp from `q0` toward `q1` by fraction `t`, along the arc through `q1` as given (no sign
/// flip: pass `q1` or `−q1` to choose the short or the long arc).
pub fn slerp_along(q0: &[f64; 4], q1: &[f64; 4], t: f64) -> [f64; 4] {
    Slerp::new(q0, q1).at(t)
}

/// A slerp's parts that do not depend on the fraction, for many points along one arc.
struct Slerp {
    q0: [f64; 4],
    q1: [f64; 4],
    omega: f64,
    sin_omega: f64,
}

impl Slerp {
    fn new(q0: &[f64; 4], q1: &[f64; 4]) -> Self {
        let omega = dot4(q0, q1).clamp(-1.0, 1.0).acos();
        Self {
            q0: *q0,
            q1: *q1,
            omega,
            sin_omega: omega.sin(),
        }
    }

    /// Whether the arc has no direction: q1 = ±q0 along it (or a half-turn with no unique
    /// path); the weights are then linear in t.
    fn degenerate(&self) -> bool {
        self.sin_omega.abs() < 1e-9
    }

    fn at(&self, t: f64) -> [f64; 4] {
        if self.degenerate() {
            self.combine(1.0 - t, t)
        } else {
            self.combine(
                ((1.0 - t) * self.omega).sin() / self.sin_omega,
                (t * self.omega).sin() / self.sin_omega,
            )
        }
    }

    /// Point k of the [`ARC_PATH_SAMPLES`] points at t = k / n, k = 1..=n: (t, [`Self::at`]
    /// (t)), its weights written as sin(j ω / n), the form the arc rule has always sampled.
    fn path_sample(&self, k: usize) -> (f64, [f64; 4]) {
        let n = ARC_PATH_SAMPLES as f64;
        let t = k as f64 / n;
        let q = if self.degenerate() {
            self.combine(1.0 - t, t)
        } else {
            let sine = |j: usize| (j as f64 / n * self.omega).sin();
            self.combine(
                sine(ARC_PATH_SAMPLES - k) / self.sin_omega,
                sine(k) / self.sin_omega,
            )
        };
        (t, q)
    }

    /// w0 q0 + w1 q1, normalised.
    fn combine(&self, w0: f64, w1: f64) -> [f64; 4] {
        let out: [f64; 4] = std::array::from_fn(|i| w0 * self.q0[i] + w1 * self.q1[i]);
        let n = dot4(&out, &out).sqrt();
        if n > 0.0 { out.map(|c| c / n) } else { self.q0 }
    }
}

/// The first short-arc and long-arc slerp steps from `q` toward `q_tar` (eqs. 12–13).
pub fn slerp_first_steps(q: &[f64; 4], q_tar: &[f64; 4]) -> ([f64; 4], [f64; 4]) {
    let neg = q_tar.map(|c| -c);
    let (short, long) = if dot4(q, q_tar) >= 0.0 {
        (*q_tar, neg)
    } else {
        (neg, *q_tar)
    };
    let t = 1.0 / SLERP_STEPS;
    (slerp_along(q, &short, t), slerp_along(q, &long, t))
}

impl ObservationSpec {
    /// The layout for the given groups.
    pub fn new(groups: ObservationGroups) -> Self {
        let mut slots = Vec::with_capacity(FULL_OBS_DIM);
        let mut add = |group: &str, names: &[&str], norm: &str, min: f32, max: f32| {
            for n in names {
                slots.push(ObsSlot {
                    name: format!("{group}.{n}"),
                    group: group.to_string(),
                    normalisation: norm.to_string(),
                    min,
                    max,
                });
            }
        };
        const BOX: &str = "(p − shoulder) / (upper arm + forearm + end link)";
        if groups.s_curr {
            add("s_curr", &["pos_x", "pos_y", "pos_z"], BOX, -1.0, 1.0);
            add(
                "s_curr",
                &["quat_w"],
                "unit quaternion, sign kept continuous",
                -1.0,
                1.0,
            );
            add(
                "s_curr",
                &["quat_x", "quat_y", "quat_z"],
                "unit quaternion",
                -1.0,
                1.0,
            );
            add("s_curr", &["arm_angle"], "φ / π", -1.0, 1.0);
        }
        if groups.t_vec {
            let (norm, bound) = match groups.pos_vec {
                PosVecScale::Box => ("(p_curr − p_tar) / (upper arm + forearm + end link)", 2.0),
                PosVecScale::Softened => ("(p_curr − p_tar) / (‖p_curr − p_tar‖ + 0.05 m)", 1.0),
            };
            add(
                "t_vec",
                &["pos_vec_x", "pos_vec_y", "pos_vec_z"],
                norm,
                -bound,
                bound,
            );
            let (norm, bound) = match groups.quat_vec {
                QuatVecScale::Step => (
                    "5 · (q1 − q_curr), q1 the first of 10 short-arc slerp steps",
                    0.8,
                ),
                QuatVecScale::Softened => (
                    "(q1 − q_curr) / (‖q1 − q_curr‖ + 0.02), q1 the first of 10 short-arc slerp steps",
                    1.0,
                ),
            };
            add(
                "t_vec",
                &["quat_vec_w", "quat_vec_x", "quat_vec_y", "quat_vec_z"],
                norm,
                -bound,
                bound,
            );
        }
        if groups.quat_rev {
            add(
                "quat_rev",
                &["quat_rev_w", "quat_rev_x", "quat_rev_y", "quat_rev_z"],
                "5 · (q_rev − q_curr), q_rev the first of 10 long-arc slerp steps",
                -1.6,
                1.6,
            );
        }
        if groups.c_indx {
            let names: Vec<String> = crate::collision::MOVING_LINKS
                .iter()
                .flat_map(|m| {
                    crate::collision::OTHER_LINKS
                        .iter()
                        .map(move |o| format!("{m}_vs_other_{o}"))
                })
                .collect();
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            let norm = match groups.c_indx_scale {
                CIndxScale::Linear => "d_lim − d_curr + 1, clamped to [0, 2]",
                CIndxScale::Softened => "1 − g / (|g| + 0.05 m), g = d_curr − d_lim",
            };
            add("c_indx", &names, norm, 0.0, 2.0);
        }
        if groups.j_info {
            let names: Vec<String> = (1..=7).map(|i| format!("joint_limit_{i}")).collect();
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            add("j_info", &names, "2(θ − θmin)/|θmax − θmin| − 1", -1.0, 1.0);
            add("j_info", &["elbow_x", "elbow_y", "elbow_z"], BOX, -1.0, 1.0);
            add("j_info", &["wrist_x", "wrist_y", "wrist_z"], BOX, -1.0, 1.0);
        }
        if groups.r_lim {
            add(
                "r_lim",
                &["reach_index"],
                "‖P_wrist − P_shoulder‖ / (upper arm + forearm)",
                0.0,
                1.0,
            );
        }
        if groups.theta_tar {
            let names: Vec<String> = (1..=7).map(|i| format!("target_joint_{i}")).collect();
            let names: Vec<&str> = names.iter().map(String::as_str).collect();
            add(
                "theta_tar",
                &names,
                "2(θ_tar − θmin)/|θmax − θmin| − 1, clamped to [−2, 2]",
                -2.0,
                2.0,
            );
        }
        Self { groups, slots }
    }

    /// Length of the observation vector.
    pub fn dim(&self) -> usize {
        self.slots.len()
    }

    /// Writes the observation into `out[..self.dim()]`; allocates nothing.
    pub fn write(&self, input: &ObsInput, out: &mut [f32]) {
        let g = &self.groups;
        let mut k = 0;
        let mut push = |v: f64| {
            out[k] = v as f32;
            k += 1;
        };
        let scale = 1.0 / input.box_half_size_m;
        let rel = |p: &Point3<f64>| -> Vector3<f64> { (p - input.shoulder) * scale };
        if g.s_curr {
            let p = rel(&input.tool_position);
            p.iter().for_each(|&c| push(c));
            input.tool_quat.iter().for_each(|&c| push(c));
            push(input.arm_angle_rad / std::f64::consts::PI);
        }
        let goal = input.goal();
        let (q1, q_rev) = arc_steps(&goal, g);
        if g.t_vec {
            t_vec_values(&goal, g, &q1).into_iter().for_each(&mut push);
        }
        if g.quat_rev {
            quat_rev_values(&goal, &q_rev)
                .into_iter()
                .for_each(&mut push);
        }
        if g.c_indx {
            input
                .collision_indices
                .iter()
                .for_each(|&c| push(c_indx_value(c, g.c_indx_scale)));
        }
        if g.j_info {
            for i in 0..7 {
                push(index_of(input.limits, i, input.joints_rad[i]));
            }
            rel(&input.elbow).iter().for_each(|&c| push(c));
            rel(&input.wrist).iter().for_each(|&c| push(c));
        }
        if g.r_lim {
            push((input.wrist - input.shoulder).norm() / input.reach_limit_m);
        }
        if g.theta_tar {
            theta_tar_values(&goal).into_iter().for_each(&mut push);
        }
        debug_assert_eq!(k, self.dim());
    }

    /// Rewrites only the goal-dependent slots (T_vec, quat_rev, θ_tar) of an observation
    /// `out[..self.dim()]` written by [`Self::write`], for the target in `goal`: with the target
    /// the observation was written for, `out` is unchanged. Allocates nothing.
    pub fn write_goal(&self, goal: &GoalInput, out: &mut [f32]) {
        let g = &self.groups;
        let mut k = if g.s_curr { 8 } else { 0 };
        let (q1, q_rev) = arc_steps(goal, g);
        if g.t_vec {
            for v in t_vec_values(goal, g, &q1) {
                out[k] = v as f32;
                k += 1;
            }
        }
        if g.quat_rev {
            for v in quat_rev_values(goal, &q_rev) {
                out[k] = v as f32;
                k += 1;
            }
        }
        if g.theta_tar {
            let start = self.dim() - 7;
            for (slot, v) in out[start..start + 7].iter_mut().zip(theta_tar_values(goal)) {
                *slot = v as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_spec_has_55_slots_in_table_3_order() {
        let spec = ObservationSpec::new(ObservationGroups::default());
        assert_eq!(spec.dim(), FULL_OBS_DIM);
        assert_eq!(spec.slots[0].name, "s_curr.pos_x");
        assert_eq!(spec.slots[7].name, "s_curr.arm_angle");
        assert_eq!(spec.slots[8].name, "t_vec.pos_vec_x");
        assert_eq!(spec.slots[15].name, "quat_rev.quat_rev_w");
        assert_eq!(spec.slots[19].name, "c_indx.upper_arm_vs_other_body");
        assert_eq!(spec.slots[33].name, "c_indx.end_link_vs_other_end_link");
        assert_eq!(spec.slots[34].name, "j_info.joint_limit_1");
        assert_eq!(spec.slots[47].name, "r_lim.reach_index");
        assert_eq!(spec.slots[54].name, "theta_tar.target_joint_7");
    }

    #[test]
    fn switched_off_groups_shrink_the_vector() {
        let all = ObservationGroups::default();
        let cases = [
            (
                ObservationGroups {
                    s_curr: false,
                    ..all
                },
                8,
            ),
            (
                ObservationGroups {
                    t_vec: false,
                    ..all
                },
                7,
            ),
            (
                ObservationGroups {
                    quat_rev: false,
                    ..all
                },
                4,
            ),
            (
                ObservationGroups {
                    c_indx: false,
                    ..all
                },
                15,
            ),
            (
                ObservationGroups {
                    j_info: false,
                    ..all
                },
                13,
            ),
            (
                ObservationGroups {
                    r_lim: false,
                    ..all
                },
                1,
            ),
            (
                ObservationGroups {
                    theta_tar: false,
                    ..all
                },
                7,
            ),
        ];
        for (groups, removed) in cases {
            assert_eq!(
                ObservationSpec::new(groups).dim(),
                FULL_OBS_DIM - removed,
                "{groups:?}"
            );
        }
    }

    #[test]
    fn slerp_steps_are_a_tenth_of_the_arc() {
        // 90° about z from identity: short arc 90°, long arc 270°; quaternion half-angles 45° / 135°.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let q = [1.0, 0.0, 0.0, 0.0];
        let q_tar = [h, 0.0, 0.0, h];
        let (q1, q_rev) = slerp_first_steps(&q, &q_tar);
        let a1 = std::f64::consts::FRAC_PI_4 / 10.0;
        assert!(
            (q1[0] - a1.cos()).abs() < 1e-12 && (q1[3] - a1.sin()).abs() < 1e-12,
            "{q1:?}"
        );
        // Long arc toward −q_tar: half-angle 135° the other way round.
        let a2 = 3.0 * std::f64::consts::FRAC_PI_4 / 10.0;
        assert!(
            (q_rev[0] - a2.cos()).abs() < 1e-12 && (q_rev[3] + a2.sin()).abs() < 1e-12,
            "{q_rev:?}"
        );
    }

    #[test]
    fn the_softened_collision_index_is_one_at_contact_and_half_at_five_centimetres() {
        // c = 1 − g (eq. 15) for gaps g of 0, 5 cm, 20 cm, 1 m and −1 cm (a collision).
        for (gap, expected) in [
            (0.0, 1.0),
            (0.05, 0.5),
            (0.2, 0.2),
            (1.0, 1.0 - 1.0 / 1.05),
            (-0.01, 1.0 + 0.01 / 0.06),
        ] {
            let got = c_indx_value(1.0 - gap, CIndxScale::Softened);
            assert!((got - expected).abs() < 1e-12, "{gap}: {got} vs {expected}");
            assert_eq!(c_indx_value(1.0 - gap, CIndxScale::Linear), 1.0 - gap);
        }
    }

    /// The arc rule as it was first written (every sample's margin, then their minimum; slerp
    /// recomputed from scratch per sample) decides as the early-exit version does.
    #[test]
    fn the_early_exit_arc_test_decides_as_the_minimum_over_all_samples() {
        use rand::{Rng, SeedableRng};
        fn slerp_from_scratch(q0: &[f64; 4], q1: &[f64; 4], t: f64) -> [f64; 4] {
            let omega = dot4(q0, q1).clamp(-1.0, 1.0).acos();
            let (w0, w1) = if omega.sin().abs() < 1e-9 {
                (1.0 - t, t)
            } else {
                (
                    ((1.0 - t) * omega).sin() / omega.sin(),
                    (t * omega).sin() / omega.sin(),
                )
            };
            let out: [f64; 4] = std::array::from_fn(|i| w0 * q0[i] + w1 * q1[i]);
            let n = dot4(&out, &out).sqrt();
            if n > 0.0 { out.map(|c| c / n) } else { *q0 }
        }
        let geometry = PoseGeometry {
            shoulder: Point3::new(0.0, -0.25, 1.0),
            wrist_in_tool: Vector3::new(0.0, 0.0, -0.12),
            upper_arm_m: 0.35,
            forearm_m: 0.3,
        };
        let limits = crate::kinematics::test_limits();
        let theta = [0.0; 7];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let quat = |rng: &mut rand_chacha::ChaCha8Rng| {
            let q: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
            let n = dot4(&q, &q).sqrt();
            q.map(|c| c / n)
        };
        let (mut kept, mut not_kept) = (0, 0);
        for _ in 0..20_000 {
            let point = |rng: &mut rand_chacha::ChaCha8Rng| {
                geometry.shoulder + Vector3::from_fn(|_, _| rng.random_range(-0.6..0.6))
            };
            let g = GoalInput {
                shoulder: geometry.shoulder,
                box_half_size_m: 0.8,
                tool_position: point(&mut rng),
                tool_quat: quat(&mut rng),
                target_position: point(&mut rng),
                target_quat: quat(&mut rng),
                target_joints_rad: &theta,
                limits: &limits,
                geometry: &geometry,
            };
            for q_end in [g.target_quat, g.target_quat.map(|c| -c)] {
                let minimum = (1..=ARC_PATH_SAMPLES)
                    .map(|k| {
                        let t = k as f64 / ARC_PATH_SAMPLES as f64;
                        let p = g.tool_position + (g.target_position - g.tool_position) * t;
                        geometry.margin_rad(
                            &p,
                            &slerp_from_scratch(&g.tool_quat, &q_end, t),
                            &limits,
                        )
                    })
                    .fold(f64::INFINITY, f64::min);
                let keeps = straight_path_keeps_margin(&g, &q_end);
                assert_eq!(keeps, minimum >= ARC_MARGIN_RAD, "{g:?} {q_end:?}");
                if keeps { kept += 1 } else { not_kept += 1 }
            }
        }
        // Both answers were tested often.
        assert!(
            kept > 2_000 && not_kept > 2_000,
            "{kept} kept, {not_kept} not"
        );
    }
}
