//! `evaluate`: runs the paper's test scenarios for the learned planner and the baselines on the
//! same seeded task lists and prints Tables 5–7 (also written to `--out`).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, ValueEnum};
use dual_arm_env::config::{Scenario, SimMode};
use dual_arm_sac::evaluate::{EvalOptions, PlannerKind, evaluate, markdown_tables};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum PlannerArg {
    Sac,
    /// The learned planner with the pick-place cell's turn-taking rule.
    SacTurns,
    JointLinear,
    WorkspaceLinear,
    WorkspaceLinearHeld,
    RrtConnect,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ScenarioArg {
    Random,
    FixedOrientation,
    CollisionProne,
    /// Beyond the paper: targets that move while the planner acts (not part of `all`).
    MovingTarget,
    /// Beyond the paper: the paper's pick-and-place cell (Fig. 5) in simulation (not part of `all`).
    PickPlace,
    /// Tables 5–7.
    All,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModeArg {
    Kinematic,
    Dynamic,
}

/// Evaluate planners on the paper's test scenarios (Tables 5–7).
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Planners (comma-separated or repeated).
    #[arg(long, value_delimiter = ',', required = true)]
    planner: Vec<PlannerArg>,
    /// Run directory of `train`: its average policy (average/), else its latest checkpoint; give
    /// RUN/checkpoint for the latest raw policy. Required for `sac`.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Scenarios (comma-separated or repeated, or `all`).
    #[arg(long, value_delimiter = ',', default_value = "all")]
    scenario: Vec<ScenarioArg>,
    /// Tasks per scenario.
    #[arg(long, default_value_t = 1000)]
    tasks: usize,
    /// Seed of the task lists.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Eq. 25's S of the task lists (1 as in the paper's text; the authors' evaluation script
    /// drew at 0.7).
    #[arg(long, default_value_t = 1.0)]
    range: f64,
    /// Simulation mode (default: the config's).
    #[arg(long)]
    mode: Option<ModeArg>,
    /// Timeout per task in 8 ms cycles (default: the config's env.max_steps).
    #[arg(long)]
    max_steps: Option<usize>,
    /// Config for the robot and environment when there is no checkpoint.
    #[arg(long, default_value = "configs/default.toml")]
    config: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "evaluation")]
    out: PathBuf,
    /// Tasks per scenario and planner drawn as trajectory pictures.
    #[arg(long, default_value_t = 2)]
    plot_tasks: usize,
    /// Planners that issue tool actions (sac, workspace-linear, workspace-linear-held): probability that an arm the
    /// safety layer held in its last cycle acts uniformly at random (0 = off).
    #[arg(long, default_value_t = 0.0)]
    held_escape: f64,
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {}", dual_arm_env::report::error_chain(e.as_ref()));
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let args = Args::parse();
    let mut planners = Vec::new();
    for p in &args.planner {
        let kind = match p {
            PlannerArg::Sac => PlannerKind::Sac,
            PlannerArg::SacTurns => PlannerKind::SacTurns,
            PlannerArg::JointLinear => PlannerKind::JointLinear,
            PlannerArg::WorkspaceLinear => PlannerKind::WorkspaceLinear,
            PlannerArg::WorkspaceLinearHeld => PlannerKind::WorkspaceLinearHeld,
            PlannerArg::RrtConnect => PlannerKind::RrtConnect,
        };
        if !planners.contains(&kind) {
            planners.push(kind);
        }
    }
    let mut scenarios = Vec::new();
    for s in &args.scenario {
        let list: &[Scenario] = match s {
            ScenarioArg::Random => &[Scenario::Random],
            ScenarioArg::FixedOrientation => &[Scenario::FixedOrientation],
            ScenarioArg::CollisionProne => &[Scenario::CollisionProne],
            ScenarioArg::MovingTarget => &[Scenario::MovingTarget],
            ScenarioArg::PickPlace => &[Scenario::PickPlace],
            ScenarioArg::All => &[
                Scenario::Random,
                Scenario::FixedOrientation,
                Scenario::CollisionProne,
            ],
        };
        for s in list {
            if !scenarios.contains(s) {
                scenarios.push(*s);
            }
        }
    }
    if planners.iter().any(|p| p.is_learned()) && args.checkpoint.is_none() {
        anyhow::bail!("--planner sac and sac-turns need --checkpoint RUN_DIR");
    }
    let options = EvalOptions {
        planners,
        checkpoint: args.checkpoint,
        config: args.config,
        scenarios,
        tasks: args.tasks,
        seed: args.seed,
        range: args.range,
        mode: args.mode.map(|m| match m {
            ModeArg::Kinematic => SimMode::Kinematic,
            ModeArg::Dynamic => SimMode::Dynamic,
        }),
        max_steps: args.max_steps,
        out_dir: args.out,
        plot_tasks: args.plot_tasks,
        held_escape: args.held_escape,
    };
    if let Some(dir) = &options.checkpoint
        && let Ok(policy) = dual_arm_sac::evaluate::resolve_checkpoint(dir)
    {
        // Which of a run's policies: its average, else its latest checkpoint.
        eprintln!("sac policy: {}", policy.display());
    }
    let started = Instant::now();
    let results = evaluate(&options).context("evaluation failed")?;
    print!("{}", markdown_tables(&results, &options));
    println!(
        "\n{} scenario(s) × {} planner(s) × {} tasks in {:.1} s; results in {}",
        options.scenarios.len(),
        options.planners.len(),
        options.tasks,
        started.elapsed().as_secs_f64(),
        options.out_dir.display()
    );
    Ok(())
}
