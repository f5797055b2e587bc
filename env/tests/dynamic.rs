//! `dynamic` mode: the rapier multibody with joint motors stays finite and bounded under random
//! actions, follows a feasible joint ramp without lag, holds a static target under gravity, and
//! its link poses match an independent FK.

use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::config::{DynamicsConfig, EnvConfig, SimMode};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::task::sample_joints;
use dual_arm_env::world::RobotWorld;
use dual_arm_env::{ArmSide, DualArmRobot};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn robot() -> Arc<DualArmRobot> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml");
    Arc::new(DualArmRobot::load(&path).expect("the shipped robot loads"))
}

fn max_abs_diff(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn dynamic_mode_stays_finite_and_tracks_the_ik_targets() {
    let robot = robot();
    let config = EnvConfig {
        mode: SimMode::Dynamic,
        max_steps: 250,
        ..EnvConfig::default()
    };
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 8, 0.5).unwrap();
    let c = Curriculum::new(config.curriculum);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (mut worst, mut sum, mut rounds) = (0.0f64, 0.0f64, 0);
    let mut moved_rad = 0.0f64;
    for _ in 0..1000 {
        let before = *env.joints(ArmSide::Right);
        let a = [
            [0; 8].map(|_: i32| rng.random_range(-1.0f32..=1.0)),
            [0; 8].map(|_: i32| rng.random_range(-1.0f32..=1.0)),
        ];
        let r = env.step(&a, &c).unwrap();
        moved_rad = moved_rad.max(max_abs_diff(&before, env.joints(ArmSide::Right)));
        let e = env.tracking_error_rad();
        worst = worst.max(e);
        sum += e;
        for step in [&r.right, &r.left] {
            assert!(step.observation.iter().all(|v| v.is_finite()));
        }
        for side in ArmSide::BOTH {
            assert!(env.joints(side).iter().all(|q| q.is_finite()));
        }
        if r.round_ended {
            env.reset(0.5).unwrap();
            rounds += 1;
        }
    }
    println!(
        "dynamic tracking over 1000 cycles ({rounds} round ends): max {worst:.3e} rad, mean {:.3e} rad",
        sum / 1000.0
    );
    // The arms really moved (a tracking error of 0 from a frozen arm would prove nothing).
    assert!(moved_rad > 1e-3, "largest joint step {moved_rad} rad");
    assert!(worst > 0.0 && worst.is_finite());
    // Random actions move each target by up to the largest step the safety layer passes, in a
    // new direction every cycle: more acceleration than the motors' torque limit gives, so the
    // arm may end a cycle about one such step behind. Two steps bound that and fail a servo
    // that diverges or drops targets; how closely it follows a trajectory it can follow is
    // `the_servo_follows_a_joint_ramp_within_a_quarter_of_one_cycles_step`.
    let max_step_rad = config.max_joint_speed_rad_s * config.cycle_s
        / config
            .joint_speed_weights
            .iter()
            .copied()
            .fold(f64::MAX, f64::min);
    assert!(
        worst < 2.0 * max_step_rad,
        "worst tracking error {worst} rad, two steps {}",
        2.0 * max_step_rad
    );
}

/// Joint speed of the ramp (rad/s): one cycle's step is 1.6 mrad.
const RAMP_SPEED_RAD_S: f64 = 0.2;
/// Cycles of the ramp, and the first one whose error is checked (0.24 s, the start transient
/// gone).
const RAMP_CYCLES: usize = 60;
const RAMP_SETTLED_CYCLE: usize = 30;

/// The servo's lag, from its specification. Each joint's error e = target − q obeys
/// I·ë + d·ė + k·e = τ_c (gravity is fed forward exactly; the setpoint is interpolated at the
/// 1 kHz servo rate with the target velocity fed forward), so on a ramp at speed v there is no
/// steady-state lag: only the start transient (ė(0) = v) and τ_c, the velocity coupling torques.
/// With k = 5000 N·m/rad, d = 150 N·m·s/rad and I ≤ 1.6 kg·m² (the shoulder, arm stretched), every
/// root of I·s² + d·s + k decays at σ ≥ min(d/2I, k/d) = 33 s⁻¹ and |e(t)| ≤ v·t·e^(−σt): under
/// 5e-5 rad at 0.24 s. τ_c ~ m·r²·v² ≈ 14 kg·(0.5 m)²·(3v)² ≈ 1.3 N·m gives under 3e-4 rad
/// over k. The motors need d·v + k·|e| ≲ 60 N·m of their 200. So the error is under a quarter
/// of one cycle's step v·cycle_s (0.4 mrad), while a servo running one cycle late is a whole
/// step behind.
#[test]
fn the_servo_follows_a_joint_ramp_within_a_quarter_of_one_cycles_step() {
    let robot = robot();
    let config = EnvConfig::default();
    let mut world = RobotWorld::new(&robot, &config.dynamics, config.cycle_s).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let step_rad = RAMP_SPEED_RAD_S * config.cycle_s;
    let mut worst = 0.0f64;
    for _ in 0..3 {
        // Mid-range starts (S = 0.5) leave every limited joint more than the ramp's 0.1 rad.
        let start = [
            sample_joints(&robot.right, 0.5, &mut rng),
            sample_joints(&robot.left, 0.5, &mut rng),
        ];
        let direction = [[0.0; 7]; 2]
            .map(|arm: [f64; 7]| arm.map(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 }));
        world.set_joints(&start[0], &start[1]);
        // A frozen arm would end the whole ramp (0.1 rad) behind.
        for cycle in 1..=RAMP_CYCLES {
            let target: [[f64; 7]; 2] = std::array::from_fn(|i| {
                std::array::from_fn(|k| start[i][k] + direction[i][k] * step_rad * cycle as f64)
            });
            let measured = world.track(&target[0], &target[1]).unwrap();
            let measured = [measured.0, measured.1];
            if cycle >= RAMP_SETTLED_CYCLE {
                for i in 0..2 {
                    worst = worst.max(max_abs_diff(&target[i], &measured[i]));
                }
            }
        }
    }
    println!(
        "ramp at {RAMP_SPEED_RAD_S} rad/s: worst error {worst:.3e} rad after {RAMP_SETTLED_CYCLE} cycles, step {step_rad:.3e} rad"
    );
    assert!(
        worst < 0.25 * step_rad,
        "worst ramp tracking error {worst} rad, a quarter step {}",
        0.25 * step_rad
    );
}

/// One second of holding a random in-range configuration under gravity: with the gravity
/// feed-forward the arm stays put; with the PD loop alone it sags by about τ_g / k, and τ_g is at
/// most ~33 N·m (the arm stretched out horizontally: 12 kg of capsules at density 1000 plus seven
/// 0.3 kg joint balls, moment summed by hand from the URDF), so under 1.5·33/k; and not zero:
/// gravity is on.
#[test]
fn holding_a_static_target_keeps_the_arm_there_under_gravity() {
    let robot = robot();
    let config = EnvConfig::default();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..3 {
        let qr = sample_joints(&robot.right, 0.9, &mut rng);
        let ql = sample_joints(&robot.left, 0.9, &mut rng);
        let sag_bound_rad = 1.5 * 33.0 / config.dynamics.motor_stiffness;
        for (compensated, bound) in [(true, 1e-9), (false, sag_bound_rad)] {
            let dynamics = DynamicsConfig {
                gravity_compensation: compensated,
                ..config.dynamics
            };
            let mut world = RobotWorld::new(&robot, &dynamics, config.cycle_s).unwrap();
            world.set_joints(&qr, &ql);
            let mut worst = 0.0f64;
            for _ in 0..125 {
                let (mr, ml) = world.track(&qr, &ql).unwrap();
                worst = worst
                    .max(max_abs_diff(&mr, &qr))
                    .max(max_abs_diff(&ml, &ql));
            }
            println!("hold, gravity feed-forward {compensated}: max error {worst:.3e} rad");
            assert!(worst < bound, "compensated {compensated}: {worst} rad");
            if !compensated {
                assert!(worst > 1e-5, "no sag without feed-forward: {worst} rad");
            }
        }
    }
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

/// After `set_joints`, rapier's link body k sits at the frame of joint k (after its rotation) as
/// the `k` crate computes it from the same URDF, for both arms at random configurations, also
/// after the world has been stepped (set_joints must override the simulated state).
#[test]
fn dynamic_world_link_poses_after_set_joints_match_fk() {
    let robot = robot();
    let config = EnvConfig::default();
    let chain = k::Chain::<f64>::from_urdf_file(&robot.urdf_path).unwrap();
    let mut world = RobotWorld::new(&robot, &config.dynamics, config.cycle_s).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for round in 0..50 {
        let qr = sample_joints(&robot.right, 1.0, &mut rng);
        let ql = sample_joints(&robot.left, 1.0, &mut rng);
        world.set_joints(&qr, &ql);
        for (arm_index, (arm, q)) in [(&robot.right, qr), (&robot.left, ql)].iter().enumerate() {
            for (name, value) in arm.joint_names().iter().zip(q) {
                chain
                    .find(name)
                    .unwrap()
                    .set_joint_position(*value)
                    .unwrap();
            }
            chain.update_transforms();
            for (j, name) in arm.joint_names().iter().enumerate() {
                let expected = from_k(&chain.find(name).unwrap().world_transform().unwrap());
                let got = world.link_pose(arm_index, j);
                let dp = (got.translation.vector - expected.translation.vector).norm();
                let dr = got.rotation.angle_to(&expected.rotation);
                assert!(
                    dp < 1e-9 && dr < 1e-9,
                    "round {round} arm {arm_index} joint {j}: {dp} m, {dr} rad"
                );
            }
        }
        // Move the simulation away before the next placement.
        let mut target = qr;
        target[1] += 0.01;
        world.track(&target, &ql).unwrap();
    }
}
