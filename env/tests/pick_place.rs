//! The pick-place cell's contracts, on the shipped default config: every pose is reached tool
//! down by its witness inside the limits; the spacing meets the paper's two conditions (checked
//! by a search over both arms' arm angles, independent of the witnesses); a round runs its stages
//! in order with its dwells, ends when both arms are done, and resumes exactly; the turn-taking
//! rule makes the left arm wait until the right has lifted, and without it a planner that does
//! not avoid collides on conflicting picks.

use std::path::Path;
use std::sync::Arc;

use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::config_file::ConfigFile;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::{DualArmEnv, EnvError};
use dual_arm_env::pick_place::{PICK_NAMES, PickPlaceCell, Stage, tool_down};
use dual_arm_env::planners::{
    EpisodeOptions, JointLinear, Planner, RrtConfig, RrtReplan, run_episode, sample_tasks,
};
use dual_arm_env::sampler::TaskSampler;
use dual_arm_env::task::pair_in_collision;
use dual_arm_env::{ArmSide, DualArmRobot};
use nalgebra::{Isometry3, Translation3, Vector3};

fn shipped() -> (EnvConfig, Arc<DualArmRobot>) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/default.toml");
    let (file, robot) = ConfigFile::load(&path).expect("default.toml loads");
    let env = EnvConfig {
        scenario: Scenario::PickPlace,
        ..file.env
    };
    (env, Arc::new(robot))
}

fn cell(env: &EnvConfig, robot: &DualArmRobot) -> PickPlaceCell {
    PickPlaceCell::new(
        robot,
        &env.pick_place,
        &env.collision_limits.as_array(),
        env.cycle_s,
    )
    .expect("the default cell")
}

/// Whether some pair of arm angles (every 5°, any IK branch near a few seeds) puts both tools
/// down at the two positions inside the limits and free of collision: the paper's "can be
/// picked at once".
fn some_free_pair(
    robot: &DualArmRobot,
    env: &EnvConfig,
    right: Vector3<f64>,
    left: Vector3<f64>,
) -> bool {
    let limits = env.collision_limits.as_array();
    let solutions = |side: ArmSide, p: Vector3<f64>| -> Vec<[f64; 7]> {
        let arm = robot.arm(side);
        let tool = Isometry3::from_parts(Translation3::from(p), tool_down());
        let mut out = Vec::new();
        for seed in [
            [0.0; 7],
            [0.5; 7],
            [-0.5; 7],
            [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0],
        ] {
            for s in 0..72 {
                let phi = -std::f64::consts::PI + s as f64 * std::f64::consts::TAU / 72.0;
                let Ok(q) = arm.ik(&tool, phi, &seed) else {
                    continue;
                };
                let fk = arm.fk(&q).tool;
                if arm.within_limits(&q) && (fk.translation.vector - p).norm() < 1e-6 {
                    out.push(q);
                }
            }
        }
        out
    };
    let (rs, ls) = (
        solutions(ArmSide::Right, right),
        solutions(ArmSide::Left, left),
    );
    assert!(!rs.is_empty() && !ls.is_empty(), "both positions reachable");
    rs.iter().any(|r| {
        let fr = robot.right.fk(r);
        ls.iter()
            .any(|l| !pair_in_collision(robot, &limits, &fr, &robot.left.fk(l)))
    })
}

#[test]
fn every_pose_is_its_witness_tool_down_inside_the_limits() {
    let (env, robot) = shipped();
    let cell = cell(&env, &robot);
    let p = &env.pick_place;
    for side in ArmSide::BOTH {
        let arm = robot.arm(side);
        let sign = if side == ArmSide::Right { -1.0 } else { 1.0 };
        let place = Vector3::new(
            p.place_left_m[0],
            sign * p.place_left_m[1],
            p.place_left_m[2],
        );
        let up = Vector3::new(0.0, 0.0, p.approach_height_m);
        assert_eq!(cell.start(side), cell.pose(side, 0, Stage::Carry).unwrap());
        for k in 0..3 {
            let pick = Vector3::from(p.pick_center_m)
                + Vector3::new(0.0, (k as f64 - 1.0) * p.pick_spacing_m, 0.0);
            let expected = [
                (Stage::Approach, pick + up),
                (Stage::Descend, pick),
                (Stage::Lift, pick + up),
                (Stage::Carry, place + up),
                (Stage::Place, place),
            ];
            for (stage, position) in expected {
                let t = cell.pose(side, k, stage).unwrap();
                let fk = arm.fk(&t.joints).tool;
                assert!(
                    (fk.translation.vector - position).norm() < 1e-9,
                    "{side} {stage:?}"
                );
                assert!((t.tool.translation.vector - position).norm() < 1e-12);
                // Tool z along world −z.
                let z = fk.rotation * Vector3::z();
                assert!((z + Vector3::z()).norm() < 1e-9, "{side} {stage:?}: {z}");
                assert!(arm.within_limits(&t.joints));
            }
            for dwell in [Stage::Suction, Stage::Release, Stage::Done] {
                assert!(cell.pose(side, k, dwell).is_none());
            }
        }
    }
}

#[test]
fn the_spacing_meets_the_papers_two_conditions() {
    let (env, robot) = shipped();
    let cell = cell(&env, &robot);
    let p = &env.pick_place;
    let at = |k: usize| {
        Vector3::from(p.pick_center_m) + Vector3::new(0.0, (k as f64 - 1.0) * p.pick_spacing_m, 0.0)
    };
    for (r, right) in PICK_NAMES.iter().enumerate() {
        for (l, left) in PICK_NAMES.iter().enumerate().filter(|&(l, _)| l != r) {
            let crossing = r > l;
            let name = format!("right at {right}, left at {left}");
            // Crossing picks cannot be done at once, whatever the arm angles; neighbouring
            // ones can, and the witnesses do.
            assert_eq!(
                some_free_pair(&robot, &env, at(r), at(l)),
                !crossing,
                "{name}"
            );
            assert_eq!(cell.conflicts(r, l), crossing, "{name}");
        }
    }
}

#[test]
fn tasks_draw_every_pair_of_different_picks() {
    let (env, robot) = shipped();
    let cell = cell(&env, &robot);
    let tasks = sample_tasks(
        &robot,
        &TaskSampler::new(&robot, &env, Scenario::PickPlace).unwrap(),
        1.0,
        300,
        1,
    )
    .unwrap();
    let mut seen = [[0usize; 3]; 3];
    for t in &tasks {
        let [r, l] = cell.picks_of(t).expect("a cell task");
        assert_ne!(r, l);
        seen[r][l] += 1;
    }
    for (r, row) in seen.iter().enumerate() {
        for (l, &n) in row.iter().enumerate() {
            if r != l {
                // 300 draws of 6 pairs: 50 expected, 25 is more than 5 s.d. below.
                assert!(n > 25, "pair ({r}, {l}) drawn {n} times");
            }
        }
    }
}

/// Runs joint-linear through the round of picks (`right`, `left`) stage by stage; returns each
/// arm's stages in the order they began, with the cycle, and whether any self-collision happened.
fn stages_seen(
    take_turns: bool,
    right: usize,
    left: usize,
) -> ([Vec<(Stage, usize)>; 2], bool, bool) {
    let (env_cfg, robot) = shipped();
    let cell = cell(&env_cfg, &robot);
    let mut env = DualArmEnv::new(robot, &env_cfg, 0, 1.0).unwrap();
    let curriculum = Curriculum::final_values(env_cfg.curriculum);
    env.set_take_turns(take_turns);
    env.start_round(cell.task(right, left));
    let mut planner = JointLinear;
    let mut seen = [vec![(Stage::Approach, 0)], vec![(Stage::Approach, 0)]];
    let mut collided = false;
    assert!(planner.plan(&env, &cell.task(right, left)));
    loop {
        let command = planner.command(&env);
        let r = match command {
            dual_arm_env::planners::Command::Joints(j) => env.step_joints(&j, &curriculum).unwrap(),
            dual_arm_env::planners::Command::Actions(a) => env.step(&a, &curriculum).unwrap(),
        };
        collided |= r.right.events.self_collision || r.left.events.self_collision;
        let round = *env.pick_place_round().unwrap();
        for (seen, &stage) in seen.iter_mut().zip(&round.stage) {
            if seen.last().unwrap().0 != stage {
                seen.push((stage, r.cycle_in_round));
            }
        }
        if r.round_ended {
            assert_eq!(r.round_succeeded, round.done());
            return (seen, collided, r.round_succeeded);
        }
    }
}

#[test]
fn a_round_runs_its_stages_in_order_with_its_dwells() {
    let (env, _) = shipped();
    let dwell = env.pick_place.dwell_cycles(env.cycle_s);
    assert_eq!(dwell, 38, "0.3 s of 8 ms cycles");
    // Neighbouring picks, no rule needed: both arms at once, no event.
    let (seen, collided, done) = stages_seen(false, 0, 1);
    assert!(done && !collided);
    let order = [
        Stage::Approach,
        Stage::Descend,
        Stage::Suction,
        Stage::Lift,
        Stage::Carry,
        Stage::Place,
        Stage::Release,
        Stage::Done,
    ];
    for s in &seen {
        assert_eq!(s.iter().map(|(st, _)| *st).collect::<Vec<_>>(), order);
        for (stage, (a, b)) in [(Stage::Suction, (2, 3)), (Stage::Release, (6, 7))] {
            assert_eq!(s[a].0, stage);
            assert_eq!(s[b].1 - s[a].1, dwell, "{stage:?} lasts the dwell");
        }
    }
}

#[test]
fn conflicting_picks_take_turns_under_the_rule_and_collide_without_it() {
    // Right arm at b, left arm at a: the arms would reach across each other.
    let (seen, collided, done) = stages_seen(true, 1, 0);
    assert!(
        done && !collided,
        "the rule: one after the other, no collision"
    );
    let right_carry = seen[0].iter().find(|(s, _)| *s == Stage::Carry).unwrap().1;
    let left_descend = seen[1]
        .iter()
        .find(|(s, _)| *s == Stage::Descend)
        .unwrap()
        .1;
    assert!(
        left_descend > right_carry,
        "the left arm reached its approach after the right lifted"
    );
    let (_, collided, _) = stages_seen(false, 1, 0);
    assert!(
        collided,
        "joint-linear without the rule runs into the other arm"
    );
}

#[test]
fn a_round_ends_at_its_time_limit_and_resumes_exactly() {
    let (env_cfg, robot) = shipped();
    let cell = cell(&env_cfg, &robot);
    let curriculum = Curriculum::final_values(env_cfg.curriculum);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &env_cfg, 0, 1.0).unwrap();
    let task = cell.task(2, 0);
    env.start_round(task);
    assert_eq!(env.round_cycles(), 1500, "12 s");
    // Still arms never finish: truncated at the limit.
    let hold = [*env.joints(ArmSide::Right), *env.joints(ArmSide::Left)];
    let mut last = None;
    for _ in 0..1500 {
        last = Some(env.step_joints(&hold, &curriculum).unwrap());
    }
    let last = last.unwrap();
    assert!(last.round_ended && !last.round_succeeded);
    assert!(last.right.truncated && last.left.truncated);
    assert!(matches!(
        env.step_joints(&hold, &curriculum),
        Err(EnvError::RoundOver)
    ));
    // Snapshot in the middle of a round (RRT-Connect, replanned as the poses change), restore
    // into a fresh environment: both continue identically.
    env.set_take_turns(true);
    env.start_round(task);
    let mut planner = RrtReplan::new(RrtConfig::default(), &curriculum);
    assert!(planner.plan(&env, &task));
    for _ in 0..200 {
        let dual_arm_env::planners::Command::Joints(j) = planner.command(&env) else {
            panic!("joint commands")
        };
        env.step_joints(&j, &curriculum).unwrap();
    }
    let snap = env.snapshot();
    assert!(snap.pick_place.is_some());
    let mut other = DualArmEnv::new(robot, &env_cfg, 9, 1.0).unwrap();
    other.restore(&snap);
    assert_eq!(other.pick_place_round(), env.pick_place_round());
    for k in 0..300 {
        let j = [*env.joints(ArmSide::Right), *env.joints(ArmSide::Left)];
        let q = [j[0].map(|v| v + 0.002), j[1].map(|v| v - 0.002)];
        let a = env.step_joints(&q, &curriculum);
        let b = other.step_joints(&q, &curriculum);
        match (a, b) {
            // Debug prints every float exactly.
            (Ok(a), Ok(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}"), "cycle {k}"),
            (Err(_), Err(_)) => break,
            (a, b) => panic!("cycle {k}: {a:?} vs {b:?}"),
        }
    }
}

#[test]
fn rrt_connect_completes_the_cell_with_the_rule() {
    let (env_cfg, robot) = shipped();
    let curriculum = Curriculum::final_values(env_cfg.curriculum);
    let tasks = sample_tasks(
        &robot,
        &TaskSampler::new(&robot, &env_cfg, Scenario::PickPlace).unwrap(),
        1.0,
        6,
        0,
    )
    .unwrap();
    for (i, task) in tasks.iter().enumerate() {
        let mut env = DualArmEnv::new(Arc::clone(&robot), &env_cfg, 0, 1.0).unwrap();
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
        let pp = r.pick_place.expect("a pick-place record");
        assert!(r.success, "task {i}: {r:?}");
        assert!(!r.events.any(), "task {i}: {:?}", r.events);
        assert!(pp.done_s.iter().all(Option::is_some));
        assert!(!pp.deadlock());
        if pp.conflicting {
            assert!(pp.wait_s[1] > 0.5, "the left arm waited its turn: {pp:?}");
        }
    }
}

#[test]
fn an_unreachable_cell_is_refused_naming_the_table() {
    let (mut env_cfg, robot) = shipped();
    env_cfg.pick_place.pick_center_m = [1.5, 0.0, 0.76];
    let Err(e) = DualArmEnv::new(robot.clone(), &env_cfg, 0, 1.0) else {
        panic!("a cell 1.5 m away is out of reach")
    };
    let text = e.to_string();
    assert!(
        text.contains("env.pick_place") && text.contains("approach a"),
        "{text}"
    );
    // The task lists of `evaluate` draw through the sampler: the same message, not a generic one.
    let Err(e) = TaskSampler::new(&robot, &env_cfg, Scenario::PickPlace) else {
        panic!("a cell 1.5 m away is out of reach")
    };
    let text = e.to_string();
    assert!(
        text.contains("env.pick_place") && text.contains("approach a"),
        "{text}"
    );
}

#[test]
fn a_share_of_training_rounds_are_the_cells_rounds_and_only_they() {
    let (pick, robot) = shipped();
    let mut config = EnvConfig {
        scenario: Scenario::CollisionProne,
        ..pick
    };
    // The shares of this test alone (default.toml's collision-prone share would crowd them out).
    config.collision_prone_share = 0.0;
    config.pick_place.share = 0.3;
    config.moving_target.share = 0.4;
    config.validate().unwrap();
    let cell = cell(&config, &robot);
    let pairs: Vec<_> = (0..3)
        .flat_map(|r| (0..3).filter(move |&l| l != r).map(move |l| (r, l)))
        .collect();
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 3, 1.0).unwrap();
    let (mut picking, mut moving) = (0, 0);
    for _ in 0..300 {
        env.reset(1.0).unwrap();
        let round = env.pick_place_round();
        assert!(round.is_none() || env.moving_cycles().is_none());
        if let Some(round) = round {
            picking += 1;
            // The cell's own task, with its round's time limit.
            let [r, l] = round.picks;
            assert!(pairs.contains(&(r, l)));
            assert_eq!(
                env.joints(ArmSide::Right),
                &cell.task(r, l).right.start_joints
            );
            assert_eq!(env.round_cycles(), 1500);
        } else {
            moving += usize::from(env.moving_cycles().is_some());
            if env.moving_cycles().is_none() {
                assert_eq!(env.round_cycles(), config.max_steps);
            }
        }
    }
    // Binomial(300, 0.3): 90 ± 8, (300, 0.4): 120 ± 8.5; outside ±30 is a broken share.
    assert!((60..=120).contains(&picking), "{picking} of 300");
    assert!((90..=150).contains(&moving), "{moving} of 300");

    // Without the share no round of another scenario is one, and its sampler has no cell.
    config.pick_place.share = 0.0;
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 3, 1.0).unwrap();
    assert!(env.pick_place_cell().is_none());
    for _ in 0..50 {
        env.reset(1.0).unwrap();
        assert!(env.pick_place_round().is_none());
    }
    // Evaluation's rounds follow the scenario, not the share.
    config.pick_place.share = 1.0;
    config.moving_target.share = 0.0;
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 3, 1.0).unwrap();
    let sampler = TaskSampler::new(&robot, &config, Scenario::CollisionProne).unwrap();
    let tasks = sample_tasks(&robot, &sampler, 1.0, 5, 0).unwrap();
    for task in tasks {
        env.start_round(task);
        assert!(env.pick_place_round().is_none());
    }
    env.start_round(cell.task(0, 1));
    assert!(
        env.pick_place_round().is_none(),
        "not a pick-place scenario"
    );
    env.reset(1.0).unwrap();
    assert!(env.pick_place_round().is_some(), "share 1");

    // A share round in the middle resumes exactly from a snapshot (through serde, as a
    // checkpoint stores it).
    let actions = |k: usize| {
        let a = ((k as f32) * 0.37).sin();
        [
            [a, -a, 0.5, 0.0, 0.1, -0.1, 0.0, a],
            [-a, a, 0.2, 0.1, 0.0, 0.0, -0.1, 0.0],
        ]
    };
    let curriculum = Curriculum::final_values(config.curriculum);
    for k in 0..150 {
        env.step(&actions(k), &curriculum).unwrap();
    }
    let text = serde_json::to_string(&env.snapshot()).unwrap();
    let mut resumed = DualArmEnv::new(Arc::clone(&robot), &config, 99, 1.0).unwrap();
    resumed.restore(&serde_json::from_str(&text).unwrap());
    assert_eq!(resumed.pick_place_round(), env.pick_place_round());
    for k in 150..450 {
        let (a, b) = (
            env.step(&actions(k), &curriculum),
            resumed.step(&actions(k), &curriculum),
        );
        match (a, b) {
            (Ok(a), Ok(b)) => assert_eq!(format!("{a:?}"), format!("{b:?}"), "cycle {k}"),
            (Err(_), Err(_)) => break,
            (a, b) => panic!("cycle {k}: {a:?} vs {b:?}"),
        }
    }

    config.moving_target.share = 0.2;
    let err = config.validate().unwrap_err().to_string();
    assert!(err.contains("pick_place.share"), "{err}");
}
