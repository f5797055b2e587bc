//! `kinematics::PoseGeometry::margin_rad` against the analytic IK, and the arc choice of quat_vec
//! (`env.observation.arc = "feasible"`) that it drives.

use std::f64::consts::{PI, TAU};
use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::config::{ArcChoice, EnvConfig, ObservationGroups, QuatVecScale, Scenario};
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::kinematics::PoseGeometry;
use dual_arm_env::observation::{ARC_MARGIN_RAD, ARC_PATH_SAMPLES, slerp_along};
use dual_arm_env::{ArmModel, ArmSide, DualArmRobot};
use nalgebra::{Isometry3, Point3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn robot(role_map: &str) -> Arc<DualArmRobot> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(role_map);
    Arc::new(DualArmRobot::load(&path).expect("shipped robot loads"))
}

fn quat(tool: &Isometry3<f64>) -> [f64; 4] {
    let q = tool.rotation.quaternion();
    [q.w, q.i, q.j, q.k]
}

/// Over a sweep of arm angles, the IK solutions that place the tool: the largest distance by
/// which joints 4 and 6 both stay inside their limits (negative: some joint outside at every φ;
/// −∞: no solution places the tool).
fn best_margin_over_sweep(arm: &ArmModel, tool: &Isometry3<f64>, near: &[f64; 7]) -> f64 {
    const SWEEP: usize = 1_440;
    let l = arm.limits();
    let inside = |k: usize, q: f64| (q - l.lower_rad[k]).min(l.upper_rad[k] - q);
    let mut best = f64::NEG_INFINITY;
    for k in 0..SWEEP {
        let phi = -PI + k as f64 * TAU / SWEEP as f64;
        let Ok(s) = arm.ik(tool, phi, near) else {
            continue;
        };
        let at = arm.fk(&s).tool;
        if (at.translation.vector - tool.translation.vector).norm() < 1e-6
            && at.rotation.angle_to(&tool.rotation) < 1e-6
        {
            // The IK returns each joint's 2π-equivalent nearest `near`; θ6 and −θ6 (joints 5 and
            // 7 turned by π) reach the same pose.
            let wrap = |a: f64| (a + PI).rem_euclid(TAU) - PI;
            let (q4, q6) = (wrap(s[3]), wrap(s[5]));
            let wrist = inside(5, q6).max(inside(5, -q6));
            best = best.max(inside(3, q4).min(wrist));
        }
    }
    best
}

#[test]
fn the_margin_agrees_with_an_arm_angle_sweep_of_the_ik() {
    for role_map in ["dual_arm.toml", "dual_arm_iiwa.toml"] {
        let robot = robot(role_map);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for side in ArmSide::BOTH {
            let arm = robot.arm(side);
            let geometry = PoseGeometry::of(arm);
            let (mut reachable, mut unreachable) = (0, 0);
            for _ in 0..150 {
                // Joints 4 and 6 over the whole turn: poses on both sides of the limits.
                let q: [f64; 7] = std::array::from_fn(|_| rng.random_range(-PI..PI));
                let tool = arm.fk(&q).tool;
                // The IK takes each joint's 2π-equivalent nearest `near`: an elbow near its limits
                // keeps an in-limit root from being shifted out by 2π.
                let mut near = q;
                let l = arm.limits();
                near[3] = q[3].abs().clamp(l.lower_rad[3], l.upper_rad[3]);
                let swept = best_margin_over_sweep(arm, &tool, &near);
                let position = Point3::from(tool.translation.vector);
                let margin = geometry.margin_rad(&position, &quat(&tool), l);
                // The sweep's grid (0.25°) bounds the agreement.
                assert!(
                    (margin - swept).abs() < 3e-3,
                    "{role_map} {side:?} {q:?}: sweep {swept}, closed form {margin}"
                );
                let got = geometry.reachable(&position, &quat(&tool), l);
                assert_eq!(got, margin >= 0.0);
                reachable += usize::from(swept > 0.01);
                unreachable += usize::from(swept < -0.01);
            }
            assert!(
                reachable >= 10 && unreachable >= 10,
                "{role_map} {side:?}: {reachable} / {unreachable}"
            );
        }
    }
}

#[test]
fn feasible_arc_swaps_quat_vec_and_quat_rev_where_only_the_long_path_keeps_the_margin() {
    let robot = robot("dual_arm.toml");
    let config = |arc| EnvConfig {
        observation: ObservationGroups {
            // Both scaled by 5: a swap exchanges the values exactly.
            quat_vec: QuatVecScale::Step,
            arc,
            ..ObservationGroups::default()
        },
        scenario: Scenario::Random,
        ..EnvConfig::default()
    };
    let mut short = DualArmEnv::new(Arc::clone(&robot), &config(ArcChoice::Short), 4, 1.0).unwrap();
    let mut feasible =
        DualArmEnv::new(Arc::clone(&robot), &config(ArcChoice::Feasible), 4, 1.0).unwrap();
    const QUAT_VEC: std::ops::Range<usize> = 11..15;
    const QUAT_REV: std::ops::Range<usize> = 15..19;
    let (mut swapped, mut kept) = (0, 0);
    for _ in 0..300 {
        short.reset(1.0).unwrap();
        feasible.reset(1.0).unwrap();
        for side in ArmSide::BOTH {
            let arm = robot.arm(side);
            let geometry = PoseGeometry::of(arm);
            let (s, f) = (short.observation(side), feasible.observation(side));
            assert_eq!(s.len(), f.len());
            // The same task: everything but the two quaternion steps agrees.
            for k in (0..s.len()).filter(|k| !QUAT_VEC.contains(k) && !QUAT_REV.contains(k)) {
                assert_eq!(s[k], f[k], "slot {k}");
            }
            // The rule, from the tool poses: the straight path along the short arc comes within
            // ARC_MARGIN_RAD of the limits, the one along the long arc does not.
            let tool = short.tool_pose(side);
            let goal = short.goal(side);
            let q = tool.quat;
            let q_tar = goal.pose.quat;
            let dot: f64 = q.iter().zip(&q_tar).map(|(a, b)| a * b).sum();
            let neg = q_tar.map(|c| -c);
            let (short_end, long_end) = if dot >= 0.0 {
                (q_tar, neg)
            } else {
                (neg, q_tar)
            };
            let p0 = Point3::from(tool.position_m);
            let p1 = Point3::from(goal.pose.position_m);
            let path_margin = |end: &[f64; 4]| {
                (1..=ARC_PATH_SAMPLES)
                    .map(|k| {
                        let t = k as f64 / ARC_PATH_SAMPLES as f64;
                        let q_t = slerp_along(&q, end, t);
                        geometry.margin_rad(&(p0 + (p1 - p0) * t), &q_t, arm.limits())
                    })
                    .fold(f64::INFINITY, f64::min)
            };
            let swap = path_margin(&short_end) < ARC_MARGIN_RAD
                && path_margin(&long_end) >= ARC_MARGIN_RAD;
            if swap {
                assert_eq!(&f[QUAT_VEC], &s[QUAT_REV]);
                assert_eq!(&f[QUAT_REV], &s[QUAT_VEC]);
                swapped += 1;
            } else {
                assert_eq!(&f[QUAT_VEC], &s[QUAT_VEC]);
                assert_eq!(&f[QUAT_REV], &s[QUAT_REV]);
                kept += 1;
            }
        }
    }
    // Both cases came up (about 4 % of the start poses swap at S = 1).
    assert!(swapped >= 5 && kept > 400, "{swapped} swapped, {kept} kept");
}
