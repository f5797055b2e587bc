//! FK∘IK round trips on the shipped robot: 10 000 seeded random in-limit configurations per arm.

use std::path::Path;

use dual_arm_env::{ArmModel, ArmSide, DualArmRobot, IkError};
use nalgebra::Isometry3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const CONFIGURATIONS: usize = 10_000;
const TOLERANCE: f64 = 1e-9;

fn robot_at(role_map: &str) -> DualArmRobot {
    DualArmRobot::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("..")
            .join(role_map),
    )
    .expect("robot loads")
}

fn random_in_limits(arm: &ArmModel, rng: &mut ChaCha8Rng) -> [f64; 7] {
    let l = arm.limits();
    std::array::from_fn(|i| rng.random_range(l.lower_rad[i]..=l.upper_rad[i]))
}

/// Position error (m) and rotation angle (rad) between two poses.
fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

fn angle_difference(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// `skewed`: the test robot's non-orthogonal shoulder/wrist axes cannot produce every rotation,
/// so a random φ may be `OrientationUnreachable` there (never a wrong answer).
fn round_trips(role_map: &str, side: ArmSide, seed: u64, configurations: usize, skewed: bool) {
    let robot = robot_at(role_map);
    let arm = robot.arm(side);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut worst_pose, mut worst_angle, mut worst_phi, mut worst_joint) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut unreachable_orientations = 0;
    for _ in 0..configurations {
        let q = random_in_limits(arm, &mut rng);
        let pose = arm.fk(&q).tool;
        let own_phi = arm.arm_angle(&q);

        // IK from the configuration's own pose and φ with near = itself returns it.
        let back = arm
            .ik(&pose, own_phi, &q)
            .expect("in-limit pose is reachable");
        for i in 0..7 {
            worst_joint = worst_joint.max((back[i] - q[i]).abs());
        }

        // A random φ keeps the pose and reads back.
        let phi = rng.random_range(-3.1..3.1);
        let near = random_in_limits(arm, &mut rng);
        let solved = match arm.ik(&pose, phi, &near) {
            Ok(solved) => solved,
            Err(IkError::OrientationUnreachable { .. }) if skewed => {
                unreachable_orientations += 1;
                continue;
            }
            Err(e) => panic!("{side} q = {q:?}, φ = {phi}: {e}"),
        };
        // The pose prepared once (as the arm-angle search does) solves to the same bits.
        let prepared = arm.ik_pose(&pose).expect("in-limit pose is reachable");
        assert_eq!(prepared.solve(phi, &near), Ok(solved));
        let (dp, da) = pose_error(&arm.fk(&solved).tool, &pose);
        worst_pose = worst_pose.max(dp);
        worst_angle = worst_angle.max(da);
        worst_phi = worst_phi.max(angle_difference(arm.arm_angle(&solved), phi));
    }
    assert!(
        worst_pose < TOLERANCE,
        "{side}: position error {worst_pose:e} m"
    );
    assert!(
        worst_angle < TOLERANCE,
        "{side}: rotation error {worst_angle:e} rad"
    );
    assert!(
        worst_phi < TOLERANCE,
        "{side}: arm angle error {worst_phi:e} rad"
    );
    assert!(
        worst_joint < TOLERANCE,
        "{side}: joint error {worst_joint:e} rad"
    );
    // The skewed robot's axes still reach most swivels; a mostly-failing solver would not pass.
    assert!(
        unreachable_orientations * 2 < configurations,
        "{side}: {unreachable_orientations} of {configurations} arm angles unreachable"
    );
    eprintln!(
        "{side}: pose {worst_pose:.1e} m / {worst_angle:.1e} rad, φ {worst_phi:.1e}, joints {worst_joint:.1e}, \
         {unreachable_orientations} orientation-unreachable φ draws"
    );
}

#[test]
fn right_arm_fk_of_ik_reproduces_pose_and_arm_angle() {
    round_trips(
        "models/dual_arm.toml",
        ArmSide::Right,
        1,
        CONFIGURATIONS,
        false,
    );
}

#[test]
fn left_arm_fk_of_ik_reproduces_pose_and_arm_angle() {
    round_trips(
        "models/dual_arm.toml",
        ArmSide::Left,
        2,
        CONFIGURATIONS,
        false,
    );
}

#[test]
fn skewed_test_robot_round_trips_on_its_own_axes() {
    for (side, seed) in [(ArmSide::Right, 3), (ArmSide::Left, 4)] {
        round_trips("models/test/srs_skewed.toml", side, seed, 3000, true);
    }
}
