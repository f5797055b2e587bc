//! The training loop (§II-D): N environments stepped in parallel, both agents acting, each
//! environment's transitions into its own buffer, warm-up with random actions, gradient steps
//! at the configured ratio, the curriculum advancing on completed rounds, metrics, plots and
//! atomic checkpoints; `--resume` continues exactly.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use dual_arm_env::env::StepResult;
use dual_arm_env::hindsight::{ArmTransitionPoses, ToolPose};
use dual_arm_env::observation::ObservationSpec;
use dual_arm_env::vec_env::VecEnv;
use dual_arm_env::{ArmSide, DualArmRobot};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::checkpoint::{self, IntervalProgress, LoopState, RunCheckpointError};
use super::config::TrainConfig;
use super::hindsight::Relabelling;
use super::metrics::{IntervalRow, MetricsLog, RoundRecord};
use super::plots::{PlotError, write_learning_curves};
use super::tensorboard::EventWriter;
use crate::robot_files::{ROLE_MAP_FILE, URDF_FILE, robot_files};
use crate::sac::{AgentError, ConfigError, DualAgents, UpdateStats};

/// Name of the checkpoint folder inside a run directory.
pub const CHECKPOINT_DIR: &str = "checkpoint";
/// Name of the folder inside a run directory that holds its copy of the robot.
pub const ROBOT_DIR: &str = "robot";
/// Name of the learning-curve plot inside a run directory.
pub const PLOT_FILE: &str = "learning_curves.png";

/// How to run (the CLI's choices).
#[derive(Clone, Debug)]
pub struct TrainOptions {
    /// Run directory (created).
    pub run_dir: PathBuf,
    /// Continue from `run_dir/checkpoint` instead of starting fresh.
    pub resume: bool,
    /// Draw the progress bar (off in tests and when stderr is not a terminal).
    pub progress: bool,
    /// Set to stop at the next step with a checkpoint (Ctrl-C).
    pub stop: Option<Arc<AtomicBool>>,
}

/// Called by the loop; tests use it to inject faults.
pub trait TrainHooks {
    /// Before each round of gradient steps.
    fn before_updates(&mut self, _step: u64, _agents: &mut DualAgents) {}
}

/// No hooks.
pub struct NoHooks;
impl TrainHooks for NoHooks {}

/// Why training stopped early.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The robot does not load.
    #[error("robot: {0}")]
    Robot(#[from] dual_arm_env::RobotError),
    /// The environment failed.
    #[error("environment: {0}")]
    Env(#[from] dual_arm_env::env::EnvError),
    /// The SAC config is invalid.
    #[error("sac config: {0}")]
    Config(#[from] ConfigError),
    /// A gradient step failed, e.g. a loss turned NaN; the last checkpoint was left as it was.
    #[error(
        "{arm} agent at step {step}: {source}; training stopped, the last good checkpoint is in {checkpoint}"
    )]
    Update {
        /// Which agent.
        arm: ArmSide,
        /// Vector step.
        step: u64,
        /// The failure.
        source: AgentError,
        /// Where the last good checkpoint is.
        checkpoint: PathBuf,
    },
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] RunCheckpointError),
    /// A log file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// `--resume` on a run with another config.
    #[error("resume {run_dir}: {message}")]
    Resume {
        /// The run.
        run_dir: PathBuf,
        /// What differs.
        message: String,
    },
}

/// Where a run ended.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainSummary {
    /// Vector steps done.
    pub steps: u64,
    /// Rounds finished.
    pub rounds: u64,
    /// Gradient steps per agent.
    pub updates: u64,
    /// The last metrics row.
    pub last: IntervalRow,
    /// Stopped by the stop flag before `total_steps`.
    pub interrupted: bool,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |source| TrainError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Seeds of the run's RNGs, derived from the run seed by fixed offsets.
struct Seeds {
    envs: u64,
    weights: u64,
    actions: u64,
    updates: [u64; 2],
}

impl Seeds {
    fn new(seed: u64) -> Self {
        Self {
            envs: seed,
            weights: seed.wrapping_add(1_000),
            actions: seed.wrapping_add(2_000),
            updates: [seed.wrapping_add(3_000), seed.wrapping_add(3_001)],
        }
    }
}

struct Buffers {
    obs: [Vec<f32>; 2],
    actions: [Vec<f32>; 2],
    pairs: Vec<[[f32; 8]; 2]>,
}

/// Trains both agents with `config` as `options` say.
pub fn train(
    config: &TrainConfig,
    options: &TrainOptions,
    hooks: &mut dyn TrainHooks,
) -> Result<TrainSummary, TrainError> {
    let run_dir = &options.run_dir;
    std::fs::create_dir_all(run_dir).map_err(io_error(run_dir))?;
    let checkpoint_dir = run_dir.join(CHECKPOINT_DIR);
    // A fresh run trains with its own copy of the robot, so that the run can move.
    let effective = if options.resume {
        resumed_config(config, &checkpoint_dir, run_dir)?
    } else {
        with_robot_copy(config, run_dir)?
    };
    let config = &effective;
    let config_toml = saved_config_toml(config, run_dir, &checkpoint_dir);
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map)?);
    let env_cfg = &config.env;
    let sac_cfg = &config.sac;
    let t = &config.train;
    let seeds = Seeds::new(t.seed);

    let mut venv = VecEnv::new(Arc::clone(&robot), env_cfg, seeds.envs)?;
    let (mut agents, mut state) = if options.resume {
        let (agents, state) = checkpoint::load(&checkpoint_dir, sac_cfg)?;
        if state.envs.len() != venv.len() {
            return Err(TrainError::Resume {
                run_dir: run_dir.clone(),
                message: format!(
                    "checkpoint has {} environments, config {}",
                    state.envs.len(),
                    venv.len()
                ),
            });
        }
        for (env, snap) in venv.envs_mut().iter_mut().zip(&state.envs) {
            env.restore(snap);
        }
        venv.set_curriculum(state.curriculum);
        (agents, state)
    } else {
        let agents = DualAgents::new(sac_cfg, seeds.weights)?;
        let state = LoopState::new(
            *venv.curriculum(),
            venv.envs().iter().map(|e| e.snapshot()).collect(),
            ChaCha8Rng::seed_from_u64(seeds.actions),
            seeds.updates.map(ChaCha8Rng::seed_from_u64),
        );
        std::fs::write(
            run_dir.join("config.toml"),
            saved_config_toml(config, run_dir, run_dir),
        )
        .map_err(io_error(run_dir))?;
        (agents, state)
    };

    if options.resume {
        // Rows written after the checkpoint (a run killed between checkpoints) would be written
        // again by the resumed run: drop them.
        for name in ["metrics.csv", "rounds.csv"] {
            super::metrics::truncate_after_step(&run_dir.join(name), state.step)
                .map_err(io_error(run_dir))?;
        }
    }
    let mut log = MetricsLog::open(
        run_dir,
        t.recent_rounds,
        options.resume,
        state.recent_rounds.clone(),
    )
    .map_err(io_error(run_dir))?;
    let mut events = EventWriter::open(run_dir, options.resume).map_err(io_error(run_dir))?;
    let mut history = if options.resume {
        super::metrics::read_metrics(&run_dir.join("metrics.csv")).unwrap_or_default()
    } else {
        Vec::new()
    };

    let spec = ObservationSpec::new(env_cfg.observation);
    let dim = spec.dim();
    let n = venv.len();
    if state.hindsight.len() != n {
        state.hindsight = vec![Default::default(); n];
    }
    // The tool poses before each cycle, for hindsight relabelling (read from the environments).
    let mut tools_before = vec![[ToolPose::default(); 2]; n];
    let mut buf = Buffers {
        obs: [vec![0.0; n * dim], vec![0.0; n * dim]],
        actions: [vec![0.0; n * 8], vec![0.0; n * 8]],
        pairs: vec![[[0.0; 8]; 2]; n],
    };

    let bar = if options.progress {
        ProgressBar::with_draw_target(Some(t.total_steps), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} steps {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_position(state.step);

    let session_start = Instant::now();
    let wall_before = state.wall_s;
    let mut interval_start = (Instant::now(), state.step, agents.right.updates());
    let mut last_row = history.last().cloned().unwrap_or_default();
    let mut interrupted = false;

    while state.step < t.total_steps {
        if options
            .stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
        {
            interrupted = true;
            break;
        }
        // Observations before the step (the next round's, after a reset).
        for (i, env) in venv.envs().iter().enumerate() {
            for (a, side) in ArmSide::BOTH.into_iter().enumerate() {
                buf.obs[a][i * dim..(i + 1) * dim].copy_from_slice(env.observation(side));
            }
        }
        let warm = state.step < t.warmup_steps;
        for (a, agent) in [&agents.right, &agents.left].into_iter().enumerate() {
            if warm {
                buf.actions[a]
                    .iter_mut()
                    .for_each(|v| *v = state.rng_actions.random_range(-1.0..=1.0));
            } else {
                agent.act_batch_into(
                    &buf.obs[a],
                    false,
                    &mut state.rng_actions,
                    &mut buf.actions[a],
                );
            }
        }
        for (i, pair) in buf.pairs.iter_mut().enumerate() {
            for (a, action) in pair.iter_mut().enumerate() {
                action.copy_from_slice(&buf.actions[a][i * 8..(i + 1) * 8]);
            }
        }
        if t.hindsight_relabels > 0 {
            for (before, env) in tools_before.iter_mut().zip(venv.envs()) {
                *before = [env.tool_pose(ArmSide::Right), env.tool_pose(ArmSide::Left)];
            }
        }
        let curriculum = *venv.curriculum();
        let relabelling = ArmSide::BOTH.map(|side| Relabelling {
            relabels: t.hindsight_relabels,
            arm: robot.arm(side),
            spec: &spec,
            env: env_cfg,
            curriculum: &curriculum,
        });
        let results = venv.step(&buf.pairs)?;
        state.step += 1;
        for (i, r) in results.iter().enumerate() {
            let Some(r) = r else { continue };
            let obs = [&buf.obs[0], &buf.obs[1]].map(|o| &o[i * dim..(i + 1) * dim]);
            record_step(
                &mut agents,
                &mut state,
                i,
                (obs, &buf.pairs[i]),
                r,
                (&relabelling, &tools_before[i]),
                &mut log,
            )
            .map_err(io_error(run_dir))?;
        }

        if !warm && state.step % t.update_every == 0 {
            hooks.before_updates(state.step, &mut agents);
            for _ in 0..t.updates_per_round {
                let [rng_r, rng_l] = &mut state.rng_updates;
                let (right, left) = agents.update_both(rng_r, rng_l);
                for (a, (side, result)) in [(ArmSide::Right, right), (ArmSide::Left, left)]
                    .into_iter()
                    .enumerate()
                {
                    let stats: UpdateStats = result.map_err(|source| TrainError::Update {
                        arm: side,
                        step: state.step,
                        source,
                        checkpoint: checkpoint_dir.clone(),
                    })?;
                    state.interval.losses[a].add(&stats);
                }
            }
        }

        if state.step % t.log_every == 0 || state.step == t.total_steps {
            let now = Instant::now();
            let dt = now.duration_since(interval_start.0).as_secs_f64().max(1e-9);
            let updates = agents.right.updates();
            let i = &state.interval;
            let row = IntervalRow {
                step: state.step,
                transitions: state.transitions,
                rounds: state.rounds,
                updates,
                wall_s: wall_before + session_start.elapsed().as_secs_f64(),
                env_steps_per_s: ((state.step - interval_start.1) * n as u64) as f64 / dt,
                updates_per_s: (updates - interval_start.2) as f64 / dt,
                recent: log.recent_rates(),
                curriculum: {
                    let c = venv.curriculum();
                    [c.pos_tolerance_m, c.quat_tolerance, c.range]
                },
                losses: [i.losses[0].mean(), i.losses[1].mean()],
                mean_reward: [0, 1].map(|a| i.reward_sum[a] / i.active_cycles[a].max(1) as f64),
            };
            log.interval(&row).map_err(io_error(run_dir))?;
            write_scalars(&mut events, &row).map_err(io_error(run_dir))?;
            // Flushed each interval so that `tail -f metrics.csv` and TensorBoard follow the run.
            log.flush().map_err(io_error(run_dir))?;
            events.flush().map_err(io_error(run_dir))?;
            bar.set_position(state.step);
            bar.set_message(format!(
                "{:.0} env steps/s, {:.1} upd/s | success {:.2} coll {:.2} lim {:.2} reach {:.2} sing {:.2} | tol {:.3} m {:.2} S {:.2}",
                row.env_steps_per_s,
                row.updates_per_s,
                row.recent.success,
                row.recent.self_collision,
                row.recent.joint_limit,
                row.recent.reach,
                row.recent.singularity,
                row.curriculum[0],
                row.curriculum[1],
                row.curriculum[2],
            ));
            history.push(row.clone());
            last_row = row;
            state.interval = IntervalProgress::default();
            interval_start = (now, state.step, updates);
        }

        // The last checkpoint is written after the loop, whatever ended it.
        if state.step % t.checkpoint_every == 0 && state.step < t.total_steps {
            persist(
                run_dir,
                &agents,
                &mut state,
                &venv,
                &mut log,
                &mut events,
                &history,
                &config_toml,
                (wall_before, session_start),
            )?;
        }
    }

    persist(
        run_dir,
        &agents,
        &mut state,
        &venv,
        &mut log,
        &mut events,
        &history,
        &config_toml,
        (wall_before, session_start),
    )?;
    bar.finish_and_clear();
    Ok(TrainSummary {
        steps: state.step,
        rounds: state.rounds,
        updates: agents.right.updates(),
        last: last_row,
        interrupted,
    })
}

/// The config a resumed run continues with: the one its checkpoint saved, with `config`'s step
/// budget, the only thing that may change. The robot is the checkpoint's (a fresh run's own copy),
/// whatever `config` names.
fn resumed_config(
    config: &TrainConfig,
    checkpoint_dir: &Path,
    run_dir: &Path,
) -> Result<TrainConfig, TrainError> {
    let path = checkpoint_dir.join("config.toml");
    let text = std::fs::read_to_string(&path).map_err(io_error(&path))?;
    let differs = |message: String| TrainError::Resume {
        run_dir: run_dir.to_path_buf(),
        message,
    };
    let mut saved = TrainConfig::from_toml_str(&text, &path).map_err(|e| differs(e.to_string()))?;
    saved.train.total_steps = config.train.total_steps;
    let mut given = config.clone();
    given.robot = saved.robot.clone();
    if given != saved {
        return Err(differs(
            "the config differs from the one the run was started with (see checkpoint/config.toml)"
                .into(),
        ));
    }
    Ok(saved)
}

/// `config` with its robot copied into `run_dir/robot/` (role map and URDF) and `robot.role_map`
/// pointing at the copy.
fn with_robot_copy(config: &TrainConfig, run_dir: &Path) -> Result<TrainConfig, TrainError> {
    let dir = run_dir.join(ROBOT_DIR);
    let (urdf, role_map) =
        robot_files(&config.robot.role_map, "run").map_err(|e| TrainError::Io {
            path: e.path,
            source: std::io::Error::other(e.message),
        })?;
    std::fs::create_dir_all(&dir).map_err(io_error(&dir))?;
    for (name, bytes) in [(URDF_FILE, urdf), (ROLE_MAP_FILE, role_map.into_bytes())] {
        let path = dir.join(name);
        std::fs::write(&path, bytes).map_err(io_error(&path))?;
    }
    let path = dir.join(ROLE_MAP_FILE);
    let mut copy = config.clone();
    copy.robot.role_map = std::fs::canonicalize(&path).map_err(io_error(&path))?;
    Ok(copy)
}

/// The resolved config as saved in `folder` (the run directory or its checkpoint): a role map
/// inside the run's robot copy is written relative to `folder`, so the saved config resolves
/// wherever the run directory goes; any other stays absolute (runs from before the copy).
fn saved_config_toml(config: &TrainConfig, run_dir: &Path, folder: &Path) -> String {
    let robot_dir = std::fs::canonicalize(run_dir.join(ROBOT_DIR)).ok();
    match robot_dir.and_then(|d| {
        config
            .robot
            .role_map
            .strip_prefix(d)
            .ok()
            .map(Path::to_path_buf)
    }) {
        Some(inside) => {
            let up = if folder == run_dir {
                PathBuf::new()
            } else {
                PathBuf::from("..")
            };
            let mut relative = config.clone();
            relative.robot.role_map = up.join(ROBOT_DIR).join(inside);
            relative.to_toml()
        }
        None => config.to_toml(),
    }
}

/// Stores environment `i`'s transitions — from `obs` (right, left) with `actions` — and, where an
/// arm's part of the round ended, their hindsight copies (`how`, per arm, with the tool poses
/// before the cycle); closes the round when it ended.
fn record_step(
    agents: &mut DualAgents,
    state: &mut LoopState,
    i: usize,
    (obs, actions): ([&[f32]; 2], &[[f32; 8]; 2]),
    r: &StepResult,
    (how, tools_before): (&[Relabelling; 2], &[ToolPose; 2]),
    log: &mut MetricsLog,
) -> std::io::Result<()> {
    let progress = &mut state.rounds_in_progress[i];
    for (a, (agent, step)) in [(&mut agents.right, &r.right), (&mut agents.left, &r.left)]
        .into_iter()
        .enumerate()
    {
        progress.events[a].merge(&step.events);
        progress.reached[a] |= step.terminated;
        if !step.active {
            continue;
        }
        progress.reward_sum[a] += f64::from(step.reward);
        state.interval.reward_sum[a] += f64::from(step.reward);
        state.interval.active_cycles[a] += 1;
        let next_obs = &step.observation[..obs[a].len()];
        // Observations are finite by construction; a failure here is a bug worth stopping for.
        agent
            .replay_mut()
            .push(
                i,
                obs[a],
                &actions[a],
                step.reward,
                next_obs,
                step.terminated,
                step.truncated,
            )
            .map_err(std::io::Error::other)?;
        state.transitions[a] += 1;
        if how[a].relabels == 0 {
            continue;
        }
        let episode = &mut state.hindsight[i][a];
        episode.push(
            obs[a],
            &actions[a],
            next_obs,
            step.truncated,
            ArmTransitionPoses {
                before: tools_before[a],
                after: step.tool,
                joints_after: step.joints_rad,
                event: step.events.any(),
            },
        );
        if step.terminated || step.truncated || r.round_ended {
            episode
                .relabel_into(&how[a], &mut state.rng_actions, agent.replay_mut(), i)
                .map_err(std::io::Error::other)?;
        }
    }
    if r.round_ended {
        let progress = std::mem::take(&mut state.rounds_in_progress[i]);
        state.rounds += 1;
        log.round(RoundRecord {
            step: state.step,
            env_index: i,
            cycles: r.cycle_in_round,
            success: r.round_succeeded,
            events: progress.events,
            reward_sum: progress.reward_sum,
            reached: progress.reached,
        })?;
    }
    Ok(())
}

/// Checkpoint, flushed logs and the learning-curve plot: everything a run leaves on disk.
#[allow(clippy::too_many_arguments)]
fn persist(
    run_dir: &Path,
    agents: &DualAgents,
    state: &mut LoopState,
    venv: &VecEnv,
    log: &mut MetricsLog,
    events: &mut EventWriter,
    history: &[IntervalRow],
    config_toml: &str,
    (wall_before, session_start): (f64, Instant),
) -> Result<(), TrainError> {
    write_checkpoint(
        &run_dir.join(CHECKPOINT_DIR),
        agents,
        state,
        venv,
        log,
        config_toml,
        wall_before,
        session_start,
    )?;
    super::policies::keep_snapshot(run_dir, state.step).map_err(io_error(run_dir))?;
    log.flush().map_err(io_error(run_dir))?;
    events.flush().map_err(io_error(run_dir))?;
    write_learning_curves(&run_dir.join(PLOT_FILE), history)?;
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn write_checkpoint(
    dir: &Path,
    agents: &DualAgents,
    state: &mut LoopState,
    venv: &VecEnv,
    log: &MetricsLog,
    config_toml: &str,
    wall_before: f64,
    session_start: Instant,
) -> Result<(), TrainError> {
    state.curriculum = *venv.curriculum();
    state.envs = venv.envs().iter().map(|e| e.snapshot()).collect();
    state.recent_rounds = log.recent_rounds();
    state.wall_s = wall_before + session_start.elapsed().as_secs_f64();
    checkpoint::save(dir, agents, state, config_toml)?;
    Ok(())
}

fn write_scalars(events: &mut EventWriter, row: &IntervalRow) -> std::io::Result<()> {
    let s = row.step;
    let r = &row.recent;
    for (tag, v) in [
        ("rates/success", r.success),
        ("rates/self_collision", r.self_collision),
        ("rates/joint_limit", r.joint_limit),
        ("rates/reach", r.reach),
        ("rates/singularity", r.singularity),
        ("curriculum/pos_tolerance_m", row.curriculum[0]),
        ("curriculum/quat_tolerance", row.curriculum[1]),
        ("curriculum/range_s", row.curriculum[2]),
        ("speed/env_steps_per_s", row.env_steps_per_s),
        ("speed/updates_per_s", row.updates_per_s),
    ] {
        events.scalar(tag, v as f32, s)?;
    }
    for (a, arm) in ["right", "left"].into_iter().enumerate() {
        for (name, v) in super::metrics::LOSS_NAMES.iter().zip(row.losses[a]) {
            events.scalar(&format!("{arm}/{name}"), v as f32, s)?;
        }
        events.scalar(&format!("{arm}/mean_reward"), row.mean_reward[a] as f32, s)?;
    }
    Ok(())
}
