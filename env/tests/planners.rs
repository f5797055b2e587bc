//! The planners' contracts: evaluation task lists are seeded and respect their scenarios;
//! joint-linear never trips the joint-limit, reach or singularity checks; workspace-linear is
//! caught crossing the other arm; RRT-Connect paths stay collision-free when replayed.

use std::f64::consts::{PI, TAU};
use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::config::{ActionBase, EnvConfig, FallbackStep, Scenario};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::planners::{
    ArmAnglePath, Command, EpisodeOptions, JointLinear, JointLinearTool, Planner, RrtConfig,
    RrtConnect, SPEED_MARGIN, WorkspaceLinear, base_action, base_joint_step, guide_goal,
    joint_linear_action, plan_rrt_connect, run_episode, sample_tasks, sync_step,
};
use dual_arm_env::task::{ArmTask, Task, TaskSampler, fixed_tool_rotation, pair_in_collision};
use dual_arm_env::{ArmModel, ArmSide, DualArmRobot};
use nalgebra::{Isometry3, Point3, Translation3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn robot() -> Arc<DualArmRobot> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml");
    Arc::new(DualArmRobot::load(&path).expect("default robot loads"))
}

fn sampler(scenario: Scenario) -> TaskSampler {
    let c = EnvConfig::default();
    TaskSampler {
        scenario,
        limits_m: c.collision_limits.as_array(),
        collision_prone_half_width_m: c.collision_prone_half_width_m,
    }
}

fn env(robot: &Arc<DualArmRobot>) -> DualArmEnv {
    DualArmEnv::new(Arc::clone(robot), &EnvConfig::default(), 0, 1.0).expect("env")
}

fn curriculum() -> Curriculum {
    Curriculum::final_values(EnvConfig::default().curriculum)
}

const SCENARIOS: [Scenario; 3] = [
    Scenario::Random,
    Scenario::FixedOrientation,
    Scenario::CollisionProne,
];

#[test]
fn same_seed_gives_the_same_tasks_whatever_the_thread_count() {
    let robot = robot();
    for scenario in SCENARIOS {
        let s = sampler(scenario);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let a = one
            .install(|| sample_tasks(&robot, &s, 1.0, 40, 7))
            .unwrap();
        let b = sample_tasks(&robot, &s, 1.0, 40, 7).unwrap();
        assert_eq!(a, b, "{scenario:?}");
        let c = sample_tasks(&robot, &s, 1.0, 40, 8).unwrap();
        assert_ne!(a, c, "{scenario:?}: another seed, other tasks");
        // A longer list starts with the shorter one.
        let d = sample_tasks(&robot, &s, 1.0, 10, 7).unwrap();
        assert_eq!(&a[..10], &d[..]);
    }
}

#[test]
fn tasks_respect_their_scenario() {
    let robot = robot();
    let limits = EnvConfig::default().collision_limits.as_array();
    let fixed = fixed_tool_rotation();
    for scenario in SCENARIOS {
        let tasks = sample_tasks(&robot, &sampler(scenario), 1.0, 100, 3).unwrap();
        for t in &tasks {
            let joints = |a: &ArmTask| [a.start_joints, a.target_joints];
            let [sr, tr] = joints(&t.right);
            let [sl, tl] = joints(&t.left);
            for (arm, q) in [
                (&robot.right, sr),
                (&robot.right, tr),
                (&robot.left, sl),
                (&robot.left, tl),
            ] {
                assert!(arm.within_limits(&q));
            }
            let fk = |arm: &ArmModel, q| arm.fk(&q);
            assert!(!pair_in_collision(
                &robot,
                &limits,
                &fk(&robot.right, sr),
                &fk(&robot.left, sl)
            ));
            assert!(!pair_in_collision(
                &robot,
                &limits,
                &fk(&robot.right, tr),
                &fk(&robot.left, tl)
            ));
            for (arm, a) in [(&robot.right, &t.right), (&robot.left, &t.left)] {
                let start = arm.fk(&a.start_joints).tool;
                let target = arm.fk(&a.target_joints).tool;
                assert!(
                    (target.translation.vector - a.target_tool.translation.vector).norm() < 1e-12
                );
                match scenario {
                    Scenario::Random => {}
                    Scenario::CollisionProne => {
                        assert!(start.translation.vector.y.abs() <= 0.20);
                        assert!(target.translation.vector.y.abs() <= 0.20);
                    }
                    Scenario::FixedOrientation => {
                        assert!(start.rotation.angle_to(&fixed) < 1e-9);
                        assert!(target.rotation.angle_to(&fixed) < 1e-9);
                    }
                }
            }
        }
    }
}

#[test]
fn joint_linear_never_trips_joint_limit_reach_or_singularity() {
    let robot = robot();
    let tasks = sample_tasks(&robot, &sampler(Scenario::Random), 1.0, 200, 11).unwrap();
    let mut env = env(&robot);
    let step = EnvConfig::default().max_joint_step_rad();
    let mut free = 0;
    for (i, task) in tasks.iter().enumerate() {
        let r = run_episode(
            &mut env,
            task,
            i,
            &mut JointLinear::default(),
            &curriculum(),
            EpisodeOptions::default(),
        )
        .unwrap();
        assert!(
            !r.events.joint_limit && !r.events.singularity && !r.events.reach,
            "task {i}: {:?}",
            r.events
        );
        if !r.events.self_collision {
            free += 1;
            // Unhindered, each arm arrives in ⌈max|Δθ| / (0.99·step)⌉ cycles at the latest.
            let cycles = |a: &ArmTask| {
                let d = (0..7)
                    .map(|k| (a.target_joints[k] - a.start_joints[k]).abs())
                    .fold(0.0, f64::max);
                (d / (0.99 * step)).ceil().max(1.0) as usize
            };
            let bound = cycles(&task.right).max(cycles(&task.left));
            assert!(r.success, "task {i} without events must succeed");
            assert!(r.cycles <= bound, "task {i}: {} cycles > {bound}", r.cycles);
        }
    }
    assert!(
        free > 100,
        "most random tasks are collision-free on the joint line ({free}/200)"
    );
}

/// An in-limit IK solution for `tool` with the elbow furthest from the body (|y| largest).
fn ik_outward(arm: &ArmModel, tool: &Isometry3<f64>) -> [f64; 7] {
    let middle = arm.limits().middle_rad();
    (0..72)
        .filter_map(|i| {
            let phi = -std::f64::consts::PI + i as f64 * std::f64::consts::PI / 36.0;
            let q = arm.ik(tool, phi, &middle).ok()?;
            arm.within_limits(&q).then(|| (q, arm.fk(&q).elbow.y.abs()))
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .expect("reachable")
        .0
}

fn tool_at(position: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(Point3::from(position).coords),
        fixed_tool_rotation(),
    )
}

#[test]
fn workspace_linear_crossing_the_other_arm_is_a_self_collision() {
    let robot = robot();
    let limits = EnvConfig::default().collision_limits.as_array();
    // The left tool points forward across the middle at z = 1.0; the right tool moves straight up
    // through it, 7 cm beside it, from z = 0.8 to z = 1.2 (end links 0.07 m apart < 0.10 m).
    let left = ik_outward(&robot.left, &tool_at([0.45, 0.03, 1.0]));
    let start_r = ik_outward(&robot.right, &tool_at([0.45, -0.04, 0.80]));
    let phi = robot.right.arm_angle(&start_r);
    let target_r = robot
        .right
        .ik(&tool_at([0.45, -0.04, 1.20]), phi, &start_r)
        .unwrap();
    let middle_r = robot
        .right
        .ik(&tool_at([0.45, -0.04, 1.00]), phi, &start_r)
        .unwrap();
    let fk_l = robot.left.fk(&left);
    let collides = |q: &[f64; 7]| pair_in_collision(&robot, &limits, &robot.right.fk(q), &fk_l);
    assert!(robot.right.within_limits(&target_r) && robot.right.within_limits(&middle_r));
    assert!(
        !collides(&start_r) && !collides(&target_r),
        "the task itself is valid"
    );
    assert!(
        collides(&middle_r),
        "the straight path crosses the left arm"
    );
    let task = Task {
        right: ArmTask {
            start_joints: start_r,
            target_joints: target_r,
            target_tool: robot.right.fk(&target_r).tool,
        },
        left: ArmTask {
            start_joints: left,
            target_joints: left,
            target_tool: fk_l.tool,
        },
    };
    let mut env = env(&robot);
    let r = run_episode(
        &mut env,
        &task,
        0,
        &mut WorkspaceLinear::default(),
        &curriculum(),
        EpisodeOptions::default(),
    )
    .unwrap();
    assert!(r.events.self_collision, "{r:?}");
    assert!(!r.success, "held below the left arm until the timeout");
    assert_eq!(
        r.reached_cycle[1],
        Some(1),
        "the left arm starts at its target"
    );
    // The right tool climbed straight up to the collision: its path is vertical at (0.45, −0.04).
    let tool = env
        .arm_fk(dual_arm_env::ArmSide::Right)
        .tool
        .translation
        .vector;
    assert!(
        (tool.x - 0.45).abs() < 1e-6
            && (tool.y + 0.04).abs() < 1e-6
            && tool.z > 0.8
            && tool.z < 1.0,
        "{tool:?}"
    );
}

#[test]
fn rrt_connect_paths_are_collision_free_when_replayed() {
    let robot = robot();
    let limits = EnvConfig::default().collision_limits.as_array();
    let tasks = sample_tasks(&robot, &sampler(Scenario::CollisionProne), 1.0, 40, 5).unwrap();
    let config = RrtConfig::default();
    let mut env = env(&robot);
    let mut checked = 0;
    for (i, task) in tasks.iter().enumerate() {
        let start: [f64; 14] = std::array::from_fn(|k| {
            if k < 7 {
                task.right.start_joints[k]
            } else {
                task.left.start_joints[k - 7]
            }
        });
        let goal: [f64; 14] = std::array::from_fn(|k| {
            if k < 7 {
                task.right.target_joints[k]
            } else {
                task.left.target_joints[k - 7]
            }
        });
        let free = |q: &[f64; 14]| {
            let r: [f64; 7] = std::array::from_fn(|k| q[k]);
            let l: [f64; 7] = std::array::from_fn(|k| q[k + 7]);
            robot.right.within_limits(&r)
                && robot.left.within_limits(&l)
                && !pair_in_collision(&robot, &limits, &robot.right.fk(&r), &robot.left.fk(&l))
        };
        let dense = |a: &[f64; 14], b: &[f64; 14]| {
            let n = (a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
                / 1e-3)
                .ceil() as usize;
            (0..=n).all(|s| {
                let t = s as f64 / n.max(1) as f64;
                free(&std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t))
            })
        };
        // Only tasks whose straight joint line collides show the planner at work.
        if dense(&start, &goal) {
            continue;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(i as u64);
        let Some(path) = plan_rrt_connect(&robot, &limits, &start, &goal, &config, &mut rng) else {
            continue;
        };
        assert_eq!(path.waypoints.first(), Some(&start));
        assert_eq!(path.waypoints.last(), Some(&goal));
        for w in path.waypoints.windows(2) {
            assert!(dense(&w[0], &w[1]), "task {i}: edge not free at 1 mrad");
        }
        let mut planner = RrtConnect::new(config);
        let r = run_episode(
            &mut env,
            task,
            i,
            &mut planner,
            &curriculum(),
            EpisodeOptions {
                record_trajectory: true,
            },
        )
        .unwrap();
        assert!(planner.path().is_some());
        assert!(!r.events.any(), "task {i}: replay raised {:?}", r.events);
        assert!(r.success, "task {i}");
        for q in r.trajectory.as_ref().unwrap() {
            assert!(free(&std::array::from_fn(|k| if k < 7 {
                q[0][k]
            } else {
                q[1][k - 7]
            })));
        }
        checked += 1;
        if checked == 3 {
            break;
        }
    }
    assert_eq!(
        checked, 3,
        "three collision-prone tasks needing a detour were planned"
    );
}

#[test]
fn planners_are_named_as_on_the_command_line() {
    assert_eq!(JointLinear::default().name(), "joint-linear");
    assert_eq!(WorkspaceLinear::default().name(), "workspace-linear");
    assert_eq!(RrtConnect::default().name(), "rrt-connect");
}

#[test]
fn guide_action_replays_the_joint_linear_step_through_the_ik() {
    let robot = robot();
    let tasks = sample_tasks(&robot, &sampler(Scenario::Random), 0.5, 200, 12).unwrap();
    let mut env = env(&robot);
    let step = SPEED_MARGIN * EnvConfig::default().max_joint_step_rad();
    let (mut exact, mut shrunk) = (0, 0);
    // Every cycle of 40 rounds: far from the goal the step is shrunk, near it exact.
    for task in &tasks[..40] {
        env.start_round(*task);
        while !env.round_over() {
            let actions = [ArmSide::Right, ArmSide::Left].map(|s| joint_linear_action(&env, s));
            let before = [ArmSide::Right, ArmSide::Left].map(|s| *env.joints(s));
            let r = env.step(&actions, &curriculum()).unwrap();
            for (i, (side, a)) in [ArmSide::Right, ArmSide::Left]
                .into_iter()
                .zip(&actions)
                .enumerate()
            {
                assert!(a.iter().all(|v| v.is_finite() && v.abs() <= 1.0), "{a:?}");
                if r.arm(side).events.any() || !r.arm(side).active {
                    continue;
                }
                let goal = guide_goal(&env, side);
                let line = sync_step(&before[i], goal, step);
                if goal[5].abs() < 1e-2 || before[i][5].abs() < 1e-2 || line[5].abs() < 1e-2 {
                    // Wrist-singular (θ6 ≈ 0): θ5 and θ7 trade off, the IK may split them otherwise.
                    continue;
                }
                let after = env.joints(side);
                let largest = a.iter().fold(0.0f32, |m, v| m.max(v.abs()));
                if largest < 0.999 {
                    // Unshrunk: the IK lands on the joint-linear step (f32 actions: ~1e-6 rad).
                    exact += 1;
                    for k in 0..7 {
                        assert!((after[k] - line[k]).abs() < 1e-4, "{after:?} vs {line:?}");
                    }
                } else {
                    // Shrunk: about a fraction of the step, along the joint line only to first order
                    // (the tool, quaternion and arm angle are interpolated, not the joints); that
                    // it still gets there is the next test.
                    shrunk += 1;
                    let full: f64 = (0..7)
                        .map(|k| (line[k] - before[i][k]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    let moved: f64 = (0..7)
                        .map(|k| (after[k] - before[i][k]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    assert!(moved < 1.1 * full, "moved {moved} of {full}");
                }
            }
        }
    }
    assert!(
        exact > 100 && shrunk > 100,
        "exact {exact}, shrunk {shrunk}"
    );
}

#[test]
fn guide_reaches_most_training_targets_at_the_starting_tolerances() {
    let robot = robot();
    let tasks = sample_tasks(&robot, &sampler(Scenario::Random), 0.5, 100, 13).unwrap();
    let mut env = env(&robot);
    let start = Curriculum::new(EnvConfig::default().curriculum);
    let mut reached = 0;
    let mut success = 0;
    for (i, task) in tasks.iter().enumerate() {
        let r = run_episode(
            &mut env,
            task,
            i,
            &mut JointLinearTool,
            &start,
            EpisodeOptions::default(),
        )
        .unwrap();
        reached += r.reached_cycle.iter().filter(|c| c.is_some()).count();
        success += usize::from(r.success);
    }
    eprintln!("guide at S = 0.5, starting tolerances: {success}/100 rounds, {reached}/200 arms");
    assert!(success >= 50, "{success}/100 rounds, {reached}/200 arms");
}

#[test]
fn joint_linear_action_base_adds_the_guide_step_to_the_policy_action() {
    let robot = robot();
    let residual = EnvConfig {
        action_base: ActionBase::JointLinear,
        ..EnvConfig::default()
    };
    let mut with_base = DualArmEnv::new(Arc::clone(&robot), &residual, 0, 0.5).unwrap();
    let mut plain = env(&robot);
    let tasks = sample_tasks(&robot, &sampler(Scenario::Random), 0.5, 40, 14).unwrap();
    let start = Curriculum::new(EnvConfig::default().curriculum);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut success = 0;
    for task in &tasks {
        with_base.start_round(*task);
        plain.start_round(*task);
        // A residual a on the base b moves the arms as the plain env's action clip(a + b) does
        // (first cycle; the sums round differently in f32 and f64, so not bit for bit).
        let policy: [[f32; 8]; 2] =
            std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-0.05..=0.05)));
        let summed: [[f32; 8]; 2] = std::array::from_fn(|i| {
            let b = base_action(&plain, [ArmSide::Right, ArmSide::Left][i]);
            std::array::from_fn(|k| (policy[i][k] + b[k]).clamp(-1.0, 1.0))
        });
        with_base.step(&policy, &start).unwrap();
        plain.step(&summed, &start).unwrap();
        for side in [ArmSide::Right, ArmSide::Left] {
            let (a, b) = (with_base.joints(side), plain.joints(side));
            assert!((0..7).all(|k| (a[k] - b[k]).abs() < 1e-5), "{a:?} vs {b:?}");
        }
        // Then zero residuals: the base alone drives the round.
        while !with_base.round_over() {
            let r = with_base.step(&[[0.0; 8]; 2], &start).unwrap();
            success += usize::from(r.round_succeeded);
        }
    }
    // The base alone reaches most training targets at the starting tolerances.
    assert!(success >= 28, "{success}/40");
}

/// With `residual_scale_near` the residual's scale grows linearly from `residual_scale` to it as
/// the arm's smallest clearance to the other arm (from the step's arm–arm collision indices,
/// c = limit − distance + 1)
/// falls from `residual_near_m` to 0: each step equals a fixed-scale-1 twin's step with the
/// action pre-scaled by that value.
#[test]
fn residual_scale_grows_near_a_collision_as_the_clearance_falls() {
    let robot = robot();
    let (far, near, near_m) = (0.1, 1.0, 0.1);
    let gated_config = EnvConfig {
        action_base: ActionBase::JointLinear,
        residual_scale: far,
        residual_scale_near: Some(near),
        residual_near_m: near_m,
        ..EnvConfig::default()
    };
    let unit_config = EnvConfig {
        action_base: ActionBase::JointLinear,
        residual_scale: 1.0,
        ..EnvConfig::default()
    };
    let mut gated = DualArmEnv::new(Arc::clone(&robot), &gated_config, 0, 1.0).unwrap();
    let mut unit = DualArmEnv::new(Arc::clone(&robot), &unit_config, 0, 1.0).unwrap();
    let tasks = sample_tasks(&robot, &sampler(Scenario::CollisionProne), 1.0, 30, 8).unwrap();
    let c = curriculum();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (mut compared, mut partial, mut close) = (0, 0, 0);
    for task in &tasks {
        gated.start_round(*task);
        let mut indices: Option<[[f64; 15]; 2]> = None;
        for _ in 0..400 {
            if gated.round_over() {
                break;
            }
            let policy: [[f32; 8]; 2] =
                std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..=1.0)));
            let Some(c_idx) = indices else {
                let r = gated.step(&policy, &c).unwrap();
                indices = Some([r.right.collision_indices, r.left.collision_indices]);
                continue;
            };
            let scale = c_idx.map(|ci| {
                // Arm–arm slots: the other arm's upper arm, forearm and end link in each row.
                let arm_arm = (0..15).filter(|k| k % 5 >= 2).map(|k| ci[k]);
                let clearance = 1.0 - arm_arm.fold(f64::NEG_INFINITY, f64::max);
                far + (near - far) * (1.0 - clearance / near_m).clamp(0.0, 1.0)
            });
            for (i, side) in [ArmSide::Right, ArmSide::Left].into_iter().enumerate() {
                assert!((gated.residual_scale(side) - scale[i]).abs() < 1e-12);
                // The safety layer keeps the clearance > 0, so the scale stays just below `near`.
                partial += usize::from(scale[i] > far);
                close += usize::from(scale[i] > 0.9);
            }
            unit.restore(&gated.snapshot());
            let prescaled: [[f32; 8]; 2] =
                std::array::from_fn(|i| policy[i].map(|a| (f64::from(a) * scale[i]) as f32));
            let r = gated.step(&policy, &c).unwrap();
            let u = unit.step(&prescaled, &c).unwrap();
            for side in [ArmSide::Right, ArmSide::Left] {
                let (a, b) = (gated.joints(side), unit.joints(side));
                assert!((0..7).all(|k| (a[k] - b[k]).abs() < 1e-5), "{a:?} vs {b:?}");
                assert_eq!(r.arm(side).events, u.arm(side).events);
            }
            compared += 1;
            indices = Some([r.right.collision_indices, r.left.collision_indices]);
        }
    }
    eprintln!(
        "{compared} cycles; arm-cycles with the scale above far: {partial}, above 0.9: {close}"
    );
    assert!(compared >= 2000 && partial >= 100 && close >= 20);
}

/// `residual_scale_blocked` applies exactly while the other arm has reached and the arm's joint
/// line from where it is to `guide_goal` runs into it (or the body). The line check is compared
/// with an independent one: `pair_in_collision` at 400 points along the same line.
#[test]
fn residual_scale_is_the_blocked_one_while_the_line_runs_into_the_parked_arm() {
    let robot = robot();
    let config = EnvConfig {
        action_base: ActionBase::JointLinear,
        residual_scale: 0.1,
        residual_scale_blocked: Some(1.0),
        ..EnvConfig::default()
    };
    let limits = config.collision_limits.as_array();
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 0, 1.0).unwrap();
    let tasks = sample_tasks(&robot, &sampler(Scenario::Random), 1.0, 60, 0).unwrap();
    let c = curriculum();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let sides = [ArmSide::Right, ArmSide::Left];
    let (mut parked, mut blocked, mut disagree) = (0, 0, 0);
    for task in &tasks {
        env.start_round(*task);
        for cycle in 0..1000 {
            if env.round_over() {
                break;
            }
            for (i, side) in sides.into_iter().enumerate() {
                let other = sides[1 - i];
                let scale = env.residual_scale(side);
                if env.reached(side) || !env.reached(other) {
                    assert_eq!(scale, 0.1, "{side:?}: the other arm has not reached");
                    continue;
                }
                // Every 10th cycle: the independent check is slow.
                if cycle % 10 != 0 {
                    continue;
                }
                parked += 1;
                let (from, goal) = (*env.joints(side), *guide_goal(&env, side));
                let fine = (1..=400).any(|s| {
                    let t = f64::from(s) / 400.0;
                    let q: [f64; 7] = std::array::from_fn(|k| from[k] + (goal[k] - from[k]) * t);
                    let (r, l) = match side {
                        ArmSide::Right => (q, *env.joints(other)),
                        ArmSide::Left => (*env.joints(other), q),
                    };
                    pair_in_collision(&robot, &limits, &robot.right.fk(&r), &robot.left.fk(&l))
                });
                assert_eq!(scale, if env.line_blocked(side) { 1.0 } else { 0.1 });
                blocked += usize::from(env.line_blocked(side));
                disagree += usize::from(env.line_blocked(side) != fine);
            }
            let policy: [[f32; 8]; 2] =
                std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..=1.0)));
            env.step(&policy, &c).unwrap();
        }
    }
    eprintln!(
        "{parked} parked-other checks, {blocked} blocked, {disagree} disagree with 400 points"
    );
    assert!(parked >= 200 && blocked >= 50, "{parked} {blocked}");
    // Coarser points may step over a grazing contact, and nothing else.
    assert!(disagree * 50 <= parked, "{disagree} of {parked}");
}

#[test]
fn base_fallback_replaces_held_residual_steps_by_the_base_step_and_never_breaks_a_limit() {
    fallback_replaces_held_steps(FallbackStep::Tool);
}

/// With the base's joint step as the fallback an arm is never held by a joint limit or the
/// reach: only self-collision holds it.
#[test]
fn joint_step_fallback_is_the_joint_linear_step_and_only_collisions_hold_it() {
    fallback_replaces_held_steps(FallbackStep::Joint);
}

fn fallback_replaces_held_steps(step: FallbackStep) {
    let robot = robot();
    let residual = |base_fallback| EnvConfig {
        action_base: ActionBase::JointLinear,
        base_fallback,
        fallback_step: if base_fallback {
            step
        } else {
            FallbackStep::default()
        },
        ..EnvConfig::default()
    };
    let mut fb = DualArmEnv::new(Arc::clone(&robot), &residual(true), 0, 1.0).unwrap();
    // Twins restored to fb's state every cycle: the same residuals without the fallback, and
    // the base alone (zero residuals).
    let mut held = DualArmEnv::new(Arc::clone(&robot), &residual(false), 0, 1.0).unwrap();
    let mut base = DualArmEnv::new(Arc::clone(&robot), &residual(false), 0, 1.0).unwrap();
    let tasks = sample_tasks(&robot, &sampler(Scenario::Random), 1.0, 40, 21).unwrap();
    let c = Curriculum::final_values(EnvConfig::default().curriculum);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut fell_back_limit, mut fell_back_collision, mut free) = (0, 0, 0);
    let mut held_by_collision = 0;
    for task in &tasks {
        fb.start_round(*task);
        for _ in 0..300 {
            if fb.round_over() {
                break;
            }
            let snapshot = fb.snapshot();
            held.restore(&snapshot);
            base.restore(&snapshot);
            // Full-size residuals push joints into limits and arms into each other.
            let policy: [[f32; 8]; 2] =
                std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..=1.0)));
            let h = held.step(&policy, &c).unwrap();
            let b = base.step(&[[0.0; 8]; 2], &c).unwrap();
            let before = [*fb.joints(ArmSide::Right), *fb.joints(ArmSide::Left)];
            let joint_step = [ArmSide::Right, ArmSide::Left].map(|s| base_joint_step(&fb, s));
            let f = fb.step(&policy, &c).unwrap();
            for (i, side) in [ArmSide::Right, ArmSide::Left].into_iter().enumerate() {
                let (fs, hs, bs) = match side {
                    ArmSide::Right => (&f.right, &h.right, &b.right),
                    ArmSide::Left => (&f.left, &h.left, &b.left),
                };
                let q = *fb.joints(side);
                assert!(robot.arm(side).within_limits(&q), "{q:?}");
                // The fallback never moves an arm into a collision.
                assert!(
                    !fs.collision_indices.iter().any(|&ci| ci > 1.0) || q == before[i],
                    "{:?}",
                    fs.collision_indices
                );
                let held_there = *held.joints(side) == before[i];
                let holds = hs.events.reach || hs.events.joint_limit || hs.events.self_collision;
                if step == FallbackStep::Joint && held_there && holds && q == before[i] {
                    assert!(
                        fs.events.self_collision,
                        "{side:?} held without a collision"
                    );
                    held_by_collision += 1;
                }
                // Held in the twin only because the other arm was: that arm fell back here and
                // this one made its own step.
                let own = fs.events.reach || fs.events.joint_limit || fs.events.self_collision;
                if !(held_there && holds && own) || q == before[i] {
                    // Nothing to fall back from, or no step to fall back to: as without it.
                    free += usize::from(!holds);
                    if !holds && !f.left.events.self_collision && !f.right.events.self_collision {
                        assert_eq!(q, *held.joints(side));
                    }
                    continue;
                }
                // Held without the fallback, moving with it: the base's own step, penalised.
                assert_eq!(fs.reward, -8.0);
                assert!(fs.events.any());
                match step {
                    FallbackStep::Tool if !bs.events.self_collision => {
                        assert_eq!(q, *base.joints(side), "{side:?}")
                    }
                    FallbackStep::Tool => {}
                    FallbackStep::Joint => assert_eq!(q, joint_step[i], "{side:?}"),
                }
                if hs.events.self_collision {
                    fell_back_collision += 1;
                } else {
                    fell_back_limit += 1;
                }
            }
        }
    }
    eprintln!(
        "{step:?} fallbacks: {fell_back_limit} after reach/joint limit, {fell_back_collision} \
         after self-collision; {free} free arm-cycles; {held_by_collision} held by a collision"
    );
    assert!(fell_back_limit >= 20 && fell_back_collision >= 5 && free >= 1000);
}

/// workspace-linear's arm angle: interpolated, an arm that reaches its target without a hold
/// arrives at the target joints' φ; held, it keeps its start φ to the end.
#[test]
fn workspace_linear_interpolates_or_holds_the_arm_angle() {
    let robot = robot();
    let tasks = sample_tasks(&robot, &sampler(Scenario::Random), 0.3, 400, 5).unwrap();
    let mut env = env(&robot);
    let (mut arrived, mut checked) = (0, 0);
    for (i, task) in tasks.iter().enumerate() {
        for arm_angle in [ArmAnglePath::Interpolated, ArmAnglePath::Held] {
            let mut planner = WorkspaceLinear { arm_angle };
            env.start_round(*task);
            let start_phi = [ArmSide::Right, ArmSide::Left].map(|s| env.arm_angle_rad(s));
            let mut free = [true; 2];
            loop {
                let Command::Actions(actions) = planner.command(&env) else {
                    unreachable!("workspace-linear commands tool actions")
                };
                let r = env.step(&actions, &curriculum()).unwrap();
                for (k, side) in [ArmSide::Right, ArmSide::Left].into_iter().enumerate() {
                    free[k] &= !r.arm(side).events.any();
                    if !r.arm(side).terminated || !free[k] {
                        continue;
                    }
                    let phi = env.arm_angle_rad(side);
                    if arm_angle == ArmAnglePath::Held {
                        assert!((phi - start_phi[k]).abs() < 1e-9, "task {i}: φ moved");
                    } else {
                        let target = robot.arm(side).arm_angle(env.target_joints(side));
                        let left = (target - phi + PI).rem_euclid(TAU) - PI;
                        checked += 1;
                        arrived += usize::from(left.abs() < 0.05);
                    }
                }
                if r.round_ended {
                    break;
                }
            }
        }
    }
    assert!(
        checked > 40 && arrived * 10 >= checked * 9,
        "{arrived} of {checked}"
    );
}
