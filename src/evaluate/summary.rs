//! `PlannerSummary`: the rates and means of Tables 5–7 from a list of episode records.

use dual_arm_env::planners::EpisodeRecord;
use serde::{Deserialize, Serialize};

/// One planner on one scenario's task list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannerSummary {
    /// Planner name.
    pub planner: String,
    /// Tasks run.
    pub tasks: usize,
    /// Share of tasks with both arms at their targets before the timeout (%).
    pub success_pct: f64,
    /// Share of tasks with at least one self-collision event (%).
    pub self_collision_pct: f64,
    /// Share of tasks with at least one joint-limit event (%).
    pub joint_limit_pct: f64,
    /// Share of tasks with at least one reach event (%).
    pub reach_pct: f64,
    /// Share of tasks with at least one singularity event (%).
    pub singularity_pct: f64,
    /// Mean time until both arms reached, over the successful tasks (s); `None` without any.
    pub mean_time_to_target_s: Option<f64>,
    /// Mean tool path length per arm, over the successful tasks (m); `None` without any.
    pub mean_path_length_m: Option<f64>,
    /// Tasks for which the planner found no plan (offline planners).
    pub plan_failures: usize,
    /// Mean planning time per task (ms).
    pub mean_plan_time_ms: f64,
    /// Mean command time per cycle (ms), averaged over the tasks.
    pub mean_cycle_time_ms: f64,
}

fn pct(count: usize, n: usize) -> f64 {
    if n == 0 {
        0.0
    } else {
        100.0 * count as f64 / n as f64
    }
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

impl PlannerSummary {
    /// The summary of `records` (one per task).
    pub fn from_records(planner: &str, records: &[EpisodeRecord]) -> Self {
        let n = records.len();
        let share = |f: fn(&EpisodeRecord) -> bool| pct(records.iter().filter(|r| f(r)).count(), n);
        let successes = || records.iter().filter(|r| r.success);
        Self {
            planner: planner.to_string(),
            tasks: n,
            success_pct: share(|r| r.success),
            self_collision_pct: share(|r| r.events.self_collision),
            joint_limit_pct: share(|r| r.events.joint_limit),
            reach_pct: share(|r| r.events.reach),
            singularity_pct: share(|r| r.events.singularity),
            mean_time_to_target_s: mean(successes().filter_map(|r| r.time_to_target_s)),
            mean_path_length_m: mean(
                successes().map(|r| 0.5 * (r.path_length_m[0] + r.path_length_m[1])),
            ),
            plan_failures: records.iter().filter(|r| !r.planned).count(),
            mean_plan_time_ms: mean(records.iter().map(|r| 1e3 * r.plan_time_s)).unwrap_or(0.0),
            mean_cycle_time_ms: mean(records.iter().map(|r| 1e3 * r.command_time_per_cycle_s))
                .unwrap_or(0.0),
        }
    }
}
