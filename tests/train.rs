//! The training command's contracts: a smoke run leaves its outputs, resume equals an
//! uninterrupted run, a NaN loss stops training with the last checkpoint intact.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use dual_arm_env::config::{
    ArmAngleResolution, JointLimitResponse, Scenario, SelfCollisionResponse,
};
use dual_arm_env::vec_env::VecEnv;
use dual_arm_env::{ArmSide, DualArmRobot};

use dual_arm_sac::sac::{Agent, AgentWeights, DualAgents, ReplaySet};
use dual_arm_sac::train::metrics::{IntervalRow, read_metrics};
use dual_arm_sac::train::tensorboard::read_scalars;
use dual_arm_sac::train::{
    TrainConfig, TrainError, TrainHooks, TrainOptions, TrainSummary, checkpoint, train,
};

fn smoke() -> TrainConfig {
    TrainConfig::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs/smoke.toml"))
        .expect("smoke config")
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dual-arm-sac-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The policy weights of an agent folder (`right/` or `left/` of a checkpoint or snapshot).
fn policy_weights(dir: &Path, config: &TrainConfig) -> Vec<dual_arm_sac::sac::LayerWeights> {
    dual_arm_sac::sac::PolicyInference::load(dir, &config.sac)
        .unwrap()
        .policy()
        .mlp
        .to_weights()
}

/// `train` without hooks.
fn train_with(config: &TrainConfig, options: &TrainOptions) -> Result<TrainSummary, TrainError> {
    train(config, options, &mut dual_arm_sac::train::NoHooks)
}

fn options(dir: &Path, resume: bool) -> TrainOptions {
    TrainOptions {
        run_dir: dir.to_path_buf(),
        resume,
        progress: false,
        stop: None,
    }
}

#[test]
fn smoke_config_trains_end_to_end_and_leaves_every_output() {
    let config = smoke();
    let dir = fresh_dir("smoke");
    let summary = train_with(&config, &options(&dir, false)).unwrap();
    assert_eq!(summary.steps, config.train.total_steps);
    let expected_updates =
        (config.train.total_steps - config.train.warmup_steps) / config.train.update_every;
    assert_eq!(summary.updates, expected_updates);
    assert!(
        summary.rounds > 0,
        "a 60-cycle round limit must end rounds in 300 steps"
    );

    let rows = read_metrics(&dir.join("metrics.csv")).unwrap();
    assert_eq!(
        rows.len() as u64,
        config.train.total_steps / config.train.log_every
    );
    assert_eq!(rows.last().unwrap().step, config.train.total_steps);
    let after_warmup = rows
        .iter()
        .find(|r| r.step > config.train.warmup_steps + config.train.log_every)
        .unwrap();
    assert!(
        after_warmup.losses[0][0] > 0.0,
        "V loss logged: {after_warmup:?}"
    );
    let rounds = std::fs::read_to_string(dir.join("rounds.csv")).unwrap();
    assert_eq!(rounds.lines().count() as u64, summary.rounds + 1);

    let scalars = read_scalars(&dir.join("events.out.tfevents.dual-arm-sac")).unwrap();
    assert!(
        scalars
            .iter()
            .any(|(tag, step, _)| tag == "right/v_loss" && *step == config.train.total_steps)
    );
    assert!(scalars.iter().any(|(tag, _, _)| tag == "rates/success"));

    let png = std::fs::read(dir.join("learning_curves.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        png.len() > 10_000,
        "a drawn plot, not an empty canvas: {} bytes",
        png.len()
    );

    let (agents, state) = checkpoint::load(&dir.join("checkpoint"), &config.sac).unwrap();
    assert_eq!(state.step, config.train.total_steps);
    assert_eq!(agents.right.updates(), expected_updates);
    // Each transition, and its hindsight copies once its arm's part of the round ended (the
    // exact count: resuming_with_hindsight_relabelling_…), up to the capacity.
    let capacity = config.sac.replay_capacity as u64;
    let stored = agents.right.replay().len() as u64;
    assert!(config.train.hindsight_relabels > 0);
    assert!(
        stored > state.transitions[0].min(capacity) || stored == capacity,
        "{stored} stored of {} transitions",
        state.transitions[0]
    );
    assert!(stored <= capacity);
    assert!(dir.join("config.toml").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The columns that do not depend on the wall clock.
fn deterministic(rows: &[IntervalRow]) -> Vec<IntervalRow> {
    rows.iter()
        .map(|r| IntervalRow {
            wall_s: 0.0,
            env_steps_per_s: 0.0,
            updates_per_s: 0.0,
            ..r.clone()
        })
        .collect()
}

#[test]
fn resuming_equals_an_uninterrupted_run() {
    resume_equals_whole(&smoke(), "whole", "split");
}

/// Hindsight relabelling: the split falls inside rounds whose transitions are kept for
/// relabelling, so resume covers `hindsight.bin`; the replay holds k copies of every transition
/// of a finished arm episode besides the transitions themselves.
#[test]
fn resuming_with_hindsight_relabelling_equals_an_uninterrupted_run() {
    let mut config = smoke();
    config.train.hindsight_relabels = 2;
    // Room for every copy, so that the count below is exact.
    config.sac.replay_capacity = 10_000;
    // Rounds of at most 60 cycles: 400 and its half end inside rounds, whose transitions are
    // kept (both are metrics steps, so the split adds no row of its own).
    config.train.total_steps = 400;
    let (state, _) = resume_equals_whole(&config, "whole-her", "split-her");
    let kept: Vec<u64> = (0..2)
        .map(|a| state.hindsight.iter().map(|e| e[a].len() as u64).sum())
        .collect();
    assert!(
        kept.iter().any(|k| *k > 0),
        "the checkpoint keeps a round in progress"
    );
    let (agents, _) = {
        let dir = fresh_dir("her-count");
        train_with(&config, &options(&dir, false)).unwrap();
        let loaded = checkpoint::load(&dir.join("checkpoint"), &config.sac).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        loaded
    };
    for (a, agent) in [&agents.right, &agents.left].into_iter().enumerate() {
        let finished = state.transitions[a] - kept[a];
        assert_eq!(
            agent.replay().len() as u64,
            state.transitions[a] + 2 * finished,
            "arm {a}"
        );
    }
}

fn resume_equals_whole(
    config: &TrainConfig,
    whole: &str,
    split: &str,
) -> (checkpoint::LoopState, AgentWeights) {
    let config = config.clone();
    let whole = fresh_dir(whole);
    train_with(&config, &options(&whole, false)).unwrap();

    let split = fresh_dir(split);
    let mut first_half = config.clone();
    first_half.train.total_steps = config.train.total_steps / 2;
    train_with(&first_half, &options(&split, false)).unwrap();
    train_with(&config, &options(&split, true)).unwrap();

    let (a, sa) = checkpoint::load(&whole.join("checkpoint"), &config.sac).unwrap();
    let (b, sb) = checkpoint::load(&split.join("checkpoint"), &config.sac).unwrap();
    assert!(
        a.right.weights() == b.right.weights(),
        "right-arm weights differ"
    );
    assert!(
        a.left.weights() == b.left.weights(),
        "left-arm weights differ"
    );
    assert!(a.right.replay() == b.right.replay() && a.left.replay() == b.left.replay());
    assert_eq!(
        (sa.step, sa.rounds, sa.transitions),
        (sb.step, sb.rounds, sb.transitions)
    );
    assert_eq!(sa.curriculum, sb.curriculum);
    assert_eq!(sa.envs, sb.envs);
    assert_eq!(sa.hindsight, sb.hindsight);
    let (ma, mb) = (
        read_metrics(&whole.join("metrics.csv")).unwrap(),
        read_metrics(&split.join("metrics.csv")).unwrap(),
    );
    assert_eq!(ma.len(), mb.len());
    assert!(deterministic(&ma) == deterministic(&mb), "metrics differ");
    // The split run's config says what it trained to, not its first leg's budget.
    assert_eq!(
        std::fs::read_to_string(whole.join("config.toml")).unwrap(),
        std::fs::read_to_string(split.join("config.toml")).unwrap()
    );
    let rounds = std::fs::read_to_string(whole.join("rounds.csv")).unwrap();
    assert_eq!(
        rounds,
        std::fs::read_to_string(split.join("rounds.csv")).unwrap()
    );
    std::fs::remove_dir_all(&whole).unwrap();
    std::fs::remove_dir_all(&split).unwrap();
    (sa, a.right.weights())
}

/// A replay transition, owned.
#[derive(Clone, Debug)]
struct Stored {
    obs: Vec<f32>,
    action: Vec<f32>,
    reward: f32,
    next_obs: Vec<f32>,
    terminated: bool,
    truncated: bool,
}

/// One transition per arm and cycle (the paper's data path): the replay rows a run stored are a
/// replay of the environments with the stored actions — through safety-layer holds, an arm
/// waiting after it reached (no rows), terminations, truncations and round resets.
#[test]
fn replay_rows_are_the_environment_replayed_with_the_stored_actions() {
    let mut config = smoke();
    config.env.scenario = Scenario::CollisionProne;
    config.env.max_steps = 100;
    config.train.total_steps = 900;
    // The replay holds exactly the environment's transitions (hindsight copies have tests of
    // their own).
    config.train.hindsight_relabels = 0;
    // Whole-range tasks (more holds) and loose tolerances, so that arms reach and wait within
    // the short rounds.
    config.env.curriculum.range_start = 1.0;
    config.env.curriculum.range_final = 1.0;
    config.env.curriculum.pos_tolerance_start_m = 0.3;
    config.env.curriculum.quat_tolerance_start = 1.5;
    config.env.curriculum.pos_tolerance_final_m = 0.3;
    config.env.curriculum.quat_tolerance_final = 1.5;
    // The paper's holding safety layer (default.toml slides and clamps instead, and rarely
    // holds), so that held cycles are in the data and the replay covers them.
    config.env.joint_limit = JointLimitResponse::Hold;
    config.env.arm_angle = ArmAngleResolution::Commanded;
    config.env.self_collision = SelfCollisionResponse::Hold;
    let r = replay_matches_the_environment(&config, "replay");
    // Every case happened, so the comparison covered it.
    assert!(
        r.stored > 500 && r.held > 20 && r.waiting > 20 && r.terminated >= 3 && r.truncated > 5,
        "{r:?}"
    );
}

/// What a replay check covered.
#[derive(Debug, Default)]
struct Replayed {
    /// Transitions compared.
    stored: usize,
    /// Cycles in which the safety layer held an active arm.
    held: usize,
    /// Cycles of an arm waiting after it reached.
    waiting: usize,
    /// Transitions stored as terminated.
    terminated: usize,
    /// Transitions stored as truncated.
    truncated: usize,
}

/// Trains `config` into a fresh run, then re-simulates its environments from the same seed with
/// the stored actions and asserts that every stored observation, reward, next observation and
/// flag comes back and that every transition is accounted for.
fn replay_matches_the_environment(config: &TrainConfig, name: &str) -> Replayed {
    let dir = fresh_dir(name);
    train_with(config, &options(&dir, false)).unwrap();
    let (agents, state) = checkpoint::load(&dir.join("checkpoint"), &config.sac).unwrap();
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map).unwrap());
    let mut venv = VecEnv::new(robot, &config.env, config.train.seed).unwrap();
    let (n, dim) = (venv.len(), config.sac.obs_dim);
    let sides = ArmSide::BOTH;
    let mut covered = Replayed::default();
    // Per environment and arm: the stored transitions, oldest first.
    let mut queues: Vec<[VecDeque<Stored>; 2]> = (0..n)
        .map(|i| {
            [&agents.right, &agents.left].map(|agent| {
                let b = &agent.replay().buffers()[i];
                (0..b.len())
                    .rev()
                    .map(|age| {
                        let t = b.get(age).unwrap();
                        Stored {
                            obs: t.obs.to_vec(),
                            action: t.action.to_vec(),
                            reward: t.reward,
                            next_obs: t.next_obs.to_vec(),
                            terminated: t.terminated,
                            truncated: t.truncated,
                        }
                    })
                    .collect()
            })
        })
        .collect();
    for _ in 0..state.step {
        // The transition each arm is about to replay (`None`: waiting after it reached, so the
        // action is ignored and nothing is stored).
        let mut current: Vec<[Option<Stored>; 2]> = vec![[None, None]; n];
        let mut pairs = vec![[[0.0f32; 8]; 2]; n];
        for i in 0..n {
            for a in 0..2 {
                let env = &venv.envs()[i];
                if env.reached(sides[a]) {
                    continue;
                }
                let t = queues[i][a]
                    .pop_front()
                    .expect("a stored transition for each active cycle");
                assert_eq!(
                    t.obs,
                    env.observation(sides[a])[..dim].to_vec(),
                    "observation, env {i} arm {a}"
                );
                pairs[i][a].copy_from_slice(&t.action);
                current[i][a] = Some(t);
            }
        }
        let results: Vec<_> = venv
            .step(&pairs)
            .unwrap()
            .iter()
            .map(|r| r.unwrap())
            .collect();
        for (i, r) in results.iter().enumerate() {
            for (a, side) in sides.into_iter().enumerate() {
                let step = r.arm(side);
                let Some(t) = current[i][a].take() else {
                    assert!(!step.active, "a waiting arm stays inactive");
                    covered.waiting += 1;
                    continue;
                };
                assert!(step.active);
                covered.held += usize::from(step.held);
                assert_eq!(t.reward, step.reward, "reward, env {i} arm {a}");
                assert_eq!(
                    t.next_obs,
                    step.observation[..dim].to_vec(),
                    "next observation"
                );
                assert_eq!(
                    (t.terminated, t.truncated),
                    (step.terminated, step.truncated)
                );
                covered.stored += 1;
                covered.terminated += usize::from(t.terminated);
                covered.truncated += usize::from(t.truncated);
            }
        }
    }
    for (i, q) in queues.iter().enumerate() {
        for (a, q) in q.iter().enumerate() {
            assert!(q.is_empty(), "transitions left over, env {i} arm {a}");
        }
    }
    assert_eq!(
        covered.stored as u64,
        state.transitions[0] + state.transitions[1],
        "every transition replayed"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    covered
}

/// Turns one value-network weight of the right agent into NaN at a given step.
struct PoisonAt(u64);

impl TrainHooks for PoisonAt {
    fn before_updates(&mut self, step: u64, agents: &mut DualAgents) {
        if step != self.0 {
            return;
        }
        let config = agents.right.config().clone();
        let mut weights = agents.right.weights();
        weights.v[0].weight[0] = f32::NAN;
        let replay = std::mem::replace(agents.right.replay_mut(), ReplaySet::new(1, 1, 1, 1));
        agents.right = Agent::from_weights(config, &weights).unwrap();
        *agents.right.replay_mut() = replay;
    }
}

#[test]
fn a_nan_loss_stops_training_and_keeps_the_last_checkpoint() {
    let config = smoke();
    let dir = fresh_dir("nan");
    let poison_step = config.train.checkpoint_every + 2 * config.train.update_every;
    let err = train(&config, &options(&dir, false), &mut PoisonAt(poison_step)).unwrap_err();
    match &err {
        TrainError::Update { step, .. } => assert_eq!(*step, poison_step),
        other => panic!("expected an update error, got {other}"),
    }
    let message = err.to_string();
    assert!(
        message.contains("not finite") && message.contains("checkpoint"),
        "{message}"
    );
    let (agents, state) = checkpoint::load(&dir.join("checkpoint"), &config.sac).unwrap();
    assert_eq!(
        state.step, config.train.checkpoint_every,
        "the last good checkpoint is the one before the NaN"
    );
    assert!(
        agents
            .right
            .weights()
            .v
            .iter()
            .all(|l| l.weight.iter().all(|w| w.is_finite()))
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Stops the process-like run abruptly (a panic) at a step between checkpoints.
struct CrashAt(u64);

impl TrainHooks for CrashAt {
    fn before_updates(&mut self, step: u64, _agents: &mut DualAgents) {
        assert!(step < self.0, "simulated crash at step {step}");
    }
}

#[test]
fn resuming_after_a_crash_between_checkpoints_equals_an_uninterrupted_run() {
    let config = smoke();
    let whole = fresh_dir("crash-whole");
    train_with(&config, &options(&whole, false)).unwrap();

    let crashed = fresh_dir("crash-split");
    // Checkpoint at 150; metric rows up to 250 are on disk when the run dies at 254.
    let crash = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        train(&config, &options(&crashed, false), &mut CrashAt(254))
    }));
    assert!(crash.is_err(), "the hook must stop the run");
    let rows_before = read_metrics(&crashed.join("metrics.csv")).unwrap();
    assert_eq!(rows_before.last().unwrap().step, 250);
    train_with(&config, &options(&crashed, true)).unwrap();

    let (a, b) = (
        read_metrics(&whole.join("metrics.csv")).unwrap(),
        read_metrics(&crashed.join("metrics.csv")).unwrap(),
    );
    assert!(
        deterministic(&a) == deterministic(&b),
        "metrics differ after the crash and resume"
    );
    assert_eq!(
        std::fs::read_to_string(whole.join("rounds.csv")).unwrap(),
        std::fs::read_to_string(crashed.join("rounds.csv")).unwrap()
    );
    let (ca, _) = checkpoint::load(&whole.join("checkpoint"), &config.sac).unwrap();
    let (cb, _) = checkpoint::load(&crashed.join("checkpoint"), &config.sac).unwrap();
    assert!(ca.right.weights() == cb.right.weights() && ca.left.weights() == cb.left.weights());
    std::fs::remove_dir_all(&whole).unwrap();
    std::fs::remove_dir_all(&crashed).unwrap();
}

/// Every checkpoint leaves a snapshot of both policies in `policies/<step>/`, and the run's
/// `average/` (written by `train` itself, `train.average_window_share`) is a checkpoint whose
/// weights are the mean of the snapshots in the window (computed here from the snapshots
/// themselves, in f64), the one the evaluation takes for the run.
#[test]
fn checkpoints_keep_policy_snapshots_and_their_average_is_their_mean() {
    use dual_arm_sac::evaluate::resolve_checkpoint;
    use dual_arm_sac::train::policies::{
        AverageError, average_policies, snapshot_steps, write_average,
    };
    let mut config = smoke();
    config.train.average_window_share = 1.0;
    let dir = fresh_dir("snapshots");
    train_with(&config, &options(&dir, false)).unwrap();
    assert_eq!(snapshot_steps(&dir).unwrap(), [150, 300]);
    for side in ["right", "left"] {
        assert_eq!(
            std::fs::read(dir.join("policies/300").join(side).join("policy.bpk")).unwrap(),
            std::fs::read(dir.join("checkpoint").join(side).join("policy.bpk")).unwrap(),
            "the last snapshot is the checkpoint's policy"
        );
    }
    let weights = |d: &Path| policy_weights(d, &config);
    // The whole run's window: both snapshots of its 300 steps.
    assert_eq!(config.train.average_window_share, 1.0);
    let out = dir.join("average");
    for side in ["right", "left"] {
        let (a, b) = (
            weights(&dir.join("policies/150").join(side)),
            weights(&dir.join("policies/300").join(side)),
        );
        assert!(
            a != b,
            "the two snapshots differ, so the mean is not trivial"
        );
        let mean = weights(&out.join("checkpoint").join(side));
        assert_eq!(mean.len(), a.len());
        let (mut weights_checked, mut biases_checked) = (0, 0);
        for ((m, x), y) in mean.iter().zip(&a).zip(&b) {
            for (part, m, x, y, count) in [
                (
                    "weight",
                    &m.weight,
                    &x.weight,
                    &y.weight,
                    &mut weights_checked,
                ),
                ("bias", &m.bias, &x.bias, &y.bias, &mut biases_checked),
            ] {
                assert_eq!((m.len(), x.len()), (y.len(), y.len()), "{side} {part}");
                for ((m, x), y) in m.iter().zip(x).zip(y) {
                    let exact = (f64::from(*x) + f64::from(*y)) / 2.0;
                    assert!(
                        (f64::from(*m) - exact).abs() <= 1e-6,
                        "{part}: {m} vs {exact}"
                    );
                    *count += 1;
                }
            }
        }
        let n_weights: usize = a.iter().map(|l| l.weight.len()).sum();
        let n_biases: usize = a.iter().map(|l| l.bias.len()).sum();
        assert_eq!((weights_checked, biases_checked), (n_weights, n_biases));
    }
    // The average is a checkpoint the evaluation takes, and the one it takes for the run; the
    // run's checkpoint folder selects the latest raw policy.
    let loaded = dual_arm_sac::evaluate::SacPlanner::load(
        &out.join("checkpoint"),
        &TrainConfig::load(&out.join("checkpoint/config.toml")).unwrap(),
    );
    assert!(loaded.is_ok(), "{:?}", loaded.err());
    assert_eq!(resolve_checkpoint(&dir).unwrap(), out.join("checkpoint"));
    assert_eq!(
        resolve_checkpoint(&dir.join("checkpoint")).unwrap(),
        dir.join("checkpoint")
    );
    // So does the export, and its manifest says so.
    let bundle = dual_arm_sac::deploy::export_checkpoint(
        &dir,
        &dir.join("bundle"),
        &dual_arm_sac::deploy::ExportOptions::default(),
    )
    .unwrap();
    assert_eq!(
        bundle.source_checkpoint,
        out.join("checkpoint").display().to_string()
    );
    // A window of 100 steps at step 300 holds the last snapshot only: its weights, bit for bit.
    assert_eq!(write_average(&dir, 300, 0.3).unwrap(), [300]);
    for side in ["right", "left"] {
        assert_eq!(
            weights(&out.join("checkpoint").join(side)),
            weights(&dir.join("policies/300").join(side))
        );
    }
    assert_eq!(
        average_policies(&dir, 100, &dir.join("averaged")).unwrap(),
        [150, 300]
    );
    let e = average_policies(&dir, 10_000, &dir.join("none")).unwrap_err();
    assert!(matches!(e, AverageError::Empty { .. }), "{e}");
    assert!(e.to_string().contains("policies"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The evaluation during training: one row per checkpoint and scenario in `evaluations.csv`,
/// each the rates `evaluate` gives the run's average policy of that checkpoint on the
/// `eval_seed` task lists (recomputed here from the snapshots of the window), and `best/` the
/// average at the best mean success.
#[test]
fn every_checkpoint_evaluates_the_average_policy_on_its_own_task_lists() {
    use dual_arm_env::config::Scenario;
    use dual_arm_sac::evaluate::{PlannerKind, SacPlanner, TaskListSpec, evaluate_scenario};
    use dual_arm_sac::train::evaluation::read_evaluations;
    use dual_arm_sac::train::policies::average_policies;
    let mut config = smoke();
    config.train.eval_tasks = 6;
    // The whole run's window, so that the average at 300 is of two snapshots.
    config.train.average_window_share = 1.0;
    let dir = fresh_dir("evaluations");
    train_with(&config, &options(&dir, false)).unwrap();
    let rows = read_evaluations(&dir.join("evaluations.csv")).unwrap();
    let names = ["random", "fixed-orientation", "collision-prone"];
    let keys: Vec<(u64, &str)> = rows.iter().map(|r| (r.step, r.scenario.as_str())).collect();
    let expected: Vec<(u64, &str)> = [150, 300]
        .into_iter()
        .flat_map(|s| names.map(|n| (s, n)))
        .collect();
    assert_eq!(keys, expected);
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map).unwrap());
    let mut best = (f64::NEG_INFINITY, PathBuf::new());
    for step in [150, 300] {
        // The average of that checkpoint, from the snapshots of its window (the whole run): at
        // 150 the first snapshot alone, at 300 both.
        let policy = if step == 150 {
            dir.join("policies/150")
        } else {
            let out = dir.join("avg-300");
            assert_eq!(average_policies(&dir, 0, &out).unwrap(), [150, 300]);
            out.join("checkpoint")
        };
        let sac = SacPlanner::load(&policy, &config).unwrap();
        let mut mean = 0.0;
        for (scenario, name) in [
            Scenario::Random,
            Scenario::FixedOrientation,
            Scenario::CollisionProne,
        ]
        .into_iter()
        .zip(names)
        {
            let spec = TaskListSpec {
                scenario,
                tasks: 6,
                seed: config.train.eval_seed,
                range: 1.0,
                trajectory_tasks: 0,
                held_escape: 0.0,
            };
            let s = evaluate_scenario(&robot, &config.env, spec, &[PlannerKind::Sac], Some(&sac))
                .unwrap()
                .summaries[0]
                .clone();
            let row = rows
                .iter()
                .find(|r| r.step == step && r.scenario == name)
                .unwrap();
            assert_eq!(row.tasks, 6);
            assert_eq!(
                row.rates,
                [
                    s.success_pct,
                    s.self_collision_pct,
                    s.joint_limit_pct,
                    s.reach_pct,
                    s.singularity_pct
                ],
                "step {step} {name}"
            );
            mean += s.success_pct / 3.0;
        }
        if mean > best.0 {
            best = (mean, policy);
        }
    }
    // best/ holds the average of the best step's window.
    let best_policy = best.1;
    let weights = |d: &Path| policy_weights(d, &config);
    for side in ["right", "left"] {
        assert!(
            weights(&dir.join("best/checkpoint").join(side)) == weights(&best_policy.join(side)),
            "best/ is the average of {}",
            best_policy.display()
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
