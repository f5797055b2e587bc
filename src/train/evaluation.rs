//! The evaluation during training, as Stable-Baselines3's `EvalCallback` does it: at every
//! checkpoint the policy `evaluate` would take for the run (`average/`, else the checkpoint's)
//! runs deterministically on a fixed task list of each scenario, drawn from `train.eval_seed`
//! (not the README's seed 0: keeping the best so far is a selection on these tasks), at the final
//! tolerances, S = 1 and the config's timeout. One row per scenario in `evaluations.csv`;
//! `best/` holds a copy of `average/` where its mean success was the highest so far (ties: the
//! earlier one).

use std::path::Path;
use std::sync::Arc;

use dual_arm_env::DualArmRobot;
use dual_arm_env::config::Scenario;

use super::config::TrainConfig;
use super::error::{TrainError, io_error};
use super::plots::Points;
use super::run_dir::{AVERAGE_DIR, BEST_DIR, EVALUATIONS_FILE};
use crate::evaluate::{
    PlannerKind, SacPlanner, TaskListSpec, evaluate_scenario, resolve_checkpoint,
};

/// The scenarios evaluated, in the order of the paper's Tables 5–7.
pub const SCENARIOS: [Scenario; 3] = [
    Scenario::Random,
    Scenario::FixedOrientation,
    Scenario::CollisionProne,
];

/// The CSV header of `evaluations.csv` (rates in % of tasks, as `evaluate` reports them).
pub const EVALUATIONS_HEADER: &str =
    "step,scenario,tasks,success,self_collision,joint_limit,reach,singularity";

/// One scenario's result at one checkpoint.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalRow {
    /// Vector step of the checkpoint.
    pub step: u64,
    /// Scenario name (`random`, `fixed-orientation`, `collision-prone`).
    pub scenario: String,
    /// Tasks run.
    pub tasks: usize,
    /// Success, self-collision, joint limit, reach, singularity (% of tasks).
    pub rates: [f64; 5],
}

/// The names of [`EvalRow::rates`], as in the CSV header and the TensorBoard tags.
pub const RATE_NAMES: [&str; 5] = [
    "success",
    "self_collision",
    "joint_limit",
    "reach",
    "singularity",
];

/// Evaluates the run's policy at `step` on `config.train.eval_tasks` tasks per scenario.
pub(crate) fn evaluate_run(
    run_dir: &Path,
    config: &TrainConfig,
    robot: &Arc<DualArmRobot>,
    step: u64,
) -> Result<Vec<EvalRow>, TrainError> {
    let dir = resolve_checkpoint(run_dir)?;
    let sac = SacPlanner::load(&dir, config)?;
    SCENARIOS
        .iter()
        .map(|&scenario| {
            let spec = TaskListSpec {
                scenario,
                tasks: config.train.eval_tasks,
                seed: config.train.eval_seed,
                range: 1.0,
                trajectory_tasks: 0,
                held_escape: 0.0,
            };
            let results =
                evaluate_scenario(robot, &config.env, spec, &[PlannerKind::Sac], Some(&sac))?;
            let s = &results.summaries[0];
            Ok(EvalRow {
                step,
                scenario: scenario.name().to_string(),
                tasks: s.tasks,
                rates: [
                    s.success_pct,
                    s.self_collision_pct,
                    s.joint_limit_pct,
                    s.reach_pct,
                    s.singularity_pct,
                ],
            })
        })
        .collect()
}

/// The run's `evaluations.csv` so far.
pub(crate) fn read(run_dir: &Path) -> Result<Vec<EvalRow>, TrainError> {
    let path = run_dir.join(EVALUATIONS_FILE);
    read_evaluations(&path).map_err(io_error(&path))
}

/// Writes `earlier` and then `rows` as the run's `evaluations.csv` (durably, header first) and,
/// where the run has an `average/` and the mean success of `rows` beats every earlier
/// checkpoint's, copies it to `best/`.
pub(crate) fn record(
    run_dir: &Path,
    earlier: &[EvalRow],
    rows: &[EvalRow],
) -> Result<(), TrainError> {
    let best_before = earlier
        .chunk_by(|a, b| a.step == b.step)
        .map(mean_success)
        .fold(f64::NEG_INFINITY, f64::max);
    // `best/` before the rows: a run killed between the two evaluates this step again on resume
    // and comes to the same choice.
    let average = run_dir.join(AVERAGE_DIR);
    if mean_success(rows) > best_before && average.is_dir() {
        let best = run_dir.join(BEST_DIR);
        crate::durable::replace_dir(&best, |tmp| copy_tree(&average, tmp), |_, e| e)
            .map_err(io_error(&best))?;
    }
    let mut text = String::from(EVALUATIONS_HEADER);
    text.push('\n');
    for r in earlier.iter().chain(rows) {
        text.push_str(&row_csv(r));
        text.push('\n');
    }
    let path = run_dir.join(EVALUATIONS_FILE);
    crate::durable::write_file(&path, text.as_bytes()).map_err(io_error(&path))
}

/// Each scenario's success (a share in [0, 1]) over the checkpoints, for the learning curves.
pub(crate) fn success_points(rows: &[EvalRow]) -> Vec<Points> {
    SCENARIOS
        .iter()
        .map(|s| {
            let points = rows
                .iter()
                .filter(|r| r.scenario == s.name())
                .map(|r| (r.step, r.rates[0] / 100.0))
                .collect();
            (format!("evaluation: {} success", s.name()), points)
        })
        .filter(|(_, p): &Points| !p.is_empty())
        .collect()
}

/// The rows of an `evaluations.csv`; a missing file has none. A line killed mid-write (no
/// newline) is dropped.
pub fn read_evaluations(path: &Path) -> std::io::Result<Vec<EvalRow>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e),
    };
    let bad = |line: &str| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{}: not an evaluations row: {line:?}", path.display()),
        )
    };
    text.split_inclusive('\n')
        .filter(|l| l.ends_with('\n'))
        .skip(1)
        .map(|line| {
            let line = line.trim_end_matches(['\n', '\r']);
            let f: Vec<&str> = line.split(',').collect();
            if f.len() != 8 {
                return Err(bad(line));
            }
            let num = |s: &str| s.parse::<f64>().map_err(|_| bad(line));
            Ok(EvalRow {
                step: f[0].parse().map_err(|_| bad(line))?,
                scenario: f[1].to_string(),
                tasks: f[2].parse().map_err(|_| bad(line))?,
                rates: [num(f[3])?, num(f[4])?, num(f[5])?, num(f[6])?, num(f[7])?],
            })
        })
        .collect()
}

fn row_csv(r: &EvalRow) -> String {
    let rates: Vec<String> = r.rates.iter().map(|v| format!("{v}")).collect();
    format!("{},{},{},{}", r.step, r.scenario, r.tasks, rates.join(","))
}

/// Mean success over the rows (the scenarios of one checkpoint).
fn mean_success(rows: &[EvalRow]) -> f64 {
    rows.iter().map(|r| r.rates[0]).sum::<f64>() / rows.len().max(1) as f64
}

fn copy_tree(from: &Path, to: &Path) -> std::io::Result<()> {
    for entry in std::fs::read_dir(from)? {
        let entry = entry?;
        let target = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            std::fs::create_dir_all(&target)?;
            copy_tree(&entry.path(), &target)?;
        } else {
            std::fs::copy(entry.path(), &target)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(step: u64, success: [f64; 3]) -> Vec<EvalRow> {
        SCENARIOS
            .iter()
            .zip(success)
            .map(|(s, v)| EvalRow {
                step,
                scenario: s.name().to_string(),
                tasks: 10,
                rates: [v, 1.5, 0.0, 0.25, 100.0 - v],
            })
            .collect()
    }

    /// `best/` follows the highest mean success (not any one scenario's), ties keep the earlier,
    /// and the CSV reads back what was written.
    #[test]
    fn best_follows_the_mean_success_and_the_rows_read_back() {
        let dir = std::env::temp_dir().join(format!("eval-record-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join(AVERAGE_DIR)).unwrap();
        let mark = |name: &str| std::fs::write(dir.join(AVERAGE_DIR).join("mark"), name).unwrap();
        let best = || std::fs::read_to_string(dir.join(BEST_DIR).join("mark")).unwrap();
        let mut written = Vec::new();
        for (step, success, expected_best) in [
            (10, [10.0, 20.0, 30.0], "10"), // the first is the best so far
            (20, [50.0, 0.0, 0.0], "10"),   // mean 16.7: one scenario's gain is not enough
            (30, [20.0, 20.0, 20.0], "10"), // a tie keeps the earlier
            (40, [20.0, 20.0, 20.5], "40"),
        ] {
            mark(&step.to_string());
            let r = rows(step, success);
            record(&dir, &read(&dir).unwrap(), &r).unwrap();
            written.extend(r);
            assert_eq!(best(), expected_best, "after step {step}");
        }
        assert_eq!(
            read_evaluations(&dir.join(EVALUATIONS_FILE)).unwrap(),
            written
        );
        assert_eq!(read(&dir).unwrap().last().map(|r| r.step), Some(40));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
