//! The report: Markdown tables laid out like the paper's Tables 5–7, `results.json`, and the
//! PNGs, written atomically to the output directory.

use std::fmt::Write as _;
use std::path::Path;

use dual_arm_env::DualArmRobot;
use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::pick_place::{PICK_NAMES, PickPlaceCell, Stage};
use dual_arm_env::planners::EpisodeRecord;
use dual_arm_env::robot::ArmSide;
use dual_arm_env::sampler::TaskSampler;
use dual_arm_env::task::Task;
use serde::Serialize;

use super::results::{EvalResults, ScenarioResults, create_dir};
use super::{EvalError, EvalOptions, PlannerKind, PlannerSummary};

fn table_number(s: Scenario) -> &'static str {
    match s {
        Scenario::Random => "Table 5 — completely random tasks",
        Scenario::FixedOrientation => "Table 6 — random positions, fixed orientation",
        Scenario::CollisionProne => "Table 7 — collision-prone zone (|y| ≤ 0.20 m)",
        Scenario::MovingTarget => "Beyond the paper — moving targets",
        Scenario::PickPlace => "Beyond the paper — the pick-and-place cell (Fig. 5)",
    }
}

/// The pick-place table: cycles completed, their times, waits, deadlocks.
fn pick_place_table(md: &mut String, s: &ScenarioResults, env: &EnvConfig) {
    let p = &env.pick_place;
    let _ = writeln!(
        md,
        "Picks a, b, c {} m apart around {:?} m, places at y = ±{} m, tool down; approach and lift {} m above, {} s suction and release; {} s per round. Baselines take turns where the picks conflict (the left arm waits above its place area until the right has lifted); the learned planner gets no rule.\n",
        p.pick_spacing_m,
        p.pick_center_m,
        p.place_left_m[1],
        p.approach_height_m,
        p.dwell_s,
        p.time_limit_s
    );
    md.push_str("| Pick and place | Cycles completed | Conflicting picks: completed | Cycle time mean (s) | p95 (s) | Rounds free of self-collision | Deadlocks | Waits / round | Waited / round (s) | Replans / round | Deadline misses / round |\n");
    md.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
    for ((kind, _), m) in s.records.iter().zip(&s.summaries) {
        let Some(pp) = &m.pick_place else { continue };
        let r = &m.replanning_per_task;
        let _ = writeln!(
            md,
            "| {} | {:.1}% | {:.1}% ({} rounds) | {:.2} | {:.2} | {:.1}% | {} | {:.2} | {:.2} | {:.1} | {:.2} |",
            row_name(*kind, s.scenario),
            pp.cycles_completed_pct,
            pp.conflicting_completed_pct,
            pp.conflicting_rounds,
            pp.cycle_time_mean_s,
            pp.cycle_time_p95_s,
            pp.collision_free_pct,
            pp.deadlocks,
            pp.waits_per_round,
            pp.wait_s_per_round,
            r.replans,
            r.deadline_misses,
        );
    }
    md.push('\n');
    pick_pair_table(md, s);
}

/// The pick-place outcomes per pair of picks: the cell is the same in every round but for the
/// pair, so this is what the rounds are made of.
fn pick_pair_table(md: &mut String, s: &ScenarioResults) {
    md.push_str("| Per pair of picks (right / left) | Crossing | Rounds | Cycles completed | Rounds free of self-collision | Deadlocks | Cycle time right / left (s) |\n");
    md.push_str("|---|---|---|---|---|---|---|\n");
    let time = |t: Option<f64>| t.map_or_else(|| "–".to_string(), |t| format!("{t:.2}"));
    for ((kind, _), m) in s.records.iter().zip(&s.summaries) {
        let Some(pp) = &m.pick_place else { continue };
        for pair in &pp.pairs {
            let _ = writeln!(
                md,
                "| {}: {} / {} | {} | {} | {:.1}% | {:.1}% | {} | {} / {} |",
                row_name(*kind, s.scenario),
                PICK_NAMES[pair.picks[0]],
                PICK_NAMES[pair.picks[1]],
                if pair.conflicting { "yes" } else { "no" },
                pair.rounds,
                pair.cycles_completed_pct,
                pair.collision_free_pct,
                pair.deadlocks,
                time(pair.cycle_time_mean_s[0]),
                time(pair.cycle_time_mean_s[1]),
            );
        }
    }
    md.push('\n');
}

/// The moving-target table: tracking while the targets move, replanning's cost.
fn moving_target_table(md: &mut String, s: &ScenarioResults, env: &EnvConfig) {
    let m = &env.moving_target;
    let _ = writeln!(
        md,
        "Targets move for {} s at up to {} m/s and {} rad/s, then stop; success: both arms within the tolerances within {} s of the stop.\n",
        m.duration_s, m.speed_m_s, m.rate_rad_s, m.settle_s
    );
    md.push_str("| Moving targets | Position error mean (cm) | p95 (cm) | Orientation error mean (°) | p95 (°) | Replans / task | Deadline misses / task | Cycles waited / task |\n");
    md.push_str("|---|---|---|---|---|---|---|---|\n");
    for ((kind, _), m) in s.records.iter().zip(&s.summaries) {
        let t = m.tracking.as_ref();
        let r = &m.replanning_per_task;
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.1} |",
            row_name(*kind, s.scenario),
            opt(t.map(|t| 100.0 * t.position_mean_m), 2),
            opt(t.map(|t| 100.0 * t.position_p95_m), 2),
            opt(t.map(|t| t.angle_mean_rad.to_degrees()), 2),
            opt(t.map(|t| t.angle_p95_rad.to_degrees()), 2),
            r.replans,
            r.deadline_misses,
            r.wait_cycles,
        );
    }
    md.push('\n');
}

/// A planner's row label; RRT-Connect replans toward moving targets.
fn row_name(kind: PlannerKind, scenario: Scenario) -> &'static str {
    match (kind, scenario) {
        (PlannerKind::RrtConnect, Scenario::MovingTarget | Scenario::PickPlace) => {
            "RRT-Connect (replanned), rrt-connect"
        }
        _ => kind.table_name(),
    }
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".to_string(), |v| format!("{v:.digits$}"))
}

/// The Markdown tables of all scenarios.
pub fn markdown_tables(results: &EvalResults, options: &EvalOptions) -> String {
    let mut md = String::new();
    for s in &results.scenarios {
        let _ = writeln!(
            md,
            "### {} ({} tasks, seed {}, S = {}, {:?} mode, timeout {} cycles{})\n",
            table_number(s.scenario),
            s.tasks.len(),
            options.seed,
            options.range,
            results.env.mode,
            match s.scenario {
                Scenario::MovingTarget =>
                    results.env.moving_target.round_cycles(results.env.cycle_s),
                Scenario::PickPlace => results.env.pick_place.round_cycles(results.env.cycle_s),
                _ => results.env.max_steps,
            },
            if options.held_escape > 0.0 {
                format!(
                    ", held escape {} for tool-action planners",
                    options.held_escape
                )
            } else {
                String::new()
            }
        );
        md.push_str("| Method/Item | Success | Self-Collision | Joint Limit | Reach | Singularity | Time to target (s) | Tool path (m) | Plan (ms/task) | Compute (ms/cycle) |\n");
        md.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
        for ((kind, _), m) in s.records.iter().zip(&s.summaries) {
            let _ = writeln!(
                md,
                "| {} | {:.1}% | {:.1}% | {:.1}% | {:.1}% | {:.1}% | {} | {} | {:.2} | {:.4} |",
                row_name(*kind, s.scenario),
                m.success_pct,
                m.self_collision_pct,
                m.joint_limit_pct,
                m.reach_pct,
                m.singularity_pct,
                opt(m.mean_time_to_target_s, 2),
                opt(m.mean_path_length_m, 3),
                m.mean_plan_time_ms,
                m.mean_cycle_time_ms
            );
        }
        md.push('\n');
        md.push_str("| Per arm | Reached | Self-Collision | Joint Limit | Reach | Singularity | Authors' count: Self-Collision | Joint Limit | Reach | Singularity |\n");
        md.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
        for m in &s.summaries {
            let (a, b) = (&m.per_arm, &m.per_arm_authors);
            let _ = writeln!(
                md,
                "| {} | {:.1}% | {:.1}% | {:.1}% | {:.1}% | {:.1}% | {:.1}% | {:.1}% | {:.1}% | {:.1}% |",
                m.planner,
                m.arm_reached_pct,
                a.self_collision_pct,
                a.joint_limit_pct,
                a.reach_pct,
                a.singularity_pct,
                b.self_collision_pct,
                b.joint_limit_pct,
                b.reach_pct,
                b.singularity_pct
            );
        }
        md.push('\n');
        match s.scenario {
            Scenario::MovingTarget => moving_target_table(&mut md, s, &results.env),
            Scenario::PickPlace => pick_place_table(&mut md, s, &results.env),
            _ => {}
        }
    }
    md.push_str("Rates: share of tasks with at least one event of the kind. Time to target and tool path (per arm) over the successful tasks. Success: both tools within 0.01 m and quaternion distance 0.2 before the timeout; events never stop a task.\n");
    md.push_str("Per arm: share of arms (two per task) until each reached. Authors' count: as the authors' evaluation script (train/src/test_run.py) counts, per arm: self-collision, joint limit and reach on two consecutive cycles, singularity on a cycle after the first six that the arm outlives.\n");
    md
}

#[derive(Serialize)]
struct JsonScenario<'a> {
    scenario: &'static str,
    summaries: &'a [PlannerSummary],
    records: Vec<JsonRecords<'a>>,
}

#[derive(Serialize)]
struct JsonRecords<'a> {
    planner: &'static str,
    episodes: &'a [EpisodeRecord],
}

#[derive(Serialize)]
struct JsonResults<'a> {
    seed: u64,
    tasks: usize,
    range: f64,
    mode: dual_arm_env::config::SimMode,
    max_steps: usize,
    held_escape: f64,
    checkpoint: Option<String>,
    /// The agent folder `checkpoint` resolved to (a run's `average/checkpoint`, else its
    /// `checkpoint`).
    policy: Option<String>,
    scenarios: Vec<JsonScenario<'a>>,
}

/// Writes `bytes` to `path` durably ([`crate::durable::write_file`]).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), EvalError> {
    crate::durable::write_file(path, bytes).map_err(|source| EvalError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The task as its picture marks it (with moving targets, the targets where they stopped) and
/// the moving targets' positions cycle by cycle.
fn pictured_task(
    robot: &DualArmRobot,
    sampler: &TaskSampler,
    task: &Task,
) -> (Task, Option<[Vec<[f64; 3]>; 2]>) {
    if let (Scenario::PickPlace, Some(cell)) = (sampler.scenario(), sampler.pick_place_cell()) {
        return pick_place_picture(cell, task);
    }
    let Some(path) = (sampler.scenario() == Scenario::MovingTarget)
        .then(|| sampler.target_path(robot, task))
        .flatten()
    else {
        return (*task, None);
    };
    let trace = |i: usize| -> Vec<[f64; 3]> {
        (0..=path.moving_cycles())
            .map(|k| path.at(k)[i].tool.translation.vector.into())
            .collect()
    };
    let [r, l] = path.at(usize::MAX);
    let mut task = *task;
    (task.right.target_tool, task.right.target_joints) = (r.tool, r.joints);
    (task.left.target_tool, task.left.target_joints) = (l.tool, l.joints);
    (task, Some([trace(0), trace(1)]))
}

/// A pick-place round as its picture marks it: the crosses at the picks, each arm's poses in
/// their order as its path.
fn pick_place_picture(cell: &PickPlaceCell, task: &Task) -> (Task, Option<[Vec<[f64; 3]>; 2]>) {
    let Some(picks) = cell.picks_of(task) else {
        return (*task, None);
    };
    let poses = |side: ArmSide, i: usize| -> Vec<[f64; 3]> {
        cell.path(side, picks[i])
            .iter()
            .map(|p| p.tool.translation.vector.into())
            .collect()
    };
    let mut marked = *task;
    for (arm, side, i) in [
        (&mut marked.right, ArmSide::Right, 0),
        (&mut marked.left, ArmSide::Left, 1),
    ] {
        let pick = cell
            .pose(side, picks[i], Stage::Descend)
            .expect("a pose stage");
        (arm.target_tool, arm.target_joints) = (pick.tool, pick.joints);
    }
    (
        marked,
        Some([poses(ArmSide::Right, 0), poses(ArmSide::Left, 1)]),
    )
}

/// Prints nothing; writes results.md, results.json, rates.png and the trajectory pictures.
pub fn write_results(
    dir: &Path,
    options: &EvalOptions,
    results: &EvalResults,
    robot: &DualArmRobot,
) -> Result<(), EvalError> {
    create_dir(dir)?;
    write_atomic(
        &dir.join("results.md"),
        markdown_tables(results, options).as_bytes(),
    )?;
    let json = JsonResults {
        seed: options.seed,
        tasks: options.tasks,
        range: options.range,
        mode: results.env.mode,
        max_steps: results.env.max_steps,
        held_escape: options.held_escape,
        checkpoint: options.checkpoint.as_ref().map(|p| p.display().to_string()),
        policy: options
            .checkpoint
            .as_deref()
            .and_then(|p| super::resolve_checkpoint(p).ok())
            .map(|p| p.display().to_string()),
        scenarios: results
            .scenarios
            .iter()
            .map(|s| JsonScenario {
                scenario: s.scenario.name(),
                summaries: &s.summaries,
                records: s
                    .records
                    .iter()
                    .map(|(k, r)| JsonRecords {
                        planner: k.name(),
                        episodes: r,
                    })
                    .collect(),
            })
            .collect(),
    };
    let text = serde_json::to_string_pretty(&json).expect("results serialise");
    write_atomic(&dir.join("results.json"), text.as_bytes())?;
    super::plots::write_rate_chart(&dir.join("rates.png"), &results.scenarios)?;
    for s in &results.scenarios {
        if !s
            .records
            .iter()
            .flat_map(|(_, rs)| rs)
            .any(|r| r.trajectory.is_some())
        {
            continue;
        }
        // One sampler per scenario: in pick-place it holds the cell (IK over every pose). Its
        // tasks were drawn from the same config, so it builds.
        let sampler = TaskSampler::new(robot, &results.env, s.scenario)?;
        for (kind, records) in &s.records {
            for r in records.iter().filter(|r| r.trajectory.is_some()) {
                let name = format!(
                    "trajectory_{}_{}_{}.png",
                    s.scenario.name(),
                    kind.name(),
                    r.task_index
                );
                let (task, moving) = pictured_task(robot, &sampler, &s.tasks[r.task_index]);
                super::plots::write_trajectory_picture(
                    &dir.join(name),
                    robot,
                    r,
                    &task,
                    moving.as_ref(),
                )?;
            }
        }
    }
    Ok(())
}
