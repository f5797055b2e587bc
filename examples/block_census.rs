//! Which Table 5 tasks are blocked for a planner that moves each arm along its own joint line:
//! for each arm, whether that line (start → the base's goal, `guide_goal`) passes through the other
//! arm parked at its goal, and whether the two lines collide when both arms run them at once
//! (each at its own pace, as the joint-linear base does). One JSON line per task, for joining with
//! an evaluation's `results.json` by `task_index`. Then, on the same tasks, the base's joint steps
//! (`base_joint_step`, the joint fallback) as they are and *sequenced*: where exactly one arm's
//! line is blocked by the other's goal, the other arm waits at its start until the blocked one has
//! reached — an oracle that measures how much of the base's failure is ordering.
//!
//! ```sh
//! cargo run --release --example block_census -- [TASKS] [SEED] > census.jsonl
//! ```
use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::planners::{
    Command, EpisodeOptions, Planner, base_joint_step, guide_goal, run_episode, sample_tasks,
};
use dual_arm_env::task::{Task, TaskSampler, pair_in_collision};
use dual_arm_env::{ArmSide, DualArmRobot};

/// Points checked along a joint line.
const SAMPLES: usize = 200;

fn lerp(a: &[f64; 7], b: &[f64; 7], t: f64) -> [f64; 7] {
    std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t)
}

/// The base's joint steps; with `sequence`, an arm whose goal blocks the other arm's line (and
/// not the other way round) waits until the other has reached.
struct JointBase {
    sequence: bool,
    limits: [f64; 15],
    /// Index of the arm that waits this task, if any.
    waits: Option<usize>,
}

const SIDES: [ArmSide; 2] = [ArmSide::Right, ArmSide::Left];

/// For each arm, whether its joint line start → goal passes through the other arm at its goal.
fn blocked_by_parked(robot: &DualArmRobot, limits: &[f64; 15], env: &DualArmEnv) -> [bool; 2] {
    let start = SIDES.map(|s| *env.joints(s));
    let goal = SIDES.map(|s| *guide_goal(env, s));
    std::array::from_fn(|i| {
        (0..=SAMPLES).any(|s| {
            let mut pair = goal;
            pair[i] = lerp(&start[i], &goal[i], s as f64 / SAMPLES as f64);
            pair_in_collision(
                robot,
                limits,
                &robot.right.fk(&pair[0]),
                &robot.left.fk(&pair[1]),
            )
        })
    })
}

impl Planner for JointBase {
    fn name(&self) -> &str {
        if self.sequence {
            "joint-base-sequenced"
        } else {
            "joint-base"
        }
    }

    fn plan(&mut self, env: &DualArmEnv, _task: &Task) -> bool {
        let b = blocked_by_parked(env.robot(), &self.limits, env);
        // Right's line blocked by left's goal: left waits, and the other way round.
        self.waits = match (self.sequence, b) {
            (true, [true, false]) => Some(1),
            (true, [false, true]) => Some(0),
            _ => None,
        };
        true
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        Command::Joints(std::array::from_fn(|i| {
            let waiting = self.waits == Some(i) && !env.reached(SIDES[1 - i]);
            if waiting {
                *env.joints(SIDES[i])
            } else {
                base_joint_step(env, SIDES[i])
            }
        }))
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(Ok(200), |s| s.parse())?;
    let seed: u64 = args.get(2).map_or(Ok(0), |s| s.parse())?;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/dual_arm.toml");
    let robot = Arc::new(DualArmRobot::load(&path)?);
    let config = EnvConfig::default();
    let limits = config.collision_limits.as_array();
    let sampler = TaskSampler {
        scenario: Scenario::Random,
        limits_m: limits,
        collision_prone_half_width_m: config.collision_prone_half_width_m,
    };
    let tasks = sample_tasks(&robot, &sampler, 1.0, n, seed)?;
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 0, 1.0)?;
    for (i, task) in tasks.iter().enumerate() {
        env.start_round(*task);
        let start = [task.right.start_joints, task.left.start_joints];
        let goal = SIDES.map(|s| *guide_goal(&env, s));
        let collides = |r: &[f64; 7], l: &[f64; 7]| {
            pair_in_collision(&robot, &limits, &robot.right.fk(r), &robot.left.fk(l))
        };
        let blocked_by_parked = blocked_by_parked(&robot, &limits, &env);
        // Both at once, each arm's share of its line proportional to time over its own length
        // (the base moves every arm at the same joint speed cap, so the longer line ends later).
        let len = |k: usize| {
            (0..7)
                .map(|j| (goal[k][j] - start[k][j]).abs())
                .fold(0.0, f64::max)
        };
        let longest = len(0).max(len(1)).max(1e-9);
        let simultaneous = (0..=SAMPLES).any(|s| {
            let t = s as f64 / SAMPLES as f64 * longest;
            let at = |k: usize| lerp(&start[k], &goal[k], (t / len(k).max(1e-9)).min(1.0));
            collides(&at(0), &at(1))
        });
        println!(
            "{{\"task_index\": {i}, \"right_blocked_by_parked_left\": {}, \
             \"left_blocked_by_parked_right\": {}, \"simultaneous_collides\": {simultaneous}, \
             \"right_line_rad\": {:.4}, \"left_line_rad\": {:.4}}}",
            blocked_by_parked[0],
            blocked_by_parked[1],
            len(0),
            len(1)
        );
    }
    let curriculum = Curriculum::final_values(config.curriculum);
    for sequence in [false, true] {
        let mut planner = JointBase {
            sequence,
            limits,
            waits: None,
        };
        let (mut ok, mut waited, mut waited_ok) = (0, 0, 0);
        for (i, task) in tasks.iter().enumerate() {
            let r = run_episode(
                &mut env,
                task,
                i,
                &mut planner,
                &curriculum,
                EpisodeOptions::default(),
            )?;
            ok += usize::from(r.success);
            waited += usize::from(planner.waits.is_some());
            waited_ok += usize::from(planner.waits.is_some() && r.success);
            if planner.waits.is_some() && std::env::var_os("CENSUS_DEBUG").is_some() {
                eprintln!(
                    "task {i}: waits {:?} reached {:?} events {:?}",
                    planner.waits, r.reached_cycle, r.event_cycles
                );
            }
        }
        eprintln!(
            "{}: {ok} of {n} tasks reached; {waited} with an arm waiting, {waited_ok} of them reached",
            planner.name()
        );
    }
    Ok(())
}
