//! FK against an independent implementation: the `k` crate loading the same URDF (its own
//! parser, urdf-rs 0.9, nalgebra 0.30; compared through plain arrays), on the shipped robot and
//! on the skewed SRS test robot.

use std::path::{Path, PathBuf};

use dual_arm_env::{ArmModel, ArmSide, DualArmRobot};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TOLERANCE: f64 = 1e-9;

fn model(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
}

/// A `k` (nalgebra 0.30) isometry as ours, through arrays.
fn from_k(iso: &k::Isometry3<f64>) -> Isometry3<f64> {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion().coords; // (x, y, z, w)
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::new_unchecked(Quaternion::new(q[3], q[0], q[1], q[2])),
    )
}

fn k_vector(v: &k::Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

struct KPoints {
    tool: Isometry3<f64>,
    elbow: Point3<f64>,
    wrist: Point3<f64>,
    capsules: Vec<(Point3<f64>, Point3<f64>, f64)>,
}

/// Everything from `k`: tool frame, joint frames, collision origins.
fn k_fk(chain: &k::Chain<f64>, arm: &ArmModel, q: &[f64; 7], role_links: &[&str; 4]) -> KPoints {
    for (name, value) in arm.joint_names().iter().zip(q) {
        chain
            .find(name)
            .expect("joint in k chain")
            .set_joint_position(*value)
            .expect("in limits");
    }
    chain.update_transforms();
    let joint_frame = |i: usize| {
        from_k(
            &chain
                .find(&arm.joint_names()[i])
                .unwrap()
                .world_transform()
                .unwrap(),
        )
    };
    // Shoulder: where axes 1–3 meet = joint 2's origin (both test robots place it there).
    let shoulder = Point3::from(joint_frame(1).translation.vector);
    // Elbow: the point on joint 4's axis nearest the shoulder.
    let j4 = chain.find(&arm.joint_names()[3]).unwrap();
    let axis4 = match j4.joint().joint_type {
        k::JointType::Rotational { axis } => k_vector(&axis),
        _ => panic!("joint 4 is rotational"),
    };
    let frame4 = joint_frame(3);
    let w4 = frame4.rotation * axis4;
    let r4 = Point3::from(frame4.translation.vector);
    let elbow = r4 + w4 * w4.dot(&(shoulder - r4));
    // Wrist: joint 5's origin (joints 6, 7 sit at the same point in both robots).
    let wrist = Point3::from(joint_frame(4).translation.vector);
    let tool = from_k(
        &chain
            .find_link(arm.tool_frame())
            .unwrap()
            .world_transform()
            .unwrap(),
    );
    let capsules = role_links
        .iter()
        .map(|link| {
            let node = chain.find_link(link).unwrap();
            let frame = from_k(&node.world_transform().unwrap());
            let guard = node.link();
            let collision = &guard.as_ref().unwrap().collisions[0];
            let (radius, length) = match collision.geometry {
                k::link::Geometry::Cylinder { radius, length } => (radius, length),
                _ => panic!("role links carry cylinders"),
            };
            let to_world = frame * from_k(collision.origin());
            (
                to_world * Point3::new(0.0, 0.0, -0.5 * length),
                to_world * Point3::new(0.0, 0.0, 0.5 * length),
                radius,
            )
        })
        .collect();
    KPoints {
        tool,
        elbow,
        wrist,
        capsules,
    }
}

fn compare_with_k(role_map: &str, role_links: [[&str; 4]; 2], seed: u64) {
    let robot = DualArmRobot::load(&model(role_map)).unwrap();
    let chain = k::Chain::<f64>::from_urdf_file(&robot.urdf_path).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst = 0.0f64;
    for (side, links) in ArmSide::BOTH.into_iter().zip(role_links) {
        let arm = robot.arm(side);
        for _ in 0..1000 {
            let l = arm.limits();
            let q: [f64; 7] =
                std::array::from_fn(|i| rng.random_range(l.lower_rad[i]..=l.upper_rad[i]));
            let ours = arm.fk(&q);
            let theirs = k_fk(&chain, arm, &q, &links);
            let ours_capsules = [
                ours.shoulder_link,
                ours.upper_arm,
                ours.forearm,
                ours.end_link,
            ];
            let mut errors = vec![
                (ours.tool.translation.vector - theirs.tool.translation.vector).norm(),
                ours.tool.rotation.angle_to(&theirs.tool.rotation),
                (ours.elbow - theirs.elbow).norm(),
                (ours.wrist - theirs.wrist).norm(),
            ];
            for (c, (a, b, r)) in ours_capsules.iter().zip(&theirs.capsules) {
                errors.push((c.a - a).norm());
                errors.push((c.b - b).norm());
                errors.push((c.radius_m - r).abs());
            }
            let max = errors.iter().cloned().fold(0.0, f64::max);
            assert!(
                max < TOLERANCE,
                "{role_map} {side} q = {q:?}: errors {errors:?}"
            );
            worst = worst.max(max);
        }
    }
    eprintln!("{role_map}: worst FK difference to k {worst:.1e}");
}

#[test]
fn shipped_robot_fk_matches_k() {
    compare_with_k(
        "models/dual_arm.toml",
        [
            [
                "right_shoulder",
                "right_upper_arm",
                "right_forearm",
                "right_end",
            ],
            [
                "left_shoulder",
                "left_upper_arm",
                "left_forearm",
                "left_end",
            ],
        ],
        11,
    );
}

#[test]
fn skewed_test_robot_fk_matches_k() {
    compare_with_k(
        "models/test/srs_skewed.toml",
        [
            ["right_l1", "right_l3", "right_l4", "right_end"],
            ["left_l1", "left_l3", "left_l4", "left_end"],
        ],
        12,
    );
}
