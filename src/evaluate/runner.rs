//! Runs each planner on each scenario's task list: the list is drawn once per scenario from the
//! seed, tasks run in parallel (rayon), each in its own environment, so results do not depend on
//! the thread count.

use std::sync::Arc;

use dual_arm_env::DualArmRobot;
use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::planners::{
    ArmAnglePath, EpisodeOptions, EpisodeRecord, JointLinear, Planner, RrtConfig, RrtConnect,
    RrtReplan, WorkspaceLinear, run_episode, sample_tasks,
};
use dual_arm_env::sampler::TaskSampler;
use dual_arm_env::vec_env::env_seed;
use rayon::prelude::*;

use super::results::{EvalResults, ScenarioResults};
use super::{
    EvalError, EvalOptions, HeldEscape, PlannerKind, PlannerSummary, SacPlanner, resolve_checkpoint,
};
use crate::train::TrainConfig;

/// One scenario's task list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskListSpec {
    /// The scenario.
    pub scenario: Scenario,
    /// Tasks.
    pub tasks: usize,
    /// Seed of the list (and of RRT-Connect).
    pub seed: u64,
    /// Eq. 25's S of the list (1 in the paper's text).
    pub range: f64,
    /// Records of the first this many tasks keep their trajectories.
    pub trajectory_tasks: usize,
    /// Planners that issue tool actions (`sac`, `workspace-linear`, `workspace-linear-held`): probability that an arm
    /// held in its last cycle acts at random
    /// ([`HeldEscape`]); 0 leaves them as they are.
    pub held_escape: f64,
}

/// Runs `planners` on the task list of `spec` (final tolerances).
pub fn evaluate_scenario(
    robot: &Arc<DualArmRobot>,
    env: &EnvConfig,
    spec: TaskListSpec,
    planners: &[PlannerKind],
    sac: Option<&SacPlanner>,
) -> Result<ScenarioResults, EvalError> {
    let TaskListSpec {
        scenario,
        tasks: n,
        seed,
        range,
        trajectory_tasks,
        held_escape,
    } = spec;
    let sampler = TaskSampler::new(robot, env, scenario)?;
    let tasks = sample_tasks(robot, &sampler, range, n, seed)?;
    let curriculum = Curriculum::final_values(env.curriculum);
    // The env's own first task is never used: `run_episode` starts the given one (moving
    // targets need the scenario to move them).
    let env_cfg = EnvConfig {
        scenario: match scenario {
            Scenario::MovingTarget | Scenario::PickPlace => scenario,
            _ => Scenario::Random,
        },
        ..env.clone()
    };
    let mut planner_records = Vec::new();
    for &kind in planners {
        let records = tasks
            .par_iter()
            .enumerate()
            .map(|(i, task)| -> Result<EpisodeRecord, EvalError> {
                let mut env = DualArmEnv::new(Arc::clone(robot), &env_cfg, 0, 1.0)?;
                let mut planner: Box<dyn Planner> = match kind {
                    PlannerKind::JointLinear => Box::new(JointLinear),
                    PlannerKind::WorkspaceLinear => Box::new(WorkspaceLinear::default()),
                    PlannerKind::WorkspaceLinearHeld => Box::new(WorkspaceLinear {
                        arm_angle: ArmAnglePath::Held,
                    }),
                    PlannerKind::RrtConnect => {
                        let config = RrtConfig {
                            seed,
                            ..RrtConfig::default()
                        };
                        match scenario {
                            // Targets that change while the arms act: replanned.
                            Scenario::MovingTarget | Scenario::PickPlace => {
                                Box::new(RrtReplan::new(config, &curriculum))
                            }
                            _ => Box::new(RrtConnect::new(config)),
                        }
                    }
                    PlannerKind::Sac => Box::new(sac.ok_or(EvalError::MissingCheckpoint)?.clone()),
                    PlannerKind::SacTurns => Box::new(
                        sac.ok_or(EvalError::MissingCheckpoint)?
                            .clone()
                            .taking_turns(),
                    ),
                };
                if held_escape > 0.0 {
                    planner = Box::new(HeldEscape::new(planner, held_escape, env_seed(seed, i)));
                }
                let options = EpisodeOptions {
                    record_trajectory: i < trajectory_tasks,
                };
                Ok(run_episode(
                    &mut env,
                    task,
                    i,
                    planner.as_mut(),
                    &curriculum,
                    options,
                )?)
            })
            .collect::<Result<Vec<_>, _>>()?;
        planner_records.push((kind, records));
    }
    Ok(ScenarioResults {
        scenario,
        tasks,
        summaries: planner_records
            .iter()
            .map(|(k, r)| PlannerSummary::from_records(k.name(), r))
            .collect(),
        records: planner_records,
    })
}

/// The config an evaluation uses: the checkpoint's saved one, else `options.config`.
fn load_config(
    options: &EvalOptions,
) -> Result<(TrainConfig, Option<std::path::PathBuf>), EvalError> {
    match &options.checkpoint {
        Some(dir) => {
            let ckpt = resolve_checkpoint(dir)?;
            Ok((TrainConfig::load(&ckpt.join("config.toml"))?, Some(ckpt)))
        }
        None => Ok((TrainConfig::load(&options.config)?, None)),
    }
}

/// Runs the whole evaluation and writes results.md, results.json and the PNGs to
/// `options.out_dir`.
pub fn evaluate(options: &EvalOptions) -> Result<EvalResults, EvalError> {
    if !(0.0..=1.0).contains(&options.held_escape) {
        return Err(EvalError::HeldEscape(options.held_escape));
    }
    if !(options.range > 0.0 && options.range <= 1.0) {
        return Err(EvalError::Range(options.range));
    }
    let (config, ckpt) = load_config(options)?;
    let mut env = config.env.clone();
    if let Some(mode) = options.mode {
        env.mode = mode;
    }
    if let Some(max_steps) = options.max_steps {
        env.max_steps = max_steps;
    }
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map)?);
    let sac = if options.planners.iter().any(|p| p.is_learned()) {
        let dir = ckpt.as_deref().ok_or(EvalError::MissingCheckpoint)?;
        let planner = SacPlanner::load(dir, &config)?;
        let obs_dim = dual_arm_env::observation::ObservationSpec::new(env.observation).dim();
        if planner.obs_dim() != obs_dim {
            return Err(EvalError::Checkpoint {
                path: dir.to_path_buf(),
                message: format!(
                    "policy takes {} observations, the config's env gives {obs_dim}",
                    planner.obs_dim()
                ),
            });
        }
        Some(planner)
    } else {
        None
    };
    let scenarios = options
        .scenarios
        .iter()
        .map(|&scenario| {
            let spec = TaskListSpec {
                scenario,
                tasks: options.tasks,
                seed: options.seed,
                range: options.range,
                trajectory_tasks: options.plot_tasks,
                held_escape: options.held_escape,
            };
            evaluate_scenario(&robot, &env, spec, &options.planners, sac.as_ref())
        })
        .collect::<Result<Vec<_>, _>>()?;
    let results = EvalResults { env, scenarios };
    super::report::write_results(&options.out_dir, options, &results, &robot)?;
    Ok(results)
}
