//! Evaluation contracts: the rate arithmetic on hand-made records, results independent of the
//! thread count and identical for the same seed, the written report, bad input.

use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::DualArmRobot;
use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::env::Events;
use dual_arm_env::planners::{
    ArmEvents, DEADLOCK_CYCLES, EpisodeRecord, EventCycles, PickPlaceStats,
};
use dual_arm_sac::evaluate::{
    EvalError, EvalOptions, PlannerKind, PlannerSummary, TaskListSpec, evaluate, evaluate_scenario,
};

fn record(
    success: bool,
    events: Events,
    time_s: Option<f64>,
    path_m: [f64; 2],
    planned: bool,
) -> EpisodeRecord {
    EpisodeRecord {
        task_index: 0,
        success,
        planned,
        cycles: 10,
        reached_cycle: [None, None],
        events,
        event_cycles: EventCycles::default(),
        arm_events: [ArmEvents::default(); 2],
        time_to_target_s: time_s,
        path_length_m: path_m,
        plan_time_s: 0.002,
        command_time_per_cycle_s: 0.0001,
        replanning: Default::default(),
        pick_place: None,
        tracking: None,
        trajectory: None,
    }
}

#[test]
fn rates_and_means_of_hand_made_records() {
    let none = Events::default();
    let coll = Events {
        self_collision: true,
        ..none
    };
    let jl_sing = Events {
        joint_limit: true,
        singularity: true,
        ..none
    };
    let reach = Events {
        reach: true,
        self_collision: true,
        ..none
    };
    let records = [
        record(true, none, Some(1.2), [0.5, 0.7], true),
        record(true, coll, Some(2.0), [1.0, 1.2], true),
        record(false, jl_sing, None, [9.0, 9.0], true),
        record(false, reach, None, [3.0, 3.0], true),
        record(false, none, None, [0.0, 0.0], false),
    ];
    let s = PlannerSummary::from_records("x", &records);
    assert_eq!(s.tasks, 5);
    // By hand: 2 of 5 succeeded; self-collision in 2 (#2, #4), joint limit 1, reach 1, singularity 1.
    assert_eq!(s.success_pct, 40.0);
    assert_eq!(s.self_collision_pct, 40.0);
    assert_eq!(s.joint_limit_pct, 20.0);
    assert_eq!(s.reach_pct, 20.0);
    assert_eq!(s.singularity_pct, 20.0);
    // Successful tasks only: (1.2 + 2.0) / 2 = 1.6 s; per-arm path ((0.5+0.7)/2 + (1.0+1.2)/2) / 2 = 0.85 m.
    assert!((s.mean_time_to_target_s.unwrap() - 1.6).abs() < 1e-12);
    assert!((s.mean_path_length_m.unwrap() - 0.85).abs() < 1e-12);
    assert_eq!(s.plan_failures, 1);
    assert!((s.mean_plan_time_ms - 2.0).abs() < 1e-12);
    assert!((s.mean_cycle_time_ms - 0.1).abs() < 1e-12);
    let empty = PlannerSummary::from_records("x", &[record(false, none, None, [1.0, 1.0], true)]);
    assert_eq!(
        (empty.mean_time_to_target_s, empty.mean_path_length_m),
        (None, None)
    );
}

/// A pick-place round's record: `done_s` per arm, `both_waiting_cycles` the longest joint wait.
fn round(
    picks: [usize; 2],
    conflicting: bool,
    done_s: [Option<f64>; 2],
    collided: bool,
    both_waiting_cycles: u32,
) -> EpisodeRecord {
    let events = Events {
        self_collision: collided,
        ..Events::default()
    };
    let mut r = record(
        done_s.iter().all(Option::is_some),
        events,
        None,
        [0.0; 2],
        true,
    );
    r.pick_place = Some(PickPlaceStats {
        picks,
        conflicting,
        done_s,
        wait_s: [0.5, 1.5],
        waits: [1, 0],
        both_waiting_cycles,
    });
    r
}

#[test]
fn pick_place_rates_overall_and_per_pair_of_hand_made_rounds() {
    let deadlocked = DEADLOCK_CYCLES;
    let records = [
        round([1, 0], true, [Some(3.0), Some(6.0)], false, 0),
        round([0, 1], false, [Some(2.0), Some(2.5)], false, 0),
        round([1, 0], true, [Some(4.0), None], true, deadlocked),
        round([0, 1], false, [Some(2.0), Some(3.5)], false, deadlocked - 1),
        round([2, 1], true, [None, None], true, deadlocked),
        // Not a pick-place round: left out of the cell's rates.
        record(true, Events::default(), Some(1.0), [1.0, 1.0], true),
    ];
    let pp = PlannerSummary::from_records("x", &records)
        .pick_place
        .expect("pick-place rounds");
    // By hand: cycles 2 + 2 + 1 + 2 + 0 = 7 of 10; conflicting rounds #1, #3, #5: 3 of 6 cycles.
    assert_eq!(pp.cycles_completed_pct, 70.0);
    assert_eq!(
        (pp.conflicting_rounds, pp.conflicting_completed_pct),
        (3, 50.0)
    );
    assert_eq!((pp.collision_free_pct, pp.deadlocks), (60.0, 2));
    // Times of the 7 complete cycles: 3 6 2 2.5 4 2 3.5 → mean 23 / 7.
    assert!((pp.cycle_time_mean_s - 23.0 / 7.0).abs() < 1e-6);
    assert!((pp.wait_s_per_round - 2.0).abs() < 1e-12);
    // Per pair, ordered by [right, left]: (a, b), (b, a), (c, b).
    let pairs: Vec<_> = pp
        .pairs
        .iter()
        .map(|p| {
            (
                p.picks,
                p.conflicting,
                p.rounds,
                p.cycles_completed_pct,
                p.collision_free_pct,
                p.deadlocks,
                p.cycle_time_mean_s,
            )
        })
        .collect();
    assert_eq!(
        pairs,
        [
            ([0, 1], false, 2, 100.0, 100.0, 0, [Some(2.0), Some(3.0)]),
            ([1, 0], true, 2, 75.0, 50.0, 1, [Some(3.5), Some(6.0)]),
            ([2, 1], true, 1, 0.0, 0.0, 1, [None, None]),
        ]
    );
    assert!(
        PlannerSummary::from_records("x", &records[5..])
            .pick_place
            .is_none()
    );
}

#[test]
fn per_arm_shares_count_each_arm_until_it_reached() {
    let none = Events::default();
    let jl = Events {
        joint_limit: true,
        ..none
    };
    let sc_jl = Events {
        self_collision: true,
        ..jl
    };
    let arm = |any, authors| ArmEvents { any, authors };
    let mut a = record(true, sc_jl, Some(1.0), [1.0, 1.0], true);
    a.reached_cycle = [Some(100), Some(120)];
    a.arm_events = [arm(sc_jl, jl), arm(none, none)];
    let mut b = record(false, jl, None, [1.0, 1.0], true);
    b.reached_cycle = [Some(90), None];
    b.arm_events = [arm(jl, none), arm(jl, jl)];
    let s = PlannerSummary::from_records("x", &[a, b]);
    // By hand, over 4 arms: 3 reached; any cycle: self-collision 1, joint limit 3; the
    // authors' count: joint limit 2.
    assert_eq!(s.arm_reached_pct, 75.0);
    assert_eq!(
        (s.per_arm.self_collision_pct, s.per_arm.joint_limit_pct),
        (25.0, 75.0)
    );
    assert_eq!(
        (
            s.per_arm_authors.self_collision_pct,
            s.per_arm_authors.joint_limit_pct
        ),
        (0.0, 50.0)
    );
    assert_eq!((s.per_arm.reach_pct, s.per_arm.singularity_pct), (0.0, 0.0));
    // The per-task columns as before: 2 of 2 with a joint limit, 1 with a self-collision.
    assert_eq!((s.joint_limit_pct, s.self_collision_pct), (100.0, 50.0));
}

#[test]
fn the_range_narrows_the_task_list_and_must_be_a_share() {
    let robot = robot();
    let env = EnvConfig {
        max_steps: 1,
        task_joint_ranges_deg: None,
        ..EnvConfig::default()
    };
    let spec = |range| TaskListSpec {
        scenario: Scenario::Random,
        tasks: 20,
        seed: 5,
        range,
        trajectory_tasks: 0,
        held_escape: 0.0,
    };
    let planners = [PlannerKind::JointLinear];
    let half = evaluate_scenario(&robot, &env, spec(0.5), &planners, None).unwrap();
    // Eq. 25 at S = 0.5: every start and target joint within the central half of its limits.
    for t in &half.tasks {
        for (arm, lim) in [
            (&t.right, robot.right.limits()),
            (&t.left, robot.left.limits()),
        ] {
            for q in [arm.start_joints, arm.target_joints] {
                for (k, qk) in q.iter().enumerate() {
                    let (lo, hi) = (lim.lower_rad[k], lim.upper_rad[k]);
                    let mid = 0.5 * (lo + hi);
                    assert!(
                        (qk - mid).abs() <= 0.25 * (hi - lo) + 1e-12,
                        "joint {k}: {qk}"
                    );
                }
            }
        }
    }
    let full = evaluate_scenario(&robot, &env, spec(1.0), &planners, None).unwrap();
    assert_ne!(full.tasks, half.tasks);
    for range in [0.0, 1.5, f64::NAN] {
        let bad = EvalOptions {
            planners: planners.to_vec(),
            range,
            tasks: 1,
            out_dir: std::env::temp_dir().join("dual-arm-eval-never"),
            ..EvalOptions::default()
        };
        let e = evaluate(&bad).unwrap_err();
        assert!(e.to_string().contains("--range"), "{e}");
    }
}

/// Records without their wall-clock fields, for comparing runs.
fn strip(records: &[EpisodeRecord]) -> Vec<EpisodeRecord> {
    records.iter().map(|e| e.without_timing()).collect()
}

/// Runs `f` on a rayon pool of `threads` threads.
fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn robot() -> Arc<DualArmRobot> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/dual_arm.toml");
    Arc::new(DualArmRobot::load(&path).unwrap())
}

#[test]
fn results_do_not_depend_on_the_thread_count_and_repeat_with_the_seed() {
    let robot = robot();
    let env = EnvConfig {
        max_steps: 300,
        ..EnvConfig::default()
    };
    let planners = [
        PlannerKind::JointLinear,
        PlannerKind::WorkspaceLinear,
        PlannerKind::RrtConnect,
    ];
    let spec = |seed| TaskListSpec {
        scenario: Scenario::CollisionProne,
        tasks: 6,
        seed,
        range: 1.0,
        trajectory_tasks: 0,
        held_escape: 0.0,
    };
    let run = |threads: usize| {
        on_threads(threads, || {
            evaluate_scenario(&robot, &env, spec(42), &planners, None)
        })
        .unwrap()
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.tasks, b.tasks);
    for ((ka, ra), (kb, rb)) in a.records.iter().zip(&b.records) {
        assert_eq!(ka, kb);
        assert_eq!(ra.len(), 6);
        assert_eq!(strip(ra), strip(rb), "{ka:?}");
        for (i, e) in ra.iter().enumerate() {
            assert_eq!(e.task_index, i);
        }
    }
    // Another seed, other tasks.
    let other = evaluate_scenario(&robot, &env, spec(43), &planners[..1], None).unwrap();
    assert_ne!(other.tasks, a.tasks);
}

#[test]
fn evaluate_writes_tables_json_and_plots() {
    let out = std::env::temp_dir().join(format!("dual-arm-eval-{}", std::process::id()));
    let options = EvalOptions {
        planners: vec![PlannerKind::JointLinear, PlannerKind::RrtConnect],
        config: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs/default.toml"),
        scenarios: vec![Scenario::Random],
        tasks: 4,
        max_steps: Some(400),
        out_dir: out.clone(),
        plot_tasks: 1,
        ..EvalOptions::default()
    };
    let results = evaluate(&options).unwrap();
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(md.contains("Table 5") && md.contains("joint-linear") && md.contains("rrt-connect"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let summaries = &json["scenarios"][0]["summaries"];
    assert_eq!(summaries[0]["planner"], "joint-linear");
    assert_eq!(
        summaries[1]["success_pct"].as_f64().unwrap(),
        results.scenarios[0].summaries[1].success_pct
    );
    assert_eq!(
        json["scenarios"][0]["records"][0]["episodes"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    for png in [
        "rates.png",
        "trajectory_random_joint-linear_0.png",
        "trajectory_random_rrt-connect_0.png",
    ] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[..4], b"\x89PNG", "{png}");
    }
    assert!(!out.join("trajectory_random_joint-linear_1.png").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_moving_target_scenario_reports_tracking_and_replanning_per_planner() {
    let out = std::env::temp_dir().join(format!("dual-arm-eval-moving-{}", std::process::id()));
    let options = EvalOptions {
        planners: vec![
            PlannerKind::JointLinear,
            PlannerKind::WorkspaceLinear,
            PlannerKind::RrtConnect,
        ],
        config: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs/default.toml"),
        scenarios: vec![Scenario::MovingTarget],
        tasks: 6,
        out_dir: out.clone(),
        plot_tasks: 0,
        ..EvalOptions::default()
    };
    let results = evaluate(&options).unwrap();
    let s = &results.scenarios[0];
    let v_dt = 0.15 * 0.008;
    for m in &s.summaries {
        let t = m.tracking.expect("tracked");
        assert!(t.position_p95_m >= 0.0 && t.position_p95_m.is_finite());
        if m.planner != "rrt-connect" {
            // Both step onto the target every cycle: a cycle's move behind, at most.
            assert!(t.position_p95_m <= v_dt * 1.001, "{}: {t:?}", m.planner);
            assert_eq!(m.replanning_per_task.replans, 0.0);
        } else {
            assert!(m.replanning_per_task.replans >= 5.0, "{m:?}");
        }
    }
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(md.contains("moving targets") && md.contains("Replans / task"));
    assert!(md.contains("RRT-Connect (replanned)") && !md.contains("offline"));
    assert!(
        md.contains("timeout 625 cycles"),
        "3 s moving + 2 s settling"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn sac_without_a_checkpoint_and_a_missing_config_are_errors() {
    let base = EvalOptions {
        tasks: 1,
        out_dir: std::env::temp_dir().join("dual-arm-eval-never"),
        ..EvalOptions::default()
    };
    let sac = EvalOptions {
        planners: vec![PlannerKind::Sac],
        config: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs/default.toml"),
        ..base.clone()
    };
    assert!(matches!(evaluate(&sac), Err(EvalError::MissingCheckpoint)));
    let missing = EvalOptions {
        config: PathBuf::from("no/such.toml"),
        ..base.clone()
    };
    let e = evaluate(&missing).unwrap_err();
    assert!(e.to_string().contains("no/such.toml"), "{e}");
    let ckpt = EvalOptions {
        checkpoint: Some(PathBuf::from("/nonexistent-run")),
        ..sac
    };
    let e = evaluate(&ckpt).unwrap_err();
    assert!(e.to_string().contains("/nonexistent-run"), "{e}");
}

/// The longest run of cycles in which an arm that has not reached yet did not move.
fn longest_hold(e: &EpisodeRecord) -> usize {
    let t = e.trajectory.as_ref().expect("trajectory recorded");
    let mut longest = 0;
    for arm in 0..2 {
        let end = e.reached_cycle[arm].unwrap_or(t.len() - 1);
        let mut run = 0;
        for k in 1..=end {
            run = if t[k][arm] == t[k - 1][arm] {
                run + 1
            } else {
                0
            };
            longest = longest.max(run);
        }
    }
    longest
}

#[test]
fn held_escape_moves_arms_the_safety_layer_holds_and_repeats_with_the_seed() {
    // workspace-linear-held (tool actions) on the iiwa-limit robot with the paper's hold: where a
    // step leaves a joint limit the arm is held, its state and hence its action unchanged, for
    // the rest of the task; with held escape 1 the held arm acts at random, so those holds end.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let robot = Arc::new(DualArmRobot::load(&root.join("models/dual_arm_iiwa.toml")).unwrap());
    let env = EnvConfig {
        max_steps: 1000,
        ..EnvConfig::default()
    };
    let spec = |p| TaskListSpec {
        scenario: Scenario::Random,
        tasks: 40,
        seed: 0,
        range: 1.0,
        trajectory_tasks: 40,
        held_escape: p,
    };
    let planners = [PlannerKind::WorkspaceLinearHeld];
    let plain = evaluate_scenario(&robot, &env, spec(0.0), &planners, None).unwrap();
    let run = |threads: usize| {
        on_threads(threads, || {
            evaluate_scenario(&robot, &env, spec(1.0), &planners, None)
        })
        .unwrap()
    };
    let (escape, again) = (run(2), run(1));
    assert_eq!(strip(&escape.records[0].1), strip(&again.records[0].1));
    assert_eq!(escape.summaries[0].planner, "workspace-linear-held");

    let long_holds = |r: &dual_arm_sac::evaluate::ScenarioResults| {
        r.records[0]
            .1
            .iter()
            .filter(|e| longest_hold(e) > 300)
            .count()
    };
    let successes = |r: &dual_arm_sac::evaluate::ScenarioResults| {
        r.records[0].1.iter().filter(|e| e.success).count()
    };
    let (holds_plain, holds_escape) = (long_holds(&plain), long_holds(&escape));
    let (ok_plain, ok_escape) = (successes(&plain), successes(&escape));
    println!(
        "40 Table 5 tasks, workspace-linear-held: holds > 300 cycles {holds_plain} → {holds_escape}, reached {ok_plain} → {ok_escape}"
    );
    assert!(holds_plain >= 3, "{holds_plain}");
    assert!(
        holds_escape < holds_plain,
        "{holds_escape} vs {holds_plain}"
    );
    // Joint-target planners are left as they are.
    let joints = [PlannerKind::JointLinear];
    let a = evaluate_scenario(&robot, &env, spec(0.0), &joints, None).unwrap();
    let b = evaluate_scenario(&robot, &env, spec(1.0), &joints, None).unwrap();
    assert_eq!(strip(&a.records[0].1), strip(&b.records[0].1));

    let bad = EvalOptions {
        planners: planners.to_vec(),
        held_escape: 1.5,
        tasks: 1,
        out_dir: std::env::temp_dir().join("dual-arm-eval-never"),
        ..EvalOptions::default()
    };
    let e = evaluate(&bad).unwrap_err();
    assert!(e.to_string().contains("--held-escape 1.5"), "{e}");
}
