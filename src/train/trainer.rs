//! The training loop (§II-D): N environments stepped in parallel, both agents acting, each
//! environment's transitions into its own buffer, warm-up with random actions, gradient steps
//! at the configured ratio, the curriculum advancing on completed rounds, metrics, plots and
//! durable checkpoints; `--resume` continues exactly.
//!
//! [`train`] reads as the run's stages: [`Run::open`] (fresh or resumed) → per vector step
//! [`Run::collect`] → [`Run::update`] → [`Run::log`] → [`Run::checkpoint`].

use std::path::PathBuf;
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

use super::checkpoint::{self, IntervalProgress, LoopState};
use super::config::TrainConfig;
pub use super::error::TrainError;
use super::error::io_error;
use super::evaluation::{self, EvalRow};
use super::hindsight::Relabelling;
use super::metrics::{self, IntervalRow, MetricsLog, RoundRecord};
use super::plots::write_learning_curves;
use super::run_config::{resumed_config, with_robot_copy};
use super::run_dir::{
    CHECKPOINT_DIR, CONFIG_FILE, EVALUATIONS_FILE, METRICS_FILE, PLOT_FILE, POLICIES_DIR,
    ROUNDS_FILE, saved_config_toml,
};
use super::tensorboard::EventWriter;
use crate::sac::DualAgents;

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

/// Trains both agents with `config` as `options` say.
pub fn train(
    config: &TrainConfig,
    options: &TrainOptions,
    hooks: &mut dyn TrainHooks,
) -> Result<TrainSummary, TrainError> {
    let mut run = Run::open(config, options)?;
    let mut interrupted = false;
    while run.state.step < run.config.train.total_steps {
        if options.stop_requested() {
            interrupted = true;
            break;
        }
        run.collect()?;
        run.update(hooks)?;
        let (step, t) = (run.state.step, &run.config.train);
        let (log_due, checkpoint_due) = (
            step % t.log_every == 0 || step == t.total_steps,
            // The last checkpoint is written after the loop, whatever ended it.
            step % t.checkpoint_every == 0 && step < t.total_steps,
        );
        if log_due {
            run.log()?;
        }
        if checkpoint_due {
            run.checkpoint()?;
        }
    }
    run.checkpoint()?;
    run.bar.finish_and_clear();
    Ok(TrainSummary {
        steps: run.state.step,
        rounds: run.state.rounds,
        updates: run.agents.right.updates(),
        last: run.last_row,
        interrupted,
    })
}

impl TrainOptions {
    fn stop_requested(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    }
}

/// Per-step scratch: both agents' observations and actions for all environments, the action
/// pairs handed to the environments, and the tool poses before the cycle (hindsight).
struct Buffers {
    obs: [Vec<f32>; 2],
    actions: [Vec<f32>; 2],
    pairs: Vec<[[f32; 8]; 2]>,
    tools_before: Vec<[ToolPose; 2]>,
}

/// Wall-clock bookkeeping: the time of earlier sessions of the run, this session's start and the
/// start of the current metrics interval (time, vector step, updates per agent).
struct Clock {
    wall_before: f64,
    session_start: Instant,
    interval_start: (Instant, u64, u64),
}

impl Clock {
    fn wall_s(&self) -> f64 {
        self.wall_before + self.session_start.elapsed().as_secs_f64()
    }
}

/// A run in progress: its folder and resolved config, the environments, both agents, the loop
/// state and the logs.
struct Run<'a> {
    options: &'a TrainOptions,
    config: TrainConfig,
    /// The resolved config as the checkpoint saves it.
    config_toml: String,
    robot: Arc<DualArmRobot>,
    spec: ObservationSpec,
    venv: VecEnv,
    agents: DualAgents,
    state: LoopState,
    log: MetricsLog,
    events: EventWriter,
    history: Vec<IntervalRow>,
    last_row: IntervalRow,
    buf: Buffers,
    clock: Clock,
    bar: ProgressBar,
}

impl<'a> Run<'a> {
    /// Opens the run in `options.run_dir`: a fresh run copies the robot into it, builds the
    /// environments and agents from the seeds and saves its resolved config; `--resume` reads
    /// the checkpoint (the config must be the saved one, but for `total_steps`) and drops the
    /// metric rows written after it.
    fn open(config: &TrainConfig, options: &'a TrainOptions) -> Result<Self, TrainError> {
        let run_dir = &options.run_dir;
        std::fs::create_dir_all(run_dir).map_err(io_error(run_dir))?;
        let checkpoint_dir = run_dir.join(CHECKPOINT_DIR);
        // A fresh run trains with its own copy of the robot, so that the run can move.
        let config = if options.resume {
            // What writers killed mid-write left: set-aside versions back, partial ones gone.
            for folder in [
                run_dir.clone(),
                checkpoint_dir.clone(),
                run_dir.join(POLICIES_DIR),
            ] {
                crate::durable::recover_folder(&folder).map_err(io_error(&folder))?;
            }
            resumed_config(config, &checkpoint_dir, run_dir)?
        } else {
            with_robot_copy(config, run_dir)?
        };
        let config_toml = saved_config_toml(&config, run_dir, &checkpoint_dir);
        let robot = Arc::new(DualArmRobot::load(&config.robot.role_map)?);
        let seeds = Seeds::new(config.train.seed);
        let mut venv = VecEnv::new(Arc::clone(&robot), &config.env, seeds.envs)?;
        let (agents, state) = if options.resume {
            let (agents, state) = checkpoint::load(&checkpoint_dir, &config.sac)?;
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
            // Rows written after the checkpoint (a run killed between checkpoints) would be
            // written again by the resumed run: drop them.
            for name in [METRICS_FILE, ROUNDS_FILE, EVALUATIONS_FILE] {
                metrics::truncate_after_step(&run_dir.join(name), state.step)
                    .map_err(io_error(run_dir))?;
            }
            // Killed between the checkpoint and its policy snapshot: the snapshot is the
            // checkpoint's policy, and the average needs it.
            if !super::policies::has_snapshot(run_dir, state.step) {
                super::policies::keep_snapshot(run_dir, state.step).map_err(io_error(run_dir))?;
            }
            (agents, state)
        } else {
            let agents = DualAgents::new(&config.sac, seeds.weights)?;
            let state = LoopState::new(
                *venv.curriculum(),
                venv.envs().iter().map(|e| e.snapshot()).collect(),
                ChaCha8Rng::seed_from_u64(seeds.actions),
                seeds.updates.map(ChaCha8Rng::seed_from_u64),
            );
            (agents, state)
        };
        // Rewritten on resume too: `--steps` may extend the budget, and the run's config (which
        // `average/` copies) should say what the run trains to.
        let path = run_dir.join(CONFIG_FILE);
        crate::durable::write_file(
            &path,
            saved_config_toml(&config, run_dir, run_dir).as_bytes(),
        )
        .map_err(io_error(&path))?;
        let mut run = Self::with_logs(options, config, config_toml, robot, venv, agents, state)?;
        if options.resume {
            run.finish_interrupted_checkpoint()?;
        }
        Ok(run)
    }

    /// The run with its logs opened (appended to on resume), scratch buffers and progress bar.
    fn with_logs(
        options: &'a TrainOptions,
        config: TrainConfig,
        config_toml: String,
        robot: Arc<DualArmRobot>,
        venv: VecEnv,
        agents: DualAgents,
        mut state: LoopState,
    ) -> Result<Self, TrainError> {
        let run_dir = &options.run_dir;
        let t = &config.train;
        let log = MetricsLog::open(
            run_dir,
            t.recent_rounds,
            options.resume,
            state.recent_rounds.clone(),
        )
        .map_err(io_error(run_dir))?;
        let events = EventWriter::open(run_dir, options.resume).map_err(io_error(run_dir))?;
        let history = if options.resume {
            metrics::read_metrics(&run_dir.join(METRICS_FILE)).unwrap_or_default()
        } else {
            Vec::new()
        };
        let spec = ObservationSpec::new(config.env.observation);
        let (n, dim) = (venv.len(), spec.dim());
        if state.hindsight.len() != n {
            state.hindsight = vec![Default::default(); n];
        }
        let buf = Buffers {
            obs: [vec![0.0; n * dim], vec![0.0; n * dim]],
            actions: [vec![0.0; n * 8], vec![0.0; n * 8]],
            pairs: vec![[[0.0; 8]; 2]; n],
            tools_before: vec![[ToolPose::default(); 2]; n],
        };
        let bar = progress_bar(options.progress, t.total_steps, state.step);
        let clock = Clock {
            wall_before: state.wall_s,
            session_start: Instant::now(),
            interval_start: (Instant::now(), state.step, agents.right.updates()),
        };
        Ok(Self {
            last_row: history.last().cloned().unwrap_or_default(),
            options,
            config,
            config_toml,
            robot,
            spec,
            venv,
            agents,
            state,
            log,
            events,
            history,
            buf,
            clock,
            bar,
        })
    }

    /// One vector step: both agents act on every environment's observation (at random during
    /// warm-up), the environments step, and every transition goes to its buffer.
    fn collect(&mut self) -> Result<(), TrainError> {
        let dim = self.spec.dim();
        let t = &self.config.train;
        let buf = &mut self.buf;
        // Observations before the step (the next round's, after a reset).
        for (i, env) in self.venv.envs().iter().enumerate() {
            for (a, side) in ArmSide::BOTH.into_iter().enumerate() {
                buf.obs[a][i * dim..(i + 1) * dim].copy_from_slice(env.observation(side));
            }
        }
        let warm = self.state.step < t.warmup_steps;
        for (a, agent) in [&self.agents.right, &self.agents.left]
            .into_iter()
            .enumerate()
        {
            if warm {
                buf.actions[a]
                    .iter_mut()
                    .for_each(|v| *v = self.state.rng_actions.random_range(-1.0..=1.0));
            } else {
                agent.act_batch_into(
                    &buf.obs[a],
                    false,
                    &mut self.state.rng_actions,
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
            for (before, env) in buf.tools_before.iter_mut().zip(self.venv.envs()) {
                *before = [env.tool_pose(ArmSide::Right), env.tool_pose(ArmSide::Left)];
            }
        }
        let curriculum = *self.venv.curriculum();
        let relabelling = ArmSide::BOTH.map(|side| Relabelling {
            relabels: t.hindsight_relabels,
            arm: self.robot.arm(side),
            spec: &self.spec,
            env: &self.config.env,
            curriculum: &curriculum,
        });
        let results = self.venv.step(&buf.pairs)?;
        self.state.step += 1;
        for (i, r) in results.iter().enumerate() {
            let Some(r) = r else { continue };
            let obs = [&buf.obs[0], &buf.obs[1]].map(|o| &o[i * dim..(i + 1) * dim]);
            let transition = Transition {
                env_index: i,
                obs,
                actions: &buf.pairs[i],
                result: r,
                tools_before: &buf.tools_before[i],
            };
            record_step(
                &mut self.agents,
                &mut self.state,
                &mut self.log,
                &relabelling,
                &transition,
            )
            .map_err(io_error(&self.options.run_dir))?;
        }
        Ok(())
    }

    /// After warm-up, every `update_every` vector steps: `updates_per_round` gradient steps of
    /// both agents (in parallel).
    fn update(&mut self, hooks: &mut dyn TrainHooks) -> Result<(), TrainError> {
        let t = &self.config.train;
        let step = self.state.step;
        if step <= t.warmup_steps || !step.is_multiple_of(t.update_every) {
            return Ok(());
        }
        hooks.before_updates(step, &mut self.agents);
        for _ in 0..t.updates_per_round {
            let [rng_r, rng_l] = &mut self.state.rng_updates;
            let (right, left) = self.agents.update_both(rng_r, rng_l);
            for (a, (arm, result)) in [(ArmSide::Right, right), (ArmSide::Left, left)]
                .into_iter()
                .enumerate()
            {
                let stats = result.map_err(|source| TrainError::Update {
                    arm,
                    step,
                    source,
                    checkpoint: self.options.run_dir.join(CHECKPOINT_DIR),
                })?;
                self.state.interval.losses[a].add(&stats);
            }
        }
        Ok(())
    }

    /// One metrics row (CSV, TensorBoard, the progress bar) for the interval since the last.
    fn log(&mut self) -> Result<(), TrainError> {
        let run_dir = &self.options.run_dir;
        let now = Instant::now();
        let (start, start_step, start_updates) = self.clock.interval_start;
        let dt = now.duration_since(start).as_secs_f64().max(1e-9);
        let updates = self.agents.right.updates();
        let s = &self.state;
        let i = &s.interval;
        let c = self.venv.curriculum();
        let row = IntervalRow {
            step: s.step,
            transitions: s.transitions,
            rounds: s.rounds,
            updates,
            wall_s: self.clock.wall_s(),
            env_steps_per_s: ((s.step - start_step) * self.venv.len() as u64) as f64 / dt,
            updates_per_s: (updates - start_updates) as f64 / dt,
            recent: self.log.recent_rates(),
            curriculum: [c.pos_tolerance_m, c.quat_tolerance, c.range],
            losses: [i.losses[0].mean(), i.losses[1].mean()],
            mean_reward: [0, 1].map(|a| i.reward_sum[a] / i.active_cycles[a].max(1) as f64),
        };
        self.log.interval(&row).map_err(io_error(run_dir))?;
        write_scalars(&mut self.events, &row).map_err(io_error(run_dir))?;
        // Flushed each interval so that `tail -f metrics.csv` and TensorBoard follow the run.
        self.log.flush().map_err(io_error(run_dir))?;
        self.events.flush().map_err(io_error(run_dir))?;
        self.bar.set_position(s.step);
        self.bar.set_message(progress_message(&row));
        self.history.push(row.clone());
        self.last_row = row;
        self.state.interval = IntervalProgress::default();
        self.clock.interval_start = (now, self.state.step, updates);
        Ok(())
    }

    /// Everything a run leaves on disk: the logs flushed first (so that every row up to the
    /// checkpoint's step is on disk before the checkpoint that a resume starts from), the
    /// checkpoint, the policy snapshot and the learning-curve plot.
    fn checkpoint(&mut self) -> Result<(), TrainError> {
        let run_dir = &self.options.run_dir;
        self.log.sync().map_err(io_error(run_dir))?;
        self.events.flush().map_err(io_error(run_dir))?;
        let s = &mut self.state;
        s.curriculum = *self.venv.curriculum();
        s.envs = self.venv.envs().iter().map(|e| e.snapshot()).collect();
        s.recent_rounds = self.log.recent_rounds();
        s.wall_s = self.clock.wall_s();
        checkpoint::save(
            &run_dir.join(CHECKPOINT_DIR),
            &self.agents,
            s,
            &self.config_toml,
        )?;
        super::policies::keep_snapshot(run_dir, s.step).map_err(io_error(run_dir))?;
        let evaluations = self.average_and_evaluate()?;
        let points = evaluation::success_points(&evaluations);
        write_learning_curves(&run_dir.join(PLOT_FILE), &self.history, &points)?;
        Ok(())
    }

    /// The evaluation at the checkpoint just written ([`super::evaluation`], where
    /// `train.eval_tasks` > 0): its rows into `evaluations.csv` and TensorBoard, `best/` where it
    /// is the best so far. Once per step: a resumed run's checkpoint at the step it was evaluated
    /// at is not evaluated again. Returns all the run's rows.
    fn evaluate(&mut self) -> Result<Vec<EvalRow>, TrainError> {
        let run_dir = &self.options.run_dir;
        let step = self.state.step;
        let earlier = evaluation::read(run_dir)?;
        let due = self.config.train.eval_tasks > 0 && earlier.last().is_none_or(|r| r.step < step);
        if !due {
            return Ok(earlier);
        }
        let rows = evaluation::evaluate_run(run_dir, &self.config, &self.robot, step)?;
        evaluation::record(run_dir, &earlier, &rows)?;
        // Above the progress bar (a hidden bar prints nothing): the policy's real quality.
        let rates: Vec<String> = rows
            .iter()
            .map(|r| format!("{} {:.0} / {:.0}", r.scenario, r.rates[0], r.rates[1]))
            .collect();
        self.bar.println(format!(
            "step {step}: evaluation success / self-collision % {}",
            rates.join(", ")
        ));
        for r in &rows {
            for (name, v) in evaluation::RATE_NAMES.iter().zip(r.rates) {
                let tag = format!("eval/{}/{name}", r.scenario);
                self.events
                    .scalar(&tag, v as f32, step)
                    .map_err(io_error(run_dir))?;
            }
        }
        self.events.flush().map_err(io_error(run_dir))?;
        Ok(earlier.into_iter().chain(rows).collect())
    }

    /// The checkpoint's deployable policy `average/` (where `train.average_window_share` > 0) and
    /// then its evaluation ([`Self::evaluate`]). Returns all the run's evaluation rows.
    fn average_and_evaluate(&mut self) -> Result<Vec<EvalRow>, TrainError> {
        let share = self.config.train.average_window_share;
        if share > 0.0 {
            super::policies::write_average(&self.options.run_dir, self.state.step, share)?;
        }
        self.evaluate()
    }

    /// On resume: what a kill after the checkpoint and before the end of its `checkpoint()` left
    /// undone — the average of the snapshots, and the checkpoint's evaluation.
    fn finish_interrupted_checkpoint(&mut self) -> Result<(), TrainError> {
        self.average_and_evaluate().map(drop)
    }
}

fn progress_bar(shown: bool, total_steps: u64, step: u64) -> ProgressBar {
    let bar = if shown {
        ProgressBar::with_draw_target(Some(total_steps), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} steps {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_position(step);
    bar
}

fn progress_message(row: &IntervalRow) -> String {
    format!(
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
    )
}

/// One environment's cycle, both arms: what they saw and did, and what came of it.
struct Transition<'b> {
    env_index: usize,
    /// Observations before the cycle (right, left).
    obs: [&'b [f32]; 2],
    actions: &'b [[f32; 8]; 2],
    result: &'b StepResult,
    /// Tool poses before the cycle (hindsight relabelling).
    tools_before: &'b [ToolPose; 2],
}

/// Stores one environment's transitions and, where an arm's part of the round ended, their
/// hindsight copies (`how`, per arm); closes the round when it ended.
fn record_step(
    agents: &mut DualAgents,
    state: &mut LoopState,
    log: &mut MetricsLog,
    how: &[Relabelling; 2],
    transition: &Transition,
) -> std::io::Result<()> {
    let Transition {
        env_index: i,
        obs,
        actions,
        result: r,
        tools_before,
    } = *transition;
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
        for (name, v) in metrics::LOSS_NAMES.iter().zip(row.losses[a]) {
            events.scalar(&format!("{arm}/{name}"), v as f32, s)?;
        }
        events.scalar(&format!("{arm}/mean_reward"), row.mean_reward[a] as f32, s)?;
    }
    Ok(())
}
