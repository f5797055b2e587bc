//! The environment's contracts: safety-layer events on constructed states, dual-agent rounds,
//! observation bounds, determinism across thread counts, task samplers, rapier agreement.

// Index loops here mirror the C_indx row/column layout being checked.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::{PI, TAU};
use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::collision::{PairDistances, segment_distance_m};
use dual_arm_env::config::{
    ARM_ANGLE_SEARCH_RAD, ARM_ANGLE_SEARCH_STEP_RAD, ArmAngleResolution, EnvConfig,
    JointLimitResponse, ObservationGroups, POS_VEC_SOFTENING_M, Parallelism, PosVecScale,
    QUAT_VEC_SOFTENING, QuatVecScale, Scenario, SelfCollisionResponse, SimMode,
};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::{DualArmEnv, StepResult};
use dual_arm_env::hindsight::ToolPose;
use dual_arm_env::observation::ObservationSpec;
use dual_arm_env::reward::quat_distance;
use dual_arm_env::sampler::TaskSampler;
use dual_arm_env::task::{
    ArmTask, Task, arm_capsules, fixed_tool_rotation, sample_joints, sample_joints_in,
};
use dual_arm_env::vec_env::VecEnv;
use dual_arm_env::world::RobotWorld;
use dual_arm_env::{ArmModel, ArmSide, DualArmRobot};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn robot() -> Arc<DualArmRobot> {
    model("dual_arm.toml")
}

/// The same robot with iiwa-like limits: joint 7 has a limit to run into.
fn iiwa_robot() -> Arc<DualArmRobot> {
    model("dual_arm_iiwa.toml")
}

fn model(role_map: &str) -> Arc<DualArmRobot> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(role_map);
    Arc::new(DualArmRobot::load(&path).expect("shipped robot loads"))
}

fn final_curriculum() -> Curriculum {
    Curriculum::final_values(EnvConfig::default().curriculum)
}

/// A task whose targets are the start poses of the given far configurations.
fn task(
    robot: &DualArmRobot,
    start_r: [f64; 7],
    start_l: [f64; 7],
    far_r: [f64; 7],
    far_l: [f64; 7],
) -> Task {
    Task {
        right: ArmTask {
            start_joints: start_r,
            target_joints: far_r,
            target_tool: robot.right.fk(&far_r).tool,
        },
        left: ArmTask {
            start_joints: start_l,
            target_joints: far_l,
            target_tool: robot.left.fk(&far_l).tool,
        },
    }
}

fn middle(arm: &ArmModel) -> [f64; 7] {
    arm.limits().middle_rad()
}

const ZERO: [f32; 8] = [0.0; 8];

/// An angle wrapped into (−π, π], as the environment wraps arm angles.
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// The tool pose that tool action `a` commands from `tool`, computed as the environment does.
fn commanded_tool(tool: &ToolPose, a: &[f64; 8], config: &EnvConfig) -> Isometry3<f64> {
    let raw = Quaternion::new(
        tool.quat[0] + a[3] * config.action_quat_scale,
        tool.quat[1] + a[4] * config.action_quat_scale,
        tool.quat[2] + a[5] * config.action_quat_scale,
        tool.quat[3] + a[6] * config.action_quat_scale,
    );
    Isometry3::from_parts(
        Translation3::new(
            tool.position_m[0] + a[0] * config.action_pos_scale_m,
            tool.position_m[1] + a[1] * config.action_pos_scale_m,
            tool.position_m[2] + a[2] * config.action_pos_scale_m,
        ),
        UnitQuaternion::from_quaternion(raw),
    )
}

/// The arm angles `arm_angle = "search"` tries around `commanded_rad`, in its order (nearest
/// first, + before −), with their grid steps.
fn search_grid(commanded_rad: f64) -> impl Iterator<Item = (i32, f64)> {
    let steps = (ARM_ANGLE_SEARCH_RAD / ARM_ANGLE_SEARCH_STEP_RAD).round() as i32;
    (1..=steps).flat_map(|k| [k, -k]).map(move |k| {
        (
            k,
            wrap(commanded_rad + f64::from(k) * ARM_ANGLE_SEARCH_STEP_RAD),
        )
    })
}

/// The tool pose whose wrist point is `wrist` with the tool at rotation `rot`.
fn tool_for_wrist(arm: &ArmModel, wrist: Point3<f64>, rot: UnitQuaternion<f64>) -> Isometry3<f64> {
    let fk0 = arm.fk(&[0.0; 7]);
    let wrist_in_tool = fk0.tool.inverse_transform_point(&fk0.wrist);
    Isometry3::from_parts(
        Translation3::from(wrist.coords - rot * wrist_in_tool.coords),
        rot,
    )
}

/// Right and left wrists 0.20 m apart in y at the same height, elbows outward, targets elsewhere.
fn facing_arms_env(robot: &Arc<DualArmRobot>, config: &EnvConfig) -> DualArmEnv {
    let rot = fixed_tool_rotation();
    // The in-limit arm angle that puts the elbow furthest outward, so the wrists meet first.
    let start = |arm: &ArmModel, y: f64| {
        let tool = tool_for_wrist(arm, Point3::new(0.30, y, 1.0), rot);
        (0..72)
            .filter_map(|i| {
                let phi = -std::f64::consts::PI + i as f64 * std::f64::consts::PI / 36.0;
                let q = arm.ik(&tool, phi, &middle(arm)).ok()?;
                arm.within_limits(&q).then(|| (q, arm.fk(&q).elbow.y.abs()))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("an in-limit solution of the constructed pose")
            .0
    };
    let (qr, ql) = (start(&robot.right, -0.10), start(&robot.left, 0.10));
    let mut env = DualArmEnv::new(Arc::clone(robot), config, 1, 0.5).unwrap();
    env.start_round(task(
        robot,
        qr,
        ql,
        middle(&robot.right),
        middle(&robot.left),
    ));
    env
}

/// Every link pair of the configuration at or beyond its Table 4 limit.
fn clear_of_self_collision(env: &DualArmEnv) -> bool {
    let robot = env.robot();
    let fk_r = robot.right.fk(env.joints(ArmSide::Right));
    let fk_l = robot.left.fk(env.joints(ArmSide::Left));
    let d = PairDistances::compute(&robot.body, &arm_capsules(&fk_r), &arm_capsules(&fk_l));
    let limits = EnvConfig::default().collision_limits.as_array();
    [d.for_right(), d.for_left()]
        .iter()
        .all(|arm| arm.iter().zip(&limits).all(|(d, l)| d >= l))
}

#[test]
fn moving_into_the_other_arm_raises_self_collision_and_holds() {
    let robot = robot();
    let mut env = facing_arms_env(&robot, &EnvConfig::default());
    let c = final_curriculum();
    let toward_left = [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut hit = None;
    for cycle in 0..80 {
        let before = *env.joints(ArmSide::Right);
        let left_before = *env.joints(ArmSide::Left);
        let r = env.step(&[toward_left, ZERO], &c).unwrap();
        if r.right.events.self_collision {
            assert_eq!(
                *env.joints(ArmSide::Right),
                before,
                "the colliding arm holds"
            );
            assert_eq!(r.right.reward, -8.0);
            // The left arm's own (zero) move is held too: both arms have a link in the pair.
            assert!(r.left.events.self_collision);
            assert_eq!(*env.joints(ArmSide::Left), left_before);
            hit = Some(cycle);
            break;
        }
        assert!(!r.right.events.any(), "cycle {cycle}: {:?}", r.right.events);
    }
    let cycle =
        hit.expect("a collision within 80 cycles of moving 3.3 mm per cycle toward the other arm");
    // The arms start ≥ 0.14 m apart at the wrists and close at 1/300 m per cycle.
    assert!(cycle >= 5, "collided after {cycle} cycles");
}

#[test]
fn with_sliding_an_arm_moving_into_the_other_slides_along_it() {
    let robot = robot();
    let config = EnvConfig {
        self_collision: SelfCollisionResponse::Slide,
        ..EnvConfig::default()
    };
    let mut env = facing_arms_env(&robot, &config);
    let c = final_curriculum();
    // Toward the other arm and upward: the sideways part is stopped, the upward part goes on.
    let toward_left_and_up = [0.0, 1.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut contact = None;
    for cycle in 0..80 {
        let left_before = *env.joints(ArmSide::Left);
        let before = *env.joints(ArmSide::Right);
        let r = env.step(&[toward_left_and_up, ZERO], &c).unwrap();
        assert!(clear_of_self_collision(&env), "cycle {cycle}");
        if r.right.events.self_collision {
            assert_ne!(
                *env.joints(ArmSide::Right),
                before,
                "the colliding arm slides"
            );
            assert!(!r.right.held);
            assert_eq!(
                r.right.reward, -8.0,
                "a slide is still a self-collision event"
            );
            // The other arm is flagged as with holding, and not pushed away.
            assert!(r.left.events.self_collision);
            let pushed = env.joints(ArmSide::Left).iter().zip(&left_before);
            assert!(pushed.map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) < 1e-6);
            contact = Some(cycle);
            break;
        }
    }
    let cycle = contact.expect("contact within 80 cycles of moving toward the other arm");
    assert!(cycle >= 5, "contact after {cycle} cycles");
    let tool = |env: &DualArmEnv| nalgebra::Vector3::from(env.tool_pose(ArmSide::Right).position_m);
    let at_contact = tool(&env);
    let mut slid_cycles = 0;
    for _ in 0..30 {
        let r = env.step(&[toward_left_and_up, ZERO], &c).unwrap();
        assert!(clear_of_self_collision(&env));
        slid_cycles += usize::from(r.right.events.self_collision && !r.right.held);
    }
    let moved = tool(&env) - at_contact;
    // Held, the tool would stay put; sliding, it keeps moving (30 free cycles: 3 cm up, 10 cm
    // sideways) without closing in on the other arm.
    assert!(slid_cycles >= 25, "{slid_cycles} of 30 cycles slid");
    assert!(moved.z > 0.02, "rose {:.3} m along the other arm", moved.z);
    assert!(
        moved.y < 0.0,
        "{:.3} m further toward the other arm",
        moved.y
    );
}

#[test]
fn sliding_never_ends_a_cycle_in_self_collision() {
    // Random actions on collision-prone tasks: whatever the actions, each cycle's configuration
    // keeps every pair at or beyond its limit, and sliding holds far fewer arms than holding
    // (measured: 141 against 1 563 arm-cycles held by self-collision).
    let robot = robot();
    let held_cycles = |response: SelfCollisionResponse| {
        let config = EnvConfig {
            scenario: Scenario::CollisionProne,
            self_collision: response,
            max_steps: 200,
            joint_limit: JointLimitResponse::Clamp,
            ..lab_clamp()
        };
        let curriculum = Curriculum::final_values(config.curriculum);
        let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 5, 1.0).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (mut held, mut collisions) = (0, 0);
        for _ in 0..4_000 {
            if env.round_over() {
                env.reset(1.0).unwrap();
            }
            // Each arm heads for the other's side: y toward the middle, with random rest.
            let mut actions = [[0.0f32; 8]; 2];
            for (i, a) in actions.iter_mut().enumerate() {
                for v in a.iter_mut() {
                    *v = rng.random_range(-1.0..=1.0);
                }
                a[1] = if i == 0 { 1.0 } else { -1.0 };
            }
            let r = env.step(&actions, &curriculum).unwrap();
            assert!(clear_of_self_collision(&env));
            for side in ArmSide::BOTH {
                held += usize::from(r.arm(side).held && r.arm(side).events.self_collision);
                collisions += usize::from(r.arm(side).events.self_collision);
            }
        }
        (held, collisions)
    };
    let (held_hold, collisions_hold) = held_cycles(SelfCollisionResponse::Hold);
    let (held_slide, collisions_slide) = held_cycles(SelfCollisionResponse::Slide);
    assert!(collisions_hold > 500 && collisions_slide > 500);
    assert!(
        held_slide * 5 < held_hold,
        "held arm-cycles: slide {held_slide}, hold {held_hold}"
    );
}

#[test]
fn pushing_a_nearly_straight_arm_outward_raises_reach_and_holds() {
    let robot = robot();
    let arm = &robot.right;
    let mut q = middle(arm);
    q[3] = arm.limits().lower_rad[3] + 0.005; // elbow 0.005 rad inside its one-sided limit
    let mut env = DualArmEnv::new(Arc::clone(&robot), &EnvConfig::default(), 2, 0.5).unwrap();
    env.start_round(task(
        &robot,
        q,
        middle(&robot.left),
        middle(arm),
        middle(&robot.left),
    ));
    let fk = arm.fk(&q);
    let u = (fk.wrist - fk.shoulder).normalize();
    let m = u.abs().max();
    let a = [
        (u.x / m) as f32,
        (u.y / m) as f32,
        (u.z / m) as f32,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ];
    let r = env.step(&[a, ZERO], &final_curriculum()).unwrap();
    assert!(r.right.events.reach, "{:?}", r.right.events);
    assert!(!r.right.events.joint_limit && !r.right.events.self_collision);
    assert_eq!(*env.joints(ArmSide::Right), q);
    assert_eq!(r.right.reward, -8.0);
    assert!(!r.left.events.any());
}

/// The quaternion action that rotates the tool about joint 7's axis, and the angle it turns (rad).
fn rotate_about_joint7(arm: &ArmModel, q: &[f64; 7], sign: f64) -> ([f32; 8], f64) {
    let tool0 = arm.tool_at_zero();
    let axis_in_tool = tool0.rotation.inverse() * arm.axis_at_zero(6);
    let rot = arm.fk(q).tool.rotation;
    let cur = if rot.w < 0.0 {
        -rot.into_inner()
    } else {
        rot.into_inner()
    };
    let v = cur * Quaternion::from_parts(0.0, axis_in_tool * sign);
    let comps = [v.w, v.i, v.j, v.k];
    let m = comps.iter().fold(0.0f64, |acc, c| acc.max(c.abs()));
    let mut a = [0.0f32; 8];
    for i in 0..4 {
        a[3 + i] = (comps[i] / m) as f32;
    }
    // Δq = v/(100 m) ⇒ a rotation of about 2/(100 m) rad.
    (a, 2.0 / (100.0 * m))
}

/// A seeded configuration where the joint-7 rotation action turns the tool by more than `min_rad`.
fn config_with_fast_joint7(arm: &ArmModel, min_rad: f64, seed: u64) -> [f64; 7] {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    loop {
        let q = sample_joints(arm, 0.6, &mut rng);
        if rotate_about_joint7(arm, &q, 1.0).1 > min_rad {
            return q;
        }
    }
}

#[test]
fn a_fast_wrist_rotation_is_clamped_to_the_speed_limit() {
    let robot = robot();
    let arm = &robot.right;
    let config = EnvConfig::default();
    let max_step = config.max_joint_step_rad();
    let q = config_with_fast_joint7(arm, 1.3 * max_step, 7);
    let (a, _) = rotate_about_joint7(arm, &q, 1.0);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 3, 0.5).unwrap();
    env.start_round(task(
        &robot,
        q,
        middle(&robot.left),
        middle(arm),
        middle(&robot.left),
    ));
    let r = env.step(&[a, ZERO], &final_curriculum()).unwrap();
    assert!(r.right.events.singularity, "{:?}", r.right.events);
    assert!(!r.right.events.reach && !r.right.events.joint_limit);
    let after = env.joints(ArmSide::Right);
    let steps: Vec<f64> = (0..7).map(|i| after[i] - q[i]).collect();
    let largest = steps.iter().fold(0.0f64, |m, s| m.max(s.abs()));
    assert!(
        (largest - max_step).abs() < 1e-12,
        "largest joint step {largest} vs limit {max_step}"
    );
    assert!(
        (steps[6] - max_step).abs() < 1e-12,
        "joint 7 turned by the clamp: {steps:?}"
    );
    assert_eq!(r.right.reward, -8.0);
}

/// The authors' clamp: joints 2, 4, 6 count three times, 0.33 rad per cycle.
fn lab_clamp() -> EnvConfig {
    EnvConfig {
        max_joint_speed_rad_s: 41.25,
        joint_speed_weights: [1.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0],
        ..EnvConfig::default()
    }
}

#[test]
fn the_weighted_clamp_shortens_the_whole_step_and_keeps_its_direction() {
    let robot = robot();
    let arm = &robot.right;
    let start = middle(arm);
    // Joint 1 by 0.1 rad and joint 2 by 0.2 rad: joint 2's weighted step 0.6 rad is 0.6 / 0.33
    // times the limit, so both are shortened by that factor.
    let mut target = start;
    target[0] += 0.1;
    target[1] += 0.2;
    for (config, largest_weighted) in [(lab_clamp(), 0.33), (EnvConfig::default(), PI * 0.008)] {
        let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 3, 0.5).unwrap();
        env.start_round(task(
            &robot,
            start,
            middle(&robot.left),
            start,
            middle(&robot.left),
        ));
        let r = env
            .step_joints(&[target, middle(&robot.left)], &final_curriculum())
            .unwrap();
        assert!(r.right.events.singularity, "{:?}", r.right.events);
        let after = env.joints(ArmSide::Right);
        let weight = config.joint_speed_weights[1];
        // Joint 2 carries the largest weighted step; joint 1 keeps half of joint 2's step.
        assert!((weight * (after[1] - start[1]) - largest_weighted).abs() < 1e-12);
        assert!((2.0 * (after[0] - start[0]) - (after[1] - start[1])).abs() < 1e-12);
        for k in 2..7 {
            assert_eq!(after[k], start[k]);
        }
        assert_eq!(r.right.reward, -8.0);
    }
    // Under the lab clamp the same move at a third of the size passes unclamped.
    let mut small = start;
    small[0] += 0.1 / 3.0;
    small[1] += 0.2 / 3.0;
    let mut env = DualArmEnv::new(Arc::clone(&robot), &lab_clamp(), 3, 0.5).unwrap();
    env.start_round(task(
        &robot,
        start,
        middle(&robot.left),
        start,
        middle(&robot.left),
    ));
    let r = env
        .step_joints(&[small, middle(&robot.left)], &final_curriculum())
        .unwrap();
    assert!(!r.right.events.any(), "{:?}", r.right.events);
    assert_eq!(*env.joints(ArmSide::Right), small);
}

#[test]
fn planners_move_at_the_papers_joint_speed_whichever_clamp() {
    let step = PI * 0.008;
    assert!((EnvConfig::default().planner_joint_step_rad() - step).abs() < 1e-15);
    assert!((lab_clamp().planner_joint_step_rad() - step).abs() < 1e-15);
    // A clamp tighter than π rad/s on its heaviest joint slows the planners to it.
    let tight = EnvConfig {
        max_joint_speed_rad_s: 3.0,
        joint_speed_weights: [1.0, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0],
        ..EnvConfig::default()
    };
    assert!((tight.planner_joint_step_rad() - 1.5 * 0.008).abs() < 1e-15);
}

#[test]
fn a_continuous_joint_turns_past_half_a_turn_without_a_joint_limit_event() {
    let robot = robot();
    let arm = &robot.right;
    assert_eq!(
        arm.limits().continuous,
        [true, false, true, false, true, false, true]
    );
    let mut q = config_with_fast_joint7(arm, 0.03, 11);
    q[6] = PI - 0.01;
    let (a, turn) = rotate_about_joint7(arm, &q, 1.0);
    assert!(turn > 0.01);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &EnvConfig::default(), 4, 0.5).unwrap();
    env.start_round(task(
        &robot,
        q,
        middle(&robot.left),
        middle(arm),
        middle(&robot.left),
    ));
    let r = env.step(&[a, ZERO], &final_curriculum()).unwrap();
    assert!(
        !r.right.events.joint_limit && !r.right.events.reach,
        "{:?}",
        r.right.events
    );
    let after = env.joints(ArmSide::Right)[6];
    // The IK keeps the joint continuous (nearest 2π-equivalent), past π.
    assert!(after > PI && after < PI + 0.1, "joint 7 at {after}");
    // Its joint-limit index reads the angle modulo 2π: just above −1.
    let spec = ObservationSpec::new(EnvConfig::default().observation);
    let slot = spec
        .slots
        .iter()
        .position(|s| s.name == "j_info.joint_limit_7")
        .unwrap();
    let index = f64::from(env.observation(ArmSide::Right)[slot]);
    assert!((index - ((after - TAU) / PI)).abs() < 1e-6, "index {index}");
    assert!(index > -1.0 && index < -0.97);
}

#[test]
fn turning_joint_7_past_its_limit_raises_joint_limit_and_holds() {
    let robot = iiwa_robot();
    let arm = &robot.right;
    let mut q = config_with_fast_joint7(arm, 0.03, 11);
    q[6] = arm.limits().upper_rad[6] - 0.01;
    let (a, turn) = rotate_about_joint7(arm, &q, 1.0);
    assert!(turn > 0.01);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &EnvConfig::default(), 4, 0.5).unwrap();
    env.start_round(task(
        &robot,
        q,
        middle(&robot.left),
        middle(arm),
        middle(&robot.left),
    ));
    let r = env.step(&[a, ZERO], &final_curriculum()).unwrap();
    assert!(r.right.events.joint_limit, "{:?}", r.right.events);
    assert!(!r.right.events.reach);
    assert_eq!(*env.joints(ArmSide::Right), q);
    assert_eq!(r.right.reward, -8.0);
}

#[test]
fn arm_angle_search_keeps_the_commanded_tool_pose_inside_joint_limits_and_joint_step() {
    let robot = robot();
    let lab_clamp = |arm_angle| EnvConfig {
        joint_limit: JointLimitResponse::Clamp,
        arm_angle,
        max_joint_speed_rad_s: 41.25,
        joint_speed_weights: [1.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0],
        ..EnvConfig::default()
    };
    let config = lab_clamp(ArmAngleResolution::Search);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 21, 1.0).unwrap();
    // The same cycles at the commanded φ, each started from the searching env's state.
    let commanded = lab_clamp(ArmAngleResolution::Commanded);
    let mut fixed = DualArmEnv::new(Arc::clone(&robot), &commanded, 21, 1.0).unwrap();
    let c = final_curriculum();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    // Cycles with a joint-limit / singularity event at the commanded φ, and those resolved.
    let (mut limit, mut limit_resolved, mut step, mut step_resolved) = (0, 0, 0, 0);
    // Joint-limit cycles moved toward another arm angle's solution inside the limits, shortened.
    let mut shortened = 0;
    for _ in 0..20_000 {
        if env.round_over() {
            env.reset(1.0).unwrap();
        }
        fixed.restore(&env.snapshot());
        let sides = ArmSide::BOTH;
        let before = sides.map(|s| (env.tool_pose(s), env.arm_angle_rad(s), *env.joints(s)));
        let mut actions = [[0.0f32; 8]; 2];
        for v in actions.iter_mut().flatten() {
            *v = rng.random_range(-1.0..=1.0);
        }
        let r = env.step(&actions, &c).unwrap();
        let rf = fixed.step(&actions, &c).unwrap();
        for (i, side) in sides.into_iter().enumerate() {
            let (e, ef) = (r.arm(side).events, rf.arm(side).events);
            if e.self_collision || ef.self_collision {
                // Held (self-collision hold) from proposals that may differ: not compared.
                continue;
            }
            if !ef.joint_limit && !ef.singularity {
                // Nothing to resolve: the same cycle.
                assert_eq!(env.joints(side), fixed.joints(side));
                assert_eq!(e, ef);
                continue;
            }
            // Never an event the commanded φ did not have.
            assert!(!e.joint_limit || ef.joint_limit, "{e:?} {ef:?}");
            limit += usize::from(ef.joint_limit);
            step += usize::from(ef.singularity && !ef.joint_limit);
            let arm = robot.arm(side);
            let (tool, phi, joints) = before[i];
            let after = *env.joints(side);
            let step_ratio = |q: &[f64; 7]| {
                (0..7)
                    .map(|k| config.joint_speed_weights[k] * (q[k] - joints[k]).abs())
                    .fold(0.0, f64::max)
                    / config.max_joint_step_rad()
            };
            let fits = |q: &[f64; 7]| arm.within_limits(q) && step_ratio(q) <= 1.0;
            let a = actions[i].map(f64::from);
            let commanded_phi = wrap(phi + a[7] * PI * config.action_arm_angle_scale);
            let desired = commanded_tool(&tool, &a, &config);
            // The IK at each arm angle of the search grid, in the search's order.
            let grid = search_grid(commanded_phi)
                .filter_map(|(k, phi)| arm.ik(&desired, phi, &joints).ok().map(|q| (k, q)));
            if ef.joint_limit && !e.joint_limit && e.singularity {
                // No arm angle fits both: the step toward the nearest solution inside the
                // limits, shortened to the joint step.
                let mut nearest = None;
                for (k, q) in grid {
                    assert!(!fits(&q), "φ step {k} fits");
                    if nearest.is_none() && arm.within_limits(&q) {
                        nearest = Some((k, q));
                    }
                }
                let (_, q) = nearest.expect("a solution inside the limits");
                let ratio = step_ratio(&q);
                for j in 0..7 {
                    let expected = joints[j] + (q[j] - joints[j]) / ratio;
                    assert!((after[j] - expected).abs() < 1e-9, "joint {j}");
                }
                shortened += 1;
                continue;
            }
            if e.joint_limit || e.singularity {
                continue;
            }
            limit_resolved += usize::from(ef.joint_limit);
            step_resolved += usize::from(ef.singularity && !ef.joint_limit);
            // Resolved: inside the limits, within the joint step, the tool where the action put
            // it, only φ moved: to the first arm angle of the grid that fits.
            assert!(fits(&after));
            let dphi = wrap(env.arm_angle_rad(side) - commanded_phi);
            let found = (dphi / ARM_ANGLE_SEARCH_STEP_RAD).round() as i32;
            assert!(
                (dphi - f64::from(found) * ARM_ANGLE_SEARCH_STEP_RAD).abs() < 1e-6 && found != 0,
                "Δφ {dphi}"
            );
            let first = grid.into_iter().find(|(_, q)| fits(q)).map(|(k, _)| k);
            assert_eq!(first, Some(found));
            let tool_after = env.tool_pose(side);
            for k in 0..3 {
                assert!((tool_after.position_m[k] - desired.translation.vector[k]).abs() < 1e-9);
            }
            let q = desired.rotation.quaternion();
            assert!(quat_distance(&tool_after.quat, &[q.w, q.i, q.j, q.k]) < 1e-9);
        }
    }
    // Measured: 271 of 425 joint-limit and 289 of 752 joint-step cycles of random actions
    // resolved, 3 joint-limit cycles shortened toward another arm angle.
    assert!(limit >= 100 && step >= 100, "{limit} / {step} event cycles");
    assert!(limit_resolved * 2 >= limit, "{limit_resolved} of {limit}");
    assert!(step_resolved * 4 >= step, "{step_resolved} of {step}");
    assert!(
        shortened >= 1,
        "{shortened} shortened toward another arm angle"
    );
}

/// Joint 6 pushed past its upper limit by a tool rotation (the policy's commonest joint-limit
/// event): where the arm angles near the commanded one all leave the limits, the search over the
/// whole turn steps toward the nearest arm angle whose solution stays inside them, often more
/// than 0.3 rad away, instead of clamping joint 6.
#[test]
fn pushing_joint_6_past_its_limit_steps_toward_an_arm_angle_that_keeps_it_inside() {
    let robot = robot();
    let arm = &robot.right;
    let lab_clamp = |arm_angle| EnvConfig {
        joint_limit: JointLimitResponse::Clamp,
        arm_angle,
        max_joint_speed_rad_s: 41.25,
        joint_speed_weights: [1.0, 3.0, 1.0, 3.0, 1.0, 3.0, 1.0],
        ..EnvConfig::default()
    };
    let config = lab_clamp(ArmAngleResolution::Search);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 4, 1.0).unwrap();
    let mut fixed = DualArmEnv::new(
        Arc::clone(&robot),
        &lab_clamp(ArmAngleResolution::Commanded),
        4,
        1.0,
    )
    .unwrap();
    let quat = |q: &[f64; 7]| {
        let r = arm.fk(q).tool.rotation;
        [r.w, r.i, r.j, r.k]
    };
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut pushed, mut avoided, mut far) = (0, 0, 0);
    for _ in 0..400 {
        let mut q = sample_joints(arm, 1.0, &mut rng);
        q[5] = arm.limits().upper_rad[5] - 0.002;
        let t = task(&robot, q, middle(&robot.left), q, middle(&robot.left));
        fixed.start_round(t);
        env.start_round(t);
        // The tool rotation that turning joint 6 by +0.02 rad makes, as a quaternion action
        // (on the quaternion as the environment observes it).
        let mut beyond = q;
        beyond[5] += 0.02;
        let tool0 = env.tool_pose(ArmSide::Right);
        let (q0, q1) = (tool0.quat, quat(&beyond));
        let sign = if q0.iter().zip(&q1).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
            -1.0
        } else {
            1.0
        };
        let d: [f64; 4] = std::array::from_fn(|k| sign * q1[k] - q0[k]);
        let m = d.iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
        let mut a = [0.0f32; 8];
        for k in 0..4 {
            a[3 + k] = (d[k] / m) as f32;
        }
        let phi = env.arm_angle_rad(ArmSide::Right);
        let rf = fixed.step(&[a, ZERO], &final_curriculum()).unwrap();
        let r = env.step(&[a, ZERO], &final_curriculum()).unwrap();
        if !rf.right.events.joint_limit
            || rf.right.events.self_collision
            || r.right.events.self_collision
        {
            continue;
        }
        pushed += 1;
        // The nearest arm angle of the grid whose solution is inside the limits.
        let desired = commanded_tool(&tool0, &a.map(f64::from), &config);
        let nearest = search_grid(phi)
            .find(|&(_, other)| {
                arm.ik(&desired, other, &q)
                    .is_ok_and(|s| arm.within_limits(&s))
            })
            .map(|(k, _)| k);
        // A joint-limit event exactly where no arm angle keeps the joints inside.
        assert_eq!(r.right.events.joint_limit, nearest.is_none());
        let Some(k) = nearest else {
            continue;
        };
        avoided += 1;
        let after = *env.joints(ArmSide::Right);
        assert!(arm.within_limits(&after));
        assert!(after != q, "the arm moves");
        far += usize::from(f64::from(k.abs()) * ARM_ANGLE_SEARCH_STEP_RAD > 0.3 + 1e-9);
    }
    // Measured: 290 pushed, 270 avoided, 8 of them more than 0.3 rad away.
    assert!(
        pushed >= 200 && avoided * 2 >= pushed && far >= 4,
        "{pushed} {avoided} {far}"
    );
}

#[test]
fn with_clamping_a_joint_past_its_limit_stops_at_the_limit_and_the_arm_moves_on() {
    let robot = iiwa_robot();
    let arm = &robot.right;
    let mut q = config_with_fast_joint7(arm, 0.03, 11);
    q[6] = arm.limits().upper_rad[6] - 0.01;
    let (a, _) = rotate_about_joint7(arm, &q, 1.0);
    // The same rotation plus a small tool move: joint 7 would leave its limit, the rest is free.
    let mut a = a;
    a[0] = 0.3;
    let config = EnvConfig {
        joint_limit: JointLimitResponse::Clamp,
        ..EnvConfig::default()
    };
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 4, 0.5).unwrap();
    env.start_round(task(
        &robot,
        q,
        middle(&robot.left),
        middle(arm),
        middle(&robot.left),
    ));
    let r = env.step(&[a, ZERO], &final_curriculum()).unwrap();
    assert!(
        r.right.events.joint_limit && !r.right.held,
        "{:?}",
        r.right.events
    );
    let after = *env.joints(ArmSide::Right);
    assert_eq!(
        after[6],
        arm.limits().upper_rad[6],
        "joint 7 stops at its limit"
    );
    assert!(arm.within_limits(&after));
    assert!((0..6).any(|k| after[k] != q[k]), "the other joints moved");
    assert_eq!(r.right.reward, -8.0);
    // Held instead, the arm keeps its joints.
    let mut held = DualArmEnv::new(Arc::clone(&robot), &EnvConfig::default(), 4, 0.5).unwrap();
    held.start_round(task(
        &robot,
        q,
        middle(&robot.left),
        middle(arm),
        middle(&robot.left),
    ));
    let r = held.step(&[a, ZERO], &final_curriculum()).unwrap();
    assert!(r.right.events.joint_limit && r.right.held);
    assert_eq!(*held.joints(ArmSide::Right), q);
}

#[test]
fn a_reached_arm_waits_for_the_other_and_the_round_ends_when_both_reach() {
    let robot = robot();
    let (mr, ml) = (middle(&robot.right), middle(&robot.left));
    let mut far_l = ml;
    far_l[0] += 0.3;
    let mut env = DualArmEnv::new(Arc::clone(&robot), &EnvConfig::default(), 5, 0.5).unwrap();
    // Right starts at its target, left 0.3 rad of joint 1 away from its.
    env.start_round(task(&robot, mr, ml, mr, far_l));
    let c = final_curriculum();
    let r = env.step(&[ZERO, ZERO], &c).unwrap();
    assert!(r.right.terminated && r.right.active && !r.right.truncated);
    assert!(!r.left.terminated && !r.round_ended);
    let held = *env.joints(ArmSide::Right);
    let push = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let r = env.step(&[push, ZERO], &c).unwrap();
    assert!(
        !r.right.active && !r.right.terminated,
        "the reached arm no longer acts"
    );
    assert_eq!(*env.joints(ArmSide::Right), held);
    assert!(r.left.active && !r.round_ended);

    // Now both start at their targets: one cycle ends the round as a success.
    env.start_round(task(&robot, mr, ml, mr, ml));
    let r = env.step(&[ZERO, ZERO], &c).unwrap();
    assert!(r.right.terminated && r.left.terminated && r.round_ended && r.round_succeeded);
    assert!(
        env.step(&[ZERO, ZERO], &c).is_err(),
        "stepping a finished round is an error"
    );
}

#[test]
fn a_round_longer_than_max_steps_is_truncated_not_terminated() {
    let robot = robot();
    let config = EnvConfig {
        max_steps: 5,
        ..EnvConfig::default()
    };
    let (mr, ml) = (middle(&robot.right), middle(&robot.left));
    let mut far_r = mr;
    far_r[1] += 0.4;
    let mut far_l = ml;
    far_l[1] += 0.4;
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 6, 0.5).unwrap();
    env.start_round(task(&robot, mr, ml, far_r, far_l));
    let c = final_curriculum();
    let mut last: Option<StepResult> = None;
    for _ in 0..5 {
        let r = env.step(&[ZERO, ZERO], &c).unwrap();
        assert!(last.is_none_or(|l| !l.round_ended));
        last = Some(r);
    }
    let r = last.unwrap();
    assert!(r.round_ended && !r.round_succeeded);
    assert!(r.right.truncated && r.left.truncated);
    assert!(!r.right.terminated && !r.left.terminated);
    // Not moving: R_pos + R_ang = R_pos/2 (cos θ_v = 0), plus R_quat and −1.
    assert!(!r.right.events.any());
    let expected = -r.right.pos_error_m / 2.0 + r.right.dense.r_quat - 1.0;
    assert!((f64::from(r.right.reward) - expected).abs() < 1e-5);
}

/// The two T_vec settings the configs use: the SPEC's scales and the softened ones.
const T_VEC_SCALES: [(PosVecScale, QuatVecScale); 2] = [
    (PosVecScale::Box, QuatVecScale::Step),
    (PosVecScale::Softened, QuatVecScale::Softened),
];

/// The first of 10 short-arc slerp steps from `q` toward `q_tar`, in closed form.
fn first_slerp_step(q: &[f64; 4], q_tar: &[f64; 4]) -> [f64; 4] {
    let dot: f64 = (0..4).map(|i| q[i] * q_tar[i]).sum();
    let t = q_tar.map(|c| c * dot.signum());
    let omega = dot.abs().min(1.0).acos();
    if omega < 1e-9 {
        return *q;
    }
    let (a, b) = ((0.9 * omega).sin(), (0.1 * omega).sin());
    std::array::from_fn(|i| (a * q[i] + b * t[i]) / omega.sin())
}

#[test]
fn t_vec_is_the_tool_to_target_vector_and_slerp_step_at_their_configured_scales() {
    let robot = robot();
    // Upper arm + forearm + end link of the shipped robot.
    let box_half_size_m = 0.29 + 0.27 + 0.24;
    for (pos_vec, quat_vec) in T_VEC_SCALES {
        let config = EnvConfig {
            observation: ObservationGroups {
                pos_vec,
                quat_vec,
                ..ObservationGroups::default()
            },
            ..EnvConfig::default()
        };
        let c = final_curriculum();
        let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 2, 1.0).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let (mut closest_m, mut closest_quat) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..300 {
            if env.round_over() {
                env.reset(1.0).unwrap();
            }
            for side in ArmSide::BOTH {
                let tool = env.tool_pose(side);
                let target = env.goal(side).pose;
                let d: [f64; 3] =
                    std::array::from_fn(|k| tool.position_m[k] - target.position_m[k]);
                let norm = d.iter().map(|v| v * v).sum::<f64>().sqrt();
                closest_m = closest_m.min(norm);
                let scale = match pos_vec {
                    PosVecScale::Box => box_half_size_m,
                    PosVecScale::Softened => norm + POS_VEC_SOFTENING_M,
                };
                let obs = env.observation(side);
                for k in 0..3 {
                    let expected = d[k] / scale;
                    assert!(
                        (f64::from(obs[8 + k]) - expected).abs() < 1e-6,
                        "{pos_vec:?}"
                    );
                }
                let q1 = first_slerp_step(&tool.quat, &target.quat);
                let step: [f64; 4] = std::array::from_fn(|k| q1[k] - tool.quat[k]);
                let step_norm = step.iter().map(|v| v * v).sum::<f64>().sqrt();
                closest_quat = closest_quat.min(quat_distance(&tool.quat, &target.quat));
                let scale = match quat_vec {
                    QuatVecScale::Step => 5.0,
                    QuatVecScale::Softened => 1.0 / (step_norm + QUAT_VEC_SOFTENING),
                };
                for k in 0..4 {
                    let expected = step[k] * scale;
                    assert!(
                        (f64::from(obs[11 + k]) - expected).abs() < 1e-6,
                        "{quat_vec:?}"
                    );
                }
            }
            // Straight at the targets, so that some cycles are close to them.
            let mut actions = [[0.0f32; 8]; 2];
            for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                let o = env.observation(side);
                for k in 0..7 {
                    let gain = if k < 3 { -50.0 } else { 50.0 };
                    actions[i][k] =
                        (o[8 + k] * gain).clamp(-1.0, 1.0) + rng.random_range(-0.1..0.1);
                }
            }
            env.step(&actions, &c).unwrap();
        }
        assert!(closest_m < 0.05, "{pos_vec:?}: closest {closest_m:.3} m");
        assert!(
            closest_quat < 0.1,
            "{quat_vec:?}: closest {closest_quat:.3}"
        );
    }
}

#[test]
fn observations_are_finite_and_within_their_documented_bounds() {
    for (pos_vec, quat_vec) in T_VEC_SCALES {
        observations_within_bounds(pos_vec, quat_vec);
    }
}

fn observations_within_bounds(pos_vec: PosVecScale, quat_vec: QuatVecScale) {
    let robot = robot();
    let config = EnvConfig {
        max_steps: 200,
        observation: ObservationGroups {
            pos_vec,
            quat_vec,
            ..ObservationGroups::default()
        },
        ..EnvConfig::default()
    };
    let spec = ObservationSpec::new(config.observation);
    let mut venv = VecEnv::new(Arc::clone(&robot), &config, 42).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut checked = 0usize;
    let mut actions = vec![[[0.0f32; 8]; 2]; venv.len()];
    let tolerance = 1e-5;
    while checked < 10_000 {
        for pair in actions.iter_mut() {
            for a in pair.iter_mut() {
                for v in a.iter_mut() {
                    *v = rng.random_range(-1.0..=1.0);
                }
            }
        }
        let results = venv.step(&actions).unwrap();
        for r in results.iter().flatten() {
            for step in [&r.right, &r.left] {
                let obs = &step.observation[..spec.dim()];
                for (v, slot) in obs.iter().zip(&spec.slots) {
                    assert!(v.is_finite(), "{} = {v}", slot.name);
                    assert!(
                        *v >= slot.min - tolerance && *v <= slot.max + tolerance,
                        "{} = {v} outside [{}, {}]",
                        slot.name,
                        slot.min,
                        slot.max
                    );
                }
                assert!(step.reward.is_finite());
            }
            checked += 1;
        }
    }
}

fn trajectory(
    threads: usize,
    mode: SimMode,
    parallel: Parallelism,
    steps: usize,
) -> Vec<(Vec<f32>, f32, f32)> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let robot = robot();
        let config = EnvConfig {
            max_steps: 60,
            mode,
            parallel,
            ..EnvConfig::default()
        };
        let mut venv = VecEnv::new(robot, &config, 1234).unwrap();
        assert_eq!(
            venv.is_parallel(),
            parallel == Parallelism::Always
                || (parallel == Parallelism::Auto && mode == SimMode::Dynamic)
        );
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut out = Vec::new();
        for _ in 0..steps {
            let actions: Vec<[[f32; 8]; 2]> = (0..venv.len())
                .map(|_| {
                    [
                        [0; 8].map(|_: i32| rng.random_range(-1.0f32..=1.0)),
                        [0; 8].map(|_: i32| rng.random_range(-1.0f32..=1.0)),
                    ]
                })
                .collect();
            for r in venv.step(&actions).unwrap().iter().flatten() {
                out.push((r.right.observation.to_vec(), r.right.reward, r.left.reward));
            }
        }
        out.push((vec![venv.curriculum().range as f32], 0.0, 0.0));
        out
    })
}

#[test]
fn same_seed_gives_identical_trajectories_with_one_and_two_threads() {
    // Kinematic: rayon on 1 and 2 threads and the plain loop agree.
    let one = trajectory(1, SimMode::Kinematic, Parallelism::Always, 300);
    let two = trajectory(2, SimMode::Kinematic, Parallelism::Always, 300);
    let plain = trajectory(2, SimMode::Kinematic, Parallelism::Never, 300);
    assert_eq!(one.len(), two.len());
    assert!(one.len() > 1000, "{} steps recorded", one.len());
    assert!(one == two, "trajectories differ between 1 and 2 threads");
    assert!(one == plain, "rayon and the plain loop differ");
    // Dynamic mode (rayon by default): 1 and 2 threads agree, rounds end and reset in between.
    let one = trajectory(1, SimMode::Dynamic, Parallelism::Auto, 80);
    let two = trajectory(2, SimMode::Dynamic, Parallelism::Auto, 80);
    assert!(one.len() > 300, "{} steps recorded", one.len());
    assert!(
        one == two,
        "dynamic trajectories differ between 1 and 2 threads"
    );
}

fn rapier_checked_pair_is_free(
    world: &mut RobotWorld,
    robot: &DualArmRobot,
    qr: &[f64; 7],
    ql: &[f64; 7],
    limits: &[f64; 15],
) -> bool {
    world.set_joints(qr, ql);
    let radius = |side: usize, role: usize| {
        let arm = if side == 0 { &robot.right } else { &robot.left };
        let fk = arm.fk(&[0.0; 7]);
        [fk.shoulder_link, fk.upper_arm, fk.forearm, fk.end_link][role].radius_m
    };
    // Surface distance + radii = core-segment distance, compared against Table 4 (C_indx order).
    for arm in 0..2 {
        let other = 1 - arm;
        for (row, role) in [1usize, 2, 3].into_iter().enumerate() {
            let r_self = radius(arm, role);
            let body =
                world.collider_distance_m(Some((arm, role)), None) + r_self + robot.body.radius_m;
            let shoulder = world.collider_distance_m(Some((arm, role)), Some((other, 0)))
                + r_self
                + radius(other, 0);
            if body < limits[5 * row] || shoulder < limits[5 * row + 1] {
                return false;
            }
            for (col, other_role) in [1usize, 2, 3].into_iter().enumerate() {
                let d = world.collider_distance_m(Some((arm, role)), Some((other, other_role)))
                    + r_self
                    + radius(other, other_role);
                if d < limits[5 * row + 2 + col] {
                    return false;
                }
            }
        }
    }
    true
}

#[test]
fn task_joint_ranges_bound_the_drawn_joints_and_default_to_the_limits() {
    let robot = robot();
    let config = EnvConfig::default();
    let deg = [
        [-135.0, 135.0],
        [-30.0, 150.0],
        [0.0, 0.0],
        [32.0, 175.0],
        [-180.0, 180.0],
        [-130.0, 130.0],
        [-180.0, 180.0],
    ];
    let ranges: [[f64; 2]; 7] = deg.map(|[lo, hi]: [f64; 2]| [lo.to_radians(), hi.to_radians()]);
    let ranged = EnvConfig {
        task_joint_ranges_deg: Some(deg),
        ..config.clone()
    };
    let sampler = TaskSampler::new(&robot, &ranged, Scenario::Random).unwrap();
    // Eq. 25 at S = 0.9: every drawn joint inside the central 90 % of its range, and the draws
    // spread over nearly all of it (joint 3 exactly at its single value).
    let s = 0.9;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut lo, mut hi) = ([f64::INFINITY; 7], [f64::NEG_INFINITY; 7]);
    for _ in 0..2_000 {
        let t = sampler.sample(&robot, s, &mut rng).unwrap();
        for q in [
            t.right.start_joints,
            t.right.target_joints,
            t.left.start_joints,
            t.left.target_joints,
        ] {
            for i in 0..7 {
                lo[i] = lo[i].min(q[i]);
                hi[i] = hi[i].max(q[i]);
            }
        }
    }
    for i in 0..7 {
        let [a, b] = ranges[i];
        let (mid, half) = (0.5 * (a + b), 0.5 * s * (b - a));
        assert!(
            lo[i] >= mid - half - 1e-12 && hi[i] <= mid + half + 1e-12,
            "joint {}",
            i + 1
        );
        assert!(
            hi[i] - lo[i] >= 0.95 * 2.0 * half,
            "joint {}: {} … {}",
            i + 1,
            lo[i],
            hi[i]
        );
    }
    assert_eq!((lo[2], hi[2]), (0.0, 0.0));
    // Ranges equal to the limits (±180° for the continuous joints) draw what the limits do.
    for arm in [&robot.right, &robot.left] {
        let lim = arm.limits();
        let as_ranges: [[f64; 2]; 7] =
            std::array::from_fn(|i| [lim.lower_rad[i], lim.upper_rad[i]]);
        let (mut r1, mut r2) = (ChaCha8Rng::seed_from_u64(9), ChaCha8Rng::seed_from_u64(9));
        for _ in 0..100 {
            assert_eq!(
                sample_joints(arm, 1.0, &mut r1),
                sample_joints_in(&as_ranges, 1.0, &mut r2)
            );
        }
    }
}

#[test]
fn sampled_tasks_never_start_or_end_in_collision_and_respect_their_scenario() {
    let robot = robot();
    let config = EnvConfig::default();
    let limits = config.collision_limits.as_array();
    let mut world = RobotWorld::new(&robot, &config.dynamics, config.cycle_s).unwrap();
    let rot = fixed_tool_rotation();
    for (scenario, count) in [
        (Scenario::Random, 10_000),
        (Scenario::CollisionProne, 2_000),
        (Scenario::FixedOrientation, 2_000),
    ] {
        let sampler = TaskSampler::new(&robot, &config, scenario).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(77);
        for _ in 0..count {
            let t = sampler.sample(&robot, 1.0, &mut rng).unwrap();
            for (qr, ql) in [
                (t.right.start_joints, t.left.start_joints),
                (t.right.target_joints, t.left.target_joints),
            ] {
                assert!(
                    rapier_checked_pair_is_free(&mut world, &robot, &qr, &ql, &limits),
                    "{scenario:?}: {qr:?} {ql:?}"
                );
                for (arm, q) in [(&robot.right, qr), (&robot.left, ql)] {
                    assert!(arm.within_limits(&q));
                    let tool = arm.fk(&q).tool;
                    match scenario {
                        Scenario::CollisionProne => {
                            assert!(tool.translation.vector.y.abs() <= 0.20)
                        }
                        Scenario::FixedOrientation => assert!(tool.rotation.angle_to(&rot) < 1e-9),
                        Scenario::Random | Scenario::MovingTarget | Scenario::PickPlace => {}
                    }
                }
            }
        }
    }
}

#[test]
fn eq_25_draws_stay_within_the_scaled_range() {
    let robot = robot();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for s in [0.5, 0.73, 0.95] {
        for _ in 0..2000 {
            let q = sample_joints(&robot.left, s, &mut rng);
            let lim = robot.left.limits();
            for i in 0..7 {
                let g = lim.upper_rad[i] - lim.lower_rad[i];
                let mu = 0.5 * (lim.upper_rad[i] + lim.lower_rad[i]);
                assert!((q[i] - mu).abs() <= 0.5 * s * g + 1e-12);
            }
        }
    }
}

/// The rapier world holds the same capsules as our FK (to 1e-12 m), and rapier/parry's
/// capsule–capsule distance agrees with our closed-form segment distance minus the radii; parry
/// runs GJK for capsule pairs to its own tolerance (seen: up to 1.1e-5 m), hence 1e-4 m there.
#[test]
fn rapier_colliders_agree_with_the_segment_distances() {
    let robot = robot();
    let config = EnvConfig::default();
    let mut world = RobotWorld::new(&robot, &config.dynamics, config.cycle_s).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for _ in 0..500 {
        let qr = sample_joints(&robot.right, 1.0, &mut rng);
        let ql = sample_joints(&robot.left, 1.0, &mut rng);
        world.set_joints(&qr, &ql);
        let (fr, fl) = (robot.right.fk(&qr), robot.left.fk(&ql));
        let d = PairDistances::compute(&robot.body, &arm_capsules(&fr), &arm_capsules(&fl));
        let caps_r = [fr.upper_arm, fr.forearm, fr.end_link];
        let caps_l = [fl.upper_arm, fl.forearm, fl.end_link];
        for (arm, fk) in [(0, &fr), (1, &fl)] {
            let ours = [fk.shoulder_link, fk.upper_arm, fk.forearm, fk.end_link];
            for (role, c) in ours.iter().enumerate() {
                let r = world
                    .collider_capsule(Some((arm, role)))
                    .expect("a capsule collider");
                // The segment may be stored either way round.
                let same = (r.a - c.a).norm().max((r.b - c.b).norm());
                let swapped = (r.a - c.b).norm().max((r.b - c.a).norm());
                assert!(
                    same.min(swapped) < 1e-12,
                    "arm {arm} role {role}: {r:?} vs {c:?}"
                );
                assert_eq!(r.radius_m, c.radius_m);
            }
        }
        for i in 0..3 {
            let rapier_body = world.collider_distance_m(Some((0, i + 1)), None);
            let ours = (d.right_static_m[i][0] - caps_r[i].radius_m - robot.body.radius_m).max(0.0);
            assert!(
                (rapier_body - ours).abs() < 1e-4,
                "body: rapier {rapier_body} ours {ours}"
            );
            for j in 0..3 {
                let rapier = world.collider_distance_m(Some((0, i + 1)), Some((1, j + 1)));
                let ours = (d.arm_arm_m[i][j] - caps_r[i].radius_m - caps_l[j].radius_m).max(0.0);
                assert!(
                    (rapier - ours).abs() < 1e-4,
                    "pair {i},{j}: rapier {rapier} ours {ours}"
                );
                assert!(
                    (segment_distance_m(&caps_r[i], &caps_l[j]) - d.arm_arm_m[i][j]).abs() < 1e-15
                );
            }
        }
    }
}

#[test]
fn a_restored_snapshot_continues_exactly() {
    let robot = robot();
    let config = EnvConfig {
        max_steps: 40,
        ..EnvConfig::default()
    };
    let c = Curriculum::new(config.curriculum);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut actions = Vec::new();
    for _ in 0..300 {
        actions.push([
            [0; 8].map(|_: i32| rng.random_range(-1.0f32..=1.0)),
            [0; 8].map(|_: i32| rng.random_range(-1.0f32..=1.0)),
        ]);
    }
    let run = |env: &mut DualArmEnv, actions: &[[[f32; 8]; 2]]| {
        let mut out = Vec::new();
        for a in actions {
            let r = env.step(a, &c).unwrap();
            out.push((
                r.right.observation,
                r.left.observation,
                r.right.reward,
                r.left.reward,
            ));
            if r.round_ended {
                env.reset(0.7).unwrap();
            }
        }
        out
    };
    let mut original = DualArmEnv::new(Arc::clone(&robot), &config, 12, 0.5).unwrap();
    run(&mut original, &actions[..117]);
    let snapshot = original.snapshot();
    let expected = run(&mut original, &actions[117..]);
    let mut other = DualArmEnv::new(Arc::clone(&robot), &config, 999, 0.5).unwrap();
    other.restore(&snapshot);
    let json = serde_json::to_string(&other.snapshot()).unwrap();
    assert_eq!(
        serde_json::from_str::<dual_arm_env::env::EnvSnapshot>(&json).unwrap(),
        snapshot
    );
    assert!(run(&mut other, &actions[117..]) == expected);
}

#[test]
fn held_is_an_active_arm_that_did_not_move() {
    // Random actions on collision-prone tasks: the safety layer holds arms often. In kinematic
    // mode a held arm's joints are exactly the previous ones; an arm that did not move was held
    // (a step that is accepted moves it).
    let robot = iiwa_robot();
    let config = EnvConfig {
        scenario: Scenario::CollisionProne,
        max_steps: 100,
        ..EnvConfig::default()
    };
    let curriculum = Curriculum::final_values(config.curriculum);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 3, 1.0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let (mut held, mut still_not_held) = (0, 0);
    for _ in 0..6_000 {
        if env.round_over() {
            env.reset(1.0).unwrap();
            assert!(!env.held(ArmSide::Right) && !env.held(ArmSide::Left));
        }
        let before = [*env.joints(ArmSide::Right), *env.joints(ArmSide::Left)];
        let mut actions = [[0.0f32; 8]; 2];
        for v in actions.iter_mut().flatten() {
            *v = rng.random_range(-1.0..=1.0);
        }
        let r = env.step(&actions, &curriculum).unwrap();
        for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
            let step = r.arm(side);
            assert_eq!(step.held, env.held(side));
            let still = *env.joints(side) == before[i];
            if step.held {
                held += 1;
                assert!(still && step.active && step.events.any());
            } else if still && step.active {
                still_not_held += 1;
            }
        }
    }
    assert!(held > 200, "{held} held arm-cycles");
    assert_eq!(still_not_held, 0);
}

#[test]
fn a_non_finite_action_in_one_environment_steps_none_of_them() {
    use dual_arm_env::env::EnvError;
    let robot = robot();
    let mut venv = VecEnv::new(Arc::clone(&robot), &EnvConfig::default(), 3).unwrap();
    let before: Vec<[f64; 7]> = venv
        .envs()
        .iter()
        .map(|e| *e.joints(ArmSide::Right))
        .collect();
    let mut actions = vec![[[0.5f32; 8]; 2]; venv.len()];
    actions[1][0][3] = f32::NAN;
    let err = venv.step(&actions).unwrap_err();
    assert!(
        matches!(
            err,
            EnvError::NonFiniteActionInEnv {
                env: 1,
                side: ArmSide::Right,
                ..
            }
        ),
        "{err}"
    );
    let after: Vec<[f64; 7]> = venv
        .envs()
        .iter()
        .map(|e| *e.joints(ArmSide::Right))
        .collect();
    assert_eq!(before, after, "no environment stepped");
    actions[1][0][3] = 0.5;
    venv.step(&actions).unwrap();
}

#[test]
fn a_collision_prone_share_draws_that_share_of_random_rounds_from_the_zone() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/default.toml");
    let (file, robot) = dual_arm_env::config_file::ConfigFile::load(&path).unwrap();
    let (shipped, robot) = (file.env, Arc::new(robot));
    let in_zone = |env: &DualArmEnv, w: f64| {
        [ArmSide::Right, ArmSide::Left].iter().all(|&side| {
            let arm = robot.arm(side);
            let start = arm.fk(env.joints(side)).tool.translation.vector.y;
            let target = env.target_tool(side).translation.vector.y;
            start.abs() <= w && target.abs() <= w
        })
    };
    let rounds = |config: &EnvConfig, n: usize| {
        let mut env = DualArmEnv::new(Arc::clone(&robot), config, 5, 1.0).unwrap();
        (0..n)
            .map(|_| {
                env.reset(1.0).unwrap();
                in_zone(&env, 0.20)
            })
            .collect::<Vec<bool>>()
    };
    // Share 0: the random rounds that fall in the zone by chance.
    let none = EnvConfig {
        collision_prone_share: 0.0,
        ..shipped.clone()
    };
    let base = rounds(&none, 200);
    let base_in_zone = base.iter().filter(|&&r| r).count();
    // Share 1: every round's start and target tools are in |y| ≤ 0.20 m.
    let all = EnvConfig {
        collision_prone_share: 1.0,
        ..shipped.clone()
    };
    assert!(rounds(&all, 100).iter().all(|&r| r));
    // Share 0.5: half the rounds from the zone plus the random ones that fall in it.
    let half = EnvConfig {
        collision_prone_share: 0.5,
        ..shipped.clone()
    };
    let got = rounds(&half, 400).iter().filter(|&&r| r).count();
    let p0 = base_in_zone as f64 / 200.0;
    let expected = 400.0 * (0.5 + 0.5 * p0);
    assert!(
        (got as f64 - expected).abs() <= 50.0,
        "{got} of 400 in the zone, expected ≈ {expected} (random rounds: {p0})"
    );
    // The share is of all rounds: with the others it may not exceed 1.
    let mut over = half.clone();
    over.moving_target.share = 0.3;
    over.pick_place.share = 0.3;
    let err = over.validate().unwrap_err().to_string();
    assert!(err.contains("collision_prone_share"), "{err}");
}
