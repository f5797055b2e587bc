//! The moving-target scenario's contracts, on the shipped default config: the targets start on
//! the tools, never move faster than `env.moving_target` allows, really move, stop after their
//! time and stop where they are free; no arm reaches a moving target; the round's limit is the
//! moving plus the settling time; a planner that steps onto the target every cycle lags it by at
//! most one cycle's move (v·dt); RRT-Connect replans as the targets move.

use std::path::Path;
use std::sync::Arc;

use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::config_file::ConfigFile;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::planners::{
    EpisodeOptions, JointLinear, RrtConfig, RrtReplan, run_episode, sample_tasks,
};
use dual_arm_env::sampler::TaskSampler;
use dual_arm_env::task::{Task, pair_in_collision};
use dual_arm_env::{ArmSide, DualArmRobot};

fn shipped() -> (EnvConfig, Arc<DualArmRobot>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/default.toml");
    let (file, robot) = ConfigFile::load(&path).expect("default.toml loads");
    let env = EnvConfig {
        scenario: Scenario::MovingTarget,
        ..file.env
    };
    (env, Arc::new(robot))
}

fn tasks(env: &EnvConfig, robot: &DualArmRobot, n: usize) -> (TaskSampler, Vec<Task>) {
    let sampler = TaskSampler::new(robot, env, Scenario::MovingTarget).unwrap();
    let tasks = sample_tasks(robot, &sampler, 1.0, n, 3).expect("moving-target tasks");
    (sampler, tasks)
}

#[test]
fn targets_start_on_the_tools_move_within_their_limits_and_stop_where_they_are_free() {
    let (env, robot) = shipped();
    let (sampler, tasks) = tasks(&env, &robot, 40);
    let m = env.moving_target;
    let (max_move, max_turn) = (m.speed_m_s * env.cycle_s, m.rate_rad_s * env.cycle_s);
    let n = m.moving_cycles(env.cycle_s);
    assert_eq!(n, 375, "3 s of 8 ms cycles");
    let mut moved_m = 0.0;
    for task in &tasks {
        let path = sampler.target_path(&robot, task).unwrap();
        assert_eq!(path, sampler.target_path(&robot, task).unwrap());
        assert_eq!(path.moving_cycles(), n);
        for (i, (arm, start)) in [
            (&robot.right, &task.right.start_joints),
            (&robot.left, &task.left.start_joints),
        ]
        .into_iter()
        .enumerate()
        {
            let start_tool = arm.fk(start).tool;
            let p0 = path.at(0)[i].tool;
            assert!((p0.translation.vector - start_tool.translation.vector).norm() < 1e-12);
            assert!(p0.rotation.angle_to(&start_tool.rotation) < 1e-9);
            for k in 1..=n {
                let (a, b) = (path.at(k - 1)[i], path.at(k)[i]);
                let step = (b.tool.translation.vector - a.tool.translation.vector).norm();
                let turn = a.tool.rotation.angle_to(&b.tool.rotation);
                assert!(step <= max_move * (1.0 + 1e-9), "cycle {k}: {step} m");
                assert!(turn <= max_turn * (1.0 + 1e-9), "cycle {k}: {turn} rad");
                assert!(arm.within_limits(&b.joints));
                // The witness configuration has the target pose.
                let fk = arm.fk(&b.joints).tool;
                assert!((fk.translation.vector - b.tool.translation.vector).norm() < 1e-12);
                moved_m += step;
            }
            // Stopped: every later cycle is the last point.
            assert_eq!(path.at(n + 1)[i], path.at(n)[i]);
            assert_eq!(path.at(10 * n)[i], path.at(n)[i]);
        }
        let [r, l] = path.at(n);
        assert!(!pair_in_collision(
            &robot,
            &env.collision_limits.as_array(),
            &robot.right.fk(&r.joints),
            &robot.left.fk(&l.joints)
        ));
    }
    // Each target travels most of the way the speed allows (0.45 m in 3 s): the rotation
    // limit or the spline's end slows some, none stands still.
    let mean_m = moved_m / (2 * tasks.len()) as f64;
    assert!(
        mean_m > 0.5 * max_move * n as f64 && mean_m <= max_move * n as f64,
        "mean travel {mean_m} m"
    );
}

#[test]
fn no_arm_reaches_a_moving_target_and_a_follower_lags_it_by_one_cycle_at_most() {
    let (env_config, robot) = shipped();
    let (_, tasks) = tasks(&env_config, &robot, 12);
    let curriculum = Curriculum::final_values(env_config.curriculum);
    let m = env_config.moving_target;
    let n = m.moving_cycles(env_config.cycle_s);
    let v_dt = m.speed_m_s * env_config.cycle_s;
    let mut env = DualArmEnv::new(Arc::clone(&robot), &env_config, 0, 1.0).unwrap();
    assert_eq!(env.round_cycles(), m.round_cycles(env_config.cycle_s));
    assert_eq!(env.round_cycles(), 375 + 250);
    let mut clean = 0;
    for (i, task) in tasks.iter().enumerate() {
        let r = run_episode(
            &mut env,
            task,
            i,
            &mut JointLinear,
            &curriculum,
            EpisodeOptions::default(),
        )
        .unwrap();
        let t = r.tracking.as_ref().expect("moving targets are tracked");
        assert_eq!(t.position_m.len(), 2 * n);
        // On the target all the way (within the tolerances), yet reached only after the stop.
        for c in r.reached_cycle.into_iter().flatten() {
            assert!(c > n, "reached at cycle {c} of {n} moving");
        }
        if !r.events.any() {
            clean += 1;
            assert!(r.success);
            // JointLinear steps onto the target configuration of the cycle before; the target
            // then moves once more, by at most v·dt.
            for &e in &t.position_m {
                assert!(
                    f64::from(e) <= v_dt * (1.0 + 1e-4) + 1e-7,
                    "{e} m > {v_dt} m"
                );
            }
            assert!(t.position_m.iter().any(|&e| f64::from(e) > 0.5 * v_dt));
        }
    }
    assert!(clean >= 9, "{clean} of 12 tasks without events");
    // Static scenarios keep max_steps and track nothing.
    let mut still = DualArmEnv::new(
        Arc::clone(&robot),
        &EnvConfig {
            scenario: Scenario::Random,
            ..env_config.clone()
        },
        0,
        1.0,
    )
    .unwrap();
    assert_eq!(still.round_cycles(), env_config.max_steps);
    assert_eq!(still.moving_cycles(), None);
    let r = run_episode(
        &mut still,
        &tasks[0],
        0,
        &mut JointLinear,
        &curriculum,
        EpisodeOptions::default(),
    )
    .unwrap();
    assert!(r.tracking.is_none());
    // The targets stayed where the task put them.
    let target = still.target_tool(ArmSide::Right).translation.vector;
    assert!((target - tasks[0].right.target_tool.translation.vector).norm() < 1e-12);
}

#[test]
fn rrt_connect_replans_as_the_targets_move_and_reaches_them_after_the_stop() {
    let (env_config, robot) = shipped();
    let (_, tasks) = tasks(&env_config, &robot, 6);
    let curriculum = Curriculum::final_values(env_config.curriculum);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &env_config, 0, 1.0).unwrap();
    let mut successes = 0;
    for (i, task) in tasks.iter().enumerate() {
        let mut planner = RrtReplan::new(RrtConfig::default(), &curriculum);
        let r = run_episode(
            &mut env,
            task,
            i,
            &mut planner,
            &curriculum,
            EpisodeOptions::default(),
        )
        .unwrap();
        // A target that moves 0.45 m leaves a 1 cm tolerance many times.
        assert!(r.replanning.replans >= 5, "{:?}", r.replanning);
        assert!(r.replanning.deadline_misses <= r.replanning.replans);
        successes += usize::from(r.success);
    }
    assert!(successes >= 5, "{successes} of 6");
}

#[test]
fn a_share_of_training_rounds_moves_and_a_moving_round_resumes_exactly_from_a_snapshot() {
    let (moving, robot) = shipped();
    let mut config = EnvConfig {
        scenario: Scenario::Random,
        ..moving
    };
    config.moving_target.share = 0.5;
    let curriculum = Curriculum::final_values(config.curriculum);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 5, 1.0).unwrap();
    let mut moving_rounds = 0;
    for _ in 0..200 {
        env.reset(1.0).unwrap();
        moving_rounds += usize::from(env.moving_cycles().is_some());
    }
    // Binomial(200, 0.5): 100 ± 7; outside 70..130 is a broken share.
    assert!(
        (70..=130).contains(&moving_rounds),
        "{moving_rounds} of 200"
    );
    while env.moving_cycles().is_none() {
        env.reset(1.0).unwrap();
    }
    let actions = |k: usize| {
        let a = ((k as f32) * 0.37).sin();
        [
            [a, -a, 0.5 * a, 0.0, 0.1, -0.1, 0.0, a],
            [-a, a, 0.2, 0.1, 0.0, 0.0, -0.1, 0.0],
        ]
    };
    for k in 0..100 {
        env.step(&actions(k), &curriculum).unwrap();
    }
    // Through serde, as a checkpoint stores it.
    let text = serde_json::to_string(&env.snapshot()).unwrap();
    let mut resumed = DualArmEnv::new(Arc::clone(&robot), &config, 99, 1.0).unwrap();
    resumed.restore(&serde_json::from_str(&text).unwrap());
    assert_eq!(resumed.moving_cycles(), env.moving_cycles());
    for k in 100..400 {
        let (a, b) = (
            env.step(&actions(k), &curriculum).unwrap(),
            resumed.step(&actions(k), &curriculum).unwrap(),
        );
        for side in ArmSide::BOTH {
            let (x, y) = (a.arm(side), b.arm(side));
            assert_eq!(x.observation, y.observation, "cycle {k}");
            assert_eq!(
                (x.reward, x.terminated, x.truncated),
                (y.reward, y.terminated, y.truncated)
            );
        }
        let (ta, tb) = (
            env.target_tool(ArmSide::Left),
            resumed.target_tool(ArmSide::Left),
        );
        assert_eq!(ta, tb);
        if a.round_ended {
            break;
        }
    }
}
