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
const README_TABLE_5: [f64; 2] = [96.9, 6.4];
const README_TABLE_7: [f64; 2] = [93.2, 22.9];

/// Tasks per scenario: the first `QUALITY_TASKS` of the README's seed-0 lists (task i is drawn
/// from its own RNG, so they are the same tasks the tables counted).
const QUALITY_TASKS: usize = 200;

/// Allowed distance from a README figure, in binomial standard deviations of a share of
/// `QUALITY_TASKS` tasks. The first 200 of the 1 000 tasks are like a random sample of them, so
/// their share lies within sd = √(p(1 − p)/200)·√(800/999) of the table's p (finite-population
/// factor; Table 5: 1.2 / 1.6 points, Table 7: 1.7 / 2.6 points for success / self-collision).
/// Four sd (a two-sided chance of 6e-5 for a random sample) is stable against changes that only
/// reshuffle which tasks succeed, and still far inside what a broken policy gives: random or
/// mis-biased weights of the right shape reach almost no target (success near 0 %).
const MARGIN_SD: f64 = 4.0;

fn binomial_sd_pct(p_pct: f64, n: usize, population: usize) -> f64 {
    let p = p_pct / 100.0;
    let fpc = ((population - n) as f64 / (population - 1) as f64).sqrt();
    100.0 * (p * (1.0 - p) / n as f64).sqrt() * fpc
}

/// The shipped policy's success and self-collision on the first tasks of the README's Table 5
/// (random) and Table 7 (collision-prone) lists are within `MARGIN_SD` binomial standard
/// deviations of the README's figures.
#[test]
fn the_shipped_policy_matches_the_readmes_tables_5_and_7_on_their_first_tasks() {
    matches_the_readme(
        "default-cpu",
        QUALITY_TASKS,
        &[
            (Scenario::Random, "Table 5", README_TABLE_5),
            (Scenario::CollisionProne, "Table 7", README_TABLE_7),
        ],
    );
}

/// The lever under evaluation (README, after Tables 5–7): its Table 7 figures on all 1 000 tasks
/// (the binomial margin is then zero: the figures themselves, to their rounding), so the claimed
/// gap to the default's 22.0–22.9 % self-collision is checked, not only its neighbourhood.
#[test]
fn the_softened_collision_index_run_matches_the_readmes_table_7_figures() {
    matches_the_readme(
        "c-indx-softened",
        1000,
        &[(Scenario::CollisionProne, "Table 7", [93.9, 13.8])],
    );
}

/// `run`'s success and self-collision (README figures `[success, self-collision]` per scenario)
/// on the first `tasks` of the README's seed-0 lists, within `MARGIN_SD` binomial standard
/// deviations (at least the figures' rounding, 0.05).
fn matches_the_readme(run: &str, tasks: usize, rows: &[(Scenario, &str, [f64; 2])]) {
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
            tasks,
            seed: 0,
            range: 1.0,
            trajectory_tasks: 0,
            held_escape: 0.0,
        };
        let results =
            evaluate_scenario(&robot, &config.env, spec, &[PlannerKind::Sac], Some(&sac)).unwrap();
        let s = &results.summaries[0];
        assert_eq!(s.tasks, tasks);
        for (what, got, readme) in [
            ("success", s.success_pct, success),
            ("self-collision", s.self_collision_pct, self_collision),
        ] {
            let margin = (MARGIN_SD * binomial_sd_pct(readme, tasks, 1000)).max(0.05);
            eprintln!(
                "{run}, {table} {what}: {got:.1} % on {tasks} tasks, README {readme} ± {margin:.1}"
            );
            assert!(
                (got - readme).abs() <= margin,
                "{run}, {table} {what}: {got:.1} % on the first {tasks} tasks, README {readme} % \
                 (allowed ± {margin:.1})"
            );
        }
    }
}
