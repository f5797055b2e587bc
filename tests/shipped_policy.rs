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
    assert!(out.join("results.json").is_file());
    std::fs::remove_dir_all(&out).unwrap();
}
