//! The planners' contracts: evaluation task lists are seeded and respect their scenarios;
//! joint-linear never trips the joint-limit, reach or singularity checks; workspace-linear is
//! caught crossing the other arm; RRT-Connect paths stay collision-free when replayed.

use std::f64::consts::{PI, TAU};
use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::config::{CurriculumConfig, EnvConfig, Scenario};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::planners::{
    ArmAnglePath, Command, EpisodeOptions, JointLinear, Planner, RrtConfig, RrtConnect,
    WorkspaceLinear, plan_rrt_connect, run_episode, sample_tasks,
};
use dual_arm_env::sampler::TaskSampler;
use dual_arm_env::task::{ArmTask, Task, fixed_tool_rotation, pair_in_collision};
use dual_arm_env::{ArmModel, ArmSide, DualArmRobot};
use nalgebra::{Isometry3, Point3, Translation3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn robot() -> Arc<DualArmRobot> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml");
    Arc::new(DualArmRobot::load(&path).expect("default robot loads"))
}

fn sampler(scenario: Scenario) -> TaskSampler {
    TaskSampler::new(&robot(), &EnvConfig::default(), scenario).expect("the default cell fits")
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
                    Scenario::Random | Scenario::MovingTarget | Scenario::PickPlace => {}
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
            &mut JointLinear,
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
    assert_eq!(JointLinear.name(), "joint-linear");
    assert_eq!(WorkspaceLinear::default().name(), "workspace-linear");
    assert_eq!(RrtConnect::default().name(), "rrt-connect");
}

/// workspace-linear's arm angle: interpolated, an arm that reaches its target without a hold
/// arrives at the target joints' φ; held, it keeps its start φ to the end.
///
/// The tolerances are tightened to 1 µm / 1e-9 so that an arm ends only on the line's last
/// cycle, where the interpolation has φ's last step left: the 0.01 m / 0.2 of the evaluation
/// end a line up to tens of cycles early, with φ as far from its target as those cycles' steps.
#[test]
fn workspace_linear_interpolates_or_holds_the_arm_angle() {
    let robot = robot();
    // 600 tasks: about 70 arms reach without an event each way (most rounds have one).
    let tasks = sample_tasks(&robot, &sampler(Scenario::Random), 0.3, 600, 5).unwrap();
    let mut env = env(&robot);
    let line_end = Curriculum::final_values(CurriculumConfig {
        pos_tolerance_final_m: 1e-6,
        quat_tolerance_final: 1e-9,
        ..EnvConfig::default().curriculum
    });
    let (mut arrived, mut interpolated, mut held) = (0, 0, 0);
    let mut misses = Vec::new();
    for (i, task) in tasks.iter().enumerate() {
        for arm_angle in [ArmAnglePath::Interpolated, ArmAnglePath::Held] {
            let mut planner = WorkspaceLinear { arm_angle };
            env.start_round(*task);
            let start_phi = ArmSide::BOTH.map(|s| env.arm_angle_rad(s));
            let mut free = [true; 2];
            loop {
                let Command::Actions(actions) = planner.command(&env) else {
                    unreachable!("workspace-linear commands tool actions")
                };
                let r = env.step(&actions, &line_end).unwrap();
                for (k, side) in ArmSide::BOTH.into_iter().enumerate() {
                    free[k] &= !r.arm(side).events.any();
                    if !r.arm(side).terminated || !free[k] {
                        continue;
                    }
                    let phi = env.arm_angle_rad(side);
                    if arm_angle == ArmAnglePath::Held {
                        assert!((phi - start_phi[k]).abs() < 1e-9, "task {i}: φ moved");
                        held += 1;
                    } else {
                        let target = robot.arm(side).arm_angle(env.target_joints(side));
                        let left = (target - phi + PI).rem_euclid(TAU) - PI;
                        interpolated += 1;
                        arrived += usize::from(left.abs() < 1e-6);
                        if left.abs() >= 1e-6 {
                            misses.push((i, k, left, env.cycle_in_round()));
                        }
                    }
                }
                if r.round_ended {
                    break;
                }
            }
        }
    }
    println!(
        "reached without an event: held {held}, interpolated {interpolated}; misses {misses:?}"
    );
    assert!(held > 40, "{held} held arms reached without an event");
    assert!(
        interpolated > 40 && arrived == interpolated,
        "{arrived} of {interpolated}"
    );
}
