//! `DualArmEnv::set_measured_state`, the deployment entry point: an environment set to another
//! one's joints and targets observes and steps exactly as that one does; arms already at their
//! targets are held; bad input is refused and leaves the environment unchanged.

use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::config::EnvConfig;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::{DualArmEnv, EnvError, MeasuredArm, target_joints_phi0};
use dual_arm_env::{ArmSide, DualArmRobot};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn robot() -> Arc<DualArmRobot> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml");
    Arc::new(DualArmRobot::load(&path).expect("default robot loads"))
}

fn config() -> EnvConfig {
    EnvConfig {
        max_steps: 100_000,
        ..EnvConfig::default()
    }
}

/// What a deployed planner would measure and know about `env`'s arms.
fn measured(env: &DualArmEnv) -> [MeasuredArm; 2] {
    let snap = env.snapshot();
    ArmSide::BOTH.map(|side| {
        let i = side as usize;
        MeasuredArm {
            joints_rad: *env.joints(side),
            target_tool: env.target_tool(side),
            target_joints_phi0: snap.arms[i].target_joints_phi0,
        }
    })
}

#[test]
fn a_measured_copy_observes_and_steps_exactly_like_the_original() {
    let robot = robot();
    let curriculum = Curriculum::final_values(config().curriculum);
    let mut original = DualArmEnv::new(Arc::clone(&robot), &config(), 11, 1.0).unwrap();
    let mut copy = DualArmEnv::new(robot, &config(), 999, 1.0).unwrap();
    // A fresh round starts with w ≥ 0, as `keep_quat_sign = false` does.
    copy.set_measured_state(&measured(&original), false, &curriculum)
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut events = 0;
    for cycle in 0..200 {
        for side in ArmSide::BOTH {
            assert_eq!(
                copy.observation(side),
                original.observation(side),
                "{side:?} observation at cycle {cycle}"
            );
        }
        let actions: [[f32; 8]; 2] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let a = original.step(&actions, &curriculum).unwrap();
        let b = copy.step(&actions, &curriculum).unwrap();
        for side in ArmSide::BOTH {
            let (x, y) = (a.arm(side), b.arm(side));
            assert_eq!(copy.joints(side), original.joints(side), "cycle {cycle}");
            assert_eq!(x.events, y.events, "{side:?} events at cycle {cycle}");
            assert_eq!(x.collision_indices, y.collision_indices);
            assert_eq!(x.reward, y.reward);
            events += usize::from(x.events.any());
        }
        // The planner's next cycle: the measured joints are the ones just commanded.
        copy.set_measured_state(&measured(&original), true, &curriculum)
            .unwrap();
    }
    assert!(events > 0, "random actions should meet the safety layer");
}

#[test]
fn an_arm_already_at_its_target_is_reached_and_held() {
    let robot = robot();
    let curriculum = Curriculum::final_values(config().curriculum);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config(), 3, 0.5).unwrap();
    let mut arms = measured(&env);
    // Right arm: target = its own tool pose.
    arms[0].target_tool = robot.right.fk(&arms[0].joints_rad).tool;
    arms[0].target_joints_phi0 =
        target_joints_phi0(&robot.right, &arms[0].target_tool, &arms[0].joints_rad);
    let reached = env.set_measured_state(&arms, false, &curriculum).unwrap();
    assert_eq!(reached, [true, false]);
    let r = env
        .step(&[[1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]; 2], &curriculum)
        .unwrap();
    assert!(!r.right.active && env.reached(ArmSide::Right));
    assert_eq!(*env.joints(ArmSide::Right), arms[0].joints_rad, "held");
    assert!(r.left.active);
}

#[test]
fn non_finite_input_is_refused_and_changes_nothing() {
    let robot = robot();
    let curriculum = Curriculum::final_values(config().curriculum);
    let mut env = DualArmEnv::new(robot, &config(), 4, 0.5).unwrap();
    let before = env.snapshot();
    let mut arms = measured(&env);
    arms[1].joints_rad[2] = f64::NAN;
    let err = env
        .set_measured_state(&arms, true, &curriculum)
        .unwrap_err();
    assert!(
        matches!(
            err,
            EnvError::NonFiniteJoints {
                side: ArmSide::Left,
                ..
            }
        ),
        "{err}"
    );
    let mut arms = measured(&env);
    arms[0].target_joints_phi0[0] = f64::INFINITY;
    let err = env
        .set_measured_state(&arms, true, &curriculum)
        .unwrap_err();
    assert!(
        matches!(
            err,
            EnvError::NonFiniteTarget {
                side: ArmSide::Right
            }
        ),
        "{err}"
    );
    assert_eq!(env.snapshot(), before);
}
