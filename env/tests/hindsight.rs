//! Hindsight relabelling against the environment itself: with the round's own target a
//! relabelled transition is the transition the environment produced, bit for bit (observations,
//! reward, reached); with the pose the arm reached, the arm is at its goal.

use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::config::{
    ArcChoice, EnvConfig, ObservationGroups, PosVecScale, QuatVecScale, Scenario,
};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::hindsight::{ArmTransitionPoses, HindsightGoal, relabel};
use dual_arm_env::{ArmSide, DualArmRobot};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn robot() -> Arc<DualArmRobot> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml");
    Arc::new(DualArmRobot::load(&path).expect("shipped robot loads"))
}

#[test]
fn relabelling_with_the_rounds_own_target_gives_the_transition_back() {
    for (pos_vec, quat_vec, arc) in [
        (PosVecScale::Box, QuatVecScale::Step, ArcChoice::Short),
        (
            PosVecScale::Softened,
            QuatVecScale::Softened,
            ArcChoice::Short,
        ),
        (
            PosVecScale::Softened,
            QuatVecScale::Softened,
            ArcChoice::Feasible,
        ),
    ] {
        relabelling_gives_the_transition_back(pos_vec, quat_vec, arc);
    }
}

fn relabelling_gives_the_transition_back(
    pos_vec: PosVecScale,
    quat_vec: QuatVecScale,
    arc: ArcChoice,
) {
    let robot = robot();
    let config = EnvConfig {
        observation: ObservationGroups {
            pos_vec,
            quat_vec,
            arc,
            ..ObservationGroups::default()
        },
        scenario: Scenario::CollisionProne,
        max_steps: 150,
        max_joint_speed_rad_s: 41.25,
        joint_speed_weights: [1.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0],
        ..EnvConfig::default()
    };
    // Loose tolerances: arms reach now and then under random actions.
    let mut curriculum = Curriculum::new(config.curriculum);
    curriculum.pos_tolerance_m = 0.3;
    curriculum.quat_tolerance = 1.2;
    // With the arc choice, tasks over the whole ranges (S = 1), where straight paths leave the
    // limits.
    let range = if arc == ArcChoice::Feasible { 1.0 } else { 0.5 };
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 9, range).unwrap();
    let spec = env.spec().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (mut checked, mut events, mut reached, mut at_goal) = (0, 0, 0, 0);
    for _ in 0..4_000 {
        if env.round_over() {
            env.reset(range).unwrap();
        }
        let sides = ArmSide::BOTH;
        let before = sides.map(|s| (env.observation(s).to_vec(), env.tool_pose(s), env.goal(s)));
        let mut actions = [[0.0f32; 8]; 2];
        for v in actions.iter_mut().flatten() {
            *v = rng.random_range(-1.0..=1.0);
        }
        let r = env.step(&actions, &curriculum).unwrap();
        for (k, side) in sides.into_iter().enumerate() {
            let step = r.arm(side);
            if !step.active {
                continue;
            }
            let (obs, tool_before, goal) = &before[k];
            let poses = ArmTransitionPoses {
                before: *tool_before,
                after: env.tool_pose(side),
                joints_after: *env.joints(side),
                event: step.events.any(),
            };
            let arm = robot.arm(side);
            let (mut o, mut n) = (obs.clone(), step.observation[..spec.dim()].to_vec());
            let (reward, terminated) = relabel(
                arm,
                &spec,
                &config,
                &curriculum,
                &poses,
                goal,
                &mut o,
                &mut n,
            );
            assert_eq!(&o, obs);
            assert_eq!(n, step.observation[..spec.dim()]);
            assert_eq!(reward.to_bits(), step.reward.to_bits());
            assert_eq!(terminated, step.terminated);
            checked += 1;
            events += usize::from(poses.event);
            reached += usize::from(terminated);

            // The pose the arm reached as its goal: reached, nothing left to move.
            let here = HindsightGoal::reached(arm, &poses);
            let (mut o, mut n) = (obs.clone(), step.observation[..spec.dim()].to_vec());
            let (_, terminated) = relabel(
                arm,
                &spec,
                &config,
                &curriculum,
                &poses,
                &here,
                &mut o,
                &mut n,
            );
            assert!(terminated);
            // pos_vec and quat_vec (slots 8..15) of the next observation are zero.
            assert!(n[8..15].iter().all(|v| v.abs() < 1e-6), "{:?}", &n[8..15]);
            at_goal += 1;
        }
    }
    // Every kind of cycle was compared.
    assert!(
        checked > 5_000 && events > 100 && reached > 5,
        "{checked} {events} {reached}"
    );
    assert_eq!(at_goal, checked);
}
