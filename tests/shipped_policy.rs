//! The policy shipped in `checkpoints/default-cpu` loads on a fresh clone and drives the
//! environment through the `evaluate` path.

use std::path::PathBuf;

use dual_arm_env::config::Scenario;
use dual_arm_sac::evaluate::{EvalOptions, PlannerKind, evaluate};

#[test]
fn the_shipped_default_policy_loads_and_runs_an_evaluation() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("dual-arm-sac-shipped-{}", std::process::id()));
    let options = EvalOptions {
        planners: vec![PlannerKind::Sac],
        checkpoint: Some(root.join("checkpoints/default-cpu")),
        scenarios: vec![Scenario::Random],
        tasks: 3,
        max_steps: Some(50),
        out_dir: out.clone(),
        plot_tasks: 1,
        ..EvalOptions::default()
    };
    let results = evaluate(&options).expect("the shipped policy evaluates");
    let summary = &results.scenarios[0].summaries[0];
    assert_eq!(summary.tasks, 3);
    assert!(summary.mean_cycle_time_ms.is_finite() && summary.mean_cycle_time_ms > 0.0);
    // results.json names the agent folder the run directory resolved to: its average policy.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(
        json["policy"].as_str().unwrap(),
        root.join("checkpoints/default-cpu/average/checkpoint")
            .display()
            .to_string()
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// The README's Table 5 and Table 7 rows of `sac` (1 000 tasks, seed 0): success and
/// self-collision (%).
const README_TABLE_5: [f64; 2] = [97.6, 3.8];
const README_TABLE_7: [f64; 2] = [96.1, 6.7];

/// What another CPU's float rounding may move on a list of 1 000 tasks: a few tasks, far inside
/// what a broken policy gives (random or mis-biased weights of the right shape reach almost no
/// target) and inside the 9-point gap to eq. 15's 22.0–22.9 % that the README claims on Table 7.
const MARGIN_PCT: f64 = 0.5;

/// The shipped policy's success and self-collision on the README's Table 5 (random) and Table 7
/// (collision-prone) lists are the README's figures.
#[test]
fn the_shipped_policy_matches_the_readmes_tables_5_and_7() {
    matches_the_readme(
        "default-cpu",
        &[
            (Scenario::Random, "Table 5", README_TABLE_5),
            (Scenario::CollisionProne, "Table 7", README_TABLE_7),
        ],
    );
}

/// `run`'s success and self-collision (README figures `[success, self-collision]` per scenario)
/// on the README's 1 000-task seed-0 lists, within `MARGIN_PCT`.
fn matches_the_readme(run: &str, rows: &[(Scenario, &str, [f64; 2])]) {
    use std::sync::Arc;

    use dual_arm_env::DualArmRobot;
    use dual_arm_sac::evaluate::{SacPlanner, TaskListSpec, evaluate_scenario, resolve_checkpoint};
    use dual_arm_sac::train::TrainConfig;

    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = resolve_checkpoint(&root.join("checkpoints").join(run)).unwrap();
    let config = TrainConfig::load(&dir.join("config.toml")).unwrap();
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map).unwrap());
    let sac = SacPlanner::load(&dir, &config).unwrap();
    for &(scenario, table, [success, self_collision]) in rows {
        // The README's command: S = 1, the config's 1 000-cycle timeout, final tolerances.
        let spec = TaskListSpec {
            scenario,
            tasks: 1000,
            seed: 0,
            range: 1.0,
            trajectory_tasks: 0,
            held_escape: 0.0,
        };
        let results =
            evaluate_scenario(&robot, &config.env, spec, &[PlannerKind::Sac], Some(&sac)).unwrap();
        let s = &results.summaries[0];
        assert_eq!(s.tasks, 1000);
        for (what, got, readme) in [
            ("success", s.success_pct, success),
            ("self-collision", s.self_collision_pct, self_collision),
        ] {
            eprintln!("{run}, {table} {what}: {got:.1} %, README {readme} ± {MARGIN_PCT}");
            assert!(
                (got - readme).abs() <= MARGIN_PCT,
                "{run}, {table} {what}: {got:.1} %, README {readme} % (allowed ± {MARGIN_PCT})"
            );
        }
    }
}
