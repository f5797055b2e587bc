//! Degenerate IK input: unreachable poses, stretched / folded elbow, NaN and non-unit quaternions,
//! a wrist on joint 1's axis, the shoulder (θ2) and wrist (θ6) singularities. Each is an `Err` or a
//! finite answer reproducing the pose — never NaN, never a panic.

use std::f64::consts::FRAC_PI_2;
use std::path::Path;

use dual_arm_env::{ArmModel, DualArmRobot, IkError};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

fn robot() -> DualArmRobot {
    DualArmRobot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml"))
        .unwrap()
}

const NEAR: [f64; 7] = [0.2, 0.4, -0.3, 1.2, 0.3, -0.5, 0.1];

/// `ik` must give a finite answer that reproduces `pose` and `phi`.
fn assert_solves(arm: &ArmModel, pose: &Isometry3<f64>, phi: f64, near: &[f64; 7]) -> [f64; 7] {
    let q = arm.ik(pose, phi, near).expect("solvable");
    assert!(q.iter().all(|v| v.is_finite()), "{q:?}");
    let back = arm.fk(&q).tool;
    let dp = (back.translation.vector - pose.translation.vector).norm();
    let da = back.rotation.angle_to(&pose.rotation);
    assert!(
        dp < 1e-9 && da < 1e-9,
        "pose error {dp:e} m, {da:e} rad, q = {q:?}"
    );
    assert!(back.rotation.angle_to(&pose.rotation) < 1e-9);
    let dphi = (arm.arm_angle(&q) - phi).rem_euclid(std::f64::consts::TAU);
    assert!(
        dphi.min(std::f64::consts::TAU - dphi) < 1e-9,
        "φ {} vs {phi}",
        arm.arm_angle(&q)
    );
    q
}

#[test]
fn unreachable_pose_is_an_error_naming_the_distance() {
    let robot = robot();
    let pose = Isometry3::translation(2.0, -0.25, 1.0);
    match robot.right.ik(&pose, 0.0, &NEAR) {
        Err(IkError::Unreachable {
            distance_m, max_m, ..
        }) => {
            assert!(distance_m > max_m);
            // Shoulder + elbow lengths of SPEC §3 give the maximum wrist distance.
            assert!((max_m - 0.56).abs() < 1e-12, "{max_m}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn stretched_and_folded_elbows_are_errors() {
    let robot = robot();
    let arm = &robot.right;
    for (elbow, stretched) in [(0.0, true), (1e-9, true), (std::f64::consts::PI, false)] {
        let q = [0.3, 0.2, 0.1, elbow, 0.2, 0.4, 0.0];
        let pose = arm.fk(&q).tool;
        match arm.ik(&pose, 0.0, &NEAR) {
            Err(IkError::ElbowSingular { stretched: s, .. }) => {
                assert_eq!(s, stretched, "θ4 = {elbow}")
            }
            other => panic!("θ4 = {elbow}: {other:?}"),
        }
    }
}

#[test]
fn non_finite_and_non_unit_inputs_are_errors() {
    let robot = robot();
    let arm = &robot.right;
    let good = arm.fk(&NEAR).tool;
    let nan_position = Isometry3::from_parts(Translation3::new(f64::NAN, 0.0, 1.0), good.rotation);
    assert_eq!(
        arm.ik(&nan_position, 0.0, &NEAR),
        Err(IkError::NonFinite { what: "position" })
    );
    let nan_quaternion = Isometry3::from_parts(
        good.translation,
        UnitQuaternion::new_unchecked(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0)),
    );
    assert_eq!(
        arm.ik(&nan_quaternion, 0.0, &NEAR),
        Err(IkError::NonFinite { what: "quaternion" })
    );
    let long_quaternion = Isometry3::from_parts(
        good.translation,
        UnitQuaternion::new_unchecked(Quaternion::new(1.5, 0.0, 0.0, 0.0)),
    );
    assert_eq!(
        arm.ik(&long_quaternion, 0.0, &NEAR),
        Err(IkError::NonUnitQuaternion { norm: 1.5 })
    );
    assert_eq!(
        arm.ik(&good, f64::NAN, &NEAR),
        Err(IkError::NonFinite { what: "arm angle" })
    );
    let mut near = NEAR;
    near[2] = f64::INFINITY;
    assert_eq!(
        arm.ik(&good, 0.0, &near),
        Err(IkError::NonFinite {
            what: "near joints"
        })
    );
    assert_solves(arm, &good, arm.arm_angle(&NEAR), &NEAR);
}

/// A tool pose whose wrist point is `wrist`, with tool rotation `rotation`.
fn pose_with_wrist(
    arm: &ArmModel,
    wrist: Vector3<f64>,
    rotation: UnitQuaternion<f64>,
) -> Isometry3<f64> {
    let zero = arm.fk(&[0.0; 7]);
    let motion = rotation * zero.tool.rotation.inverse();
    let tool = wrist + motion * (zero.tool.translation.vector - zero.wrist.coords);
    Isometry3::from_parts(Translation3::from(tool), rotation)
}

#[test]
fn wrist_on_the_first_axis_and_near_it_solves_finitely() {
    let robot = robot();
    for arm in [&robot.right, &robot.left] {
        let s = arm.shoulder_point().coords;
        let w1 = arm.axis_at_zero(0);
        let rotation = UnitQuaternion::from_euler_angles(0.3, -0.7, 1.1);
        for offset in [0.0, 1e-12, 1e-7, 1e-3] {
            let wrist = s - w1 * 0.4 + Vector3::new(offset, 0.0, offset);
            let pose = pose_with_wrist(arm, wrist, rotation);
            for phi in [0.0, 1.0, -2.5] {
                assert_solves(arm, &pose, phi, &NEAR);
            }
        }
    }
}

#[test]
fn shoulder_singularity_keeps_near_joint_one() {
    let robot = robot();
    let arm = &robot.right;
    // θ2 = π/2 puts the upper arm on joint 1's axis (axes 1 ∥ 3).
    for delta in [0.0, 1e-9, -1e-9] {
        let q = [0.3, FRAC_PI_2 + delta, 0.4, 1.0, 0.2, 0.5, 0.1];
        let pose = arm.fk(&q).tool;
        let solved = assert_solves(arm, &pose, arm.arm_angle(&q), &NEAR);
        if delta == 0.0 {
            assert_eq!(solved[0], NEAR[0], "joint 1 keeps near's value");
        }
    }
}

#[test]
fn wrist_singularity_keeps_near_joint_five() {
    let robot = robot();
    for arm in [&robot.right, &robot.left] {
        // θ6 = 0 aligns axes 5 and 7.
        for delta in [0.0, 1e-9, -1e-9] {
            let q = [0.3, 0.6, 0.4, 1.0, 0.2, delta, 0.1];
            let pose = arm.fk(&q).tool;
            let solved = assert_solves(arm, &pose, arm.arm_angle(&q), &NEAR);
            if delta == 0.0 {
                assert_eq!(solved[4], NEAR[4], "joint 5 keeps near's value");
            }
        }
    }
}

#[test]
fn solutions_pick_the_2pi_equivalent_nearest_near() {
    let robot = robot();
    let arm = &robot.right;
    let q = [2.9, 0.6, -2.9, 1.0, 2.9, 0.5, 3.0];
    let pose = arm.fk(&q).tool;
    // near beyond ±π: each joint comes back within π of it, not wrapped to (−π, π].
    let near = [
        q[0] + std::f64::consts::TAU,
        q[1],
        q[2] - std::f64::consts::TAU,
        q[3],
        q[4],
        q[5],
        q[6],
    ];
    let solved = arm.ik(&pose, arm.arm_angle(&q), &near).unwrap();
    for i in 0..7 {
        assert!(
            (solved[i] - near[i]).abs() < 1e-9,
            "joint {i}: {} vs {}",
            solved[i],
            near[i]
        );
    }
}
