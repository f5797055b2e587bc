//! The `Planner` trait: once per task a (possibly empty) planning phase, then one command per
//! 8 ms cycle for both arms, as tool actions or as joint targets.

use serde::{Deserialize, Serialize};

use crate::env::DualArmEnv;
use crate::task::Task;

/// What a planner asks of both arms for one cycle ([right, left]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Command {
    /// Tool actions in [-1, 1]^8, through the IK ([`DualArmEnv::step`]).
    Actions([[f32; 8]; 2]),
    /// Joint targets (rad), without IK ([`DualArmEnv::step_joints`]).
    Joints([[f64; 7]; 2]),
}

/// A motion planner for both arms. The episode runner calls [`Planner::plan`] once after the task
/// started, then [`Planner::command`] every cycle until the round ends; the environment's safety
/// layer judges every command, so all planners are held to the same rules.
pub trait Planner {
    /// The planner's name as on the command line (`joint-linear`, ...).
    fn name(&self) -> &str;

    /// Prepares the task (offline planners plan here). `env` holds the task's start state.
    /// Returns whether a plan was found; a planner without one holds its arms.
    fn plan(&mut self, env: &DualArmEnv, task: &Task) -> bool;

    /// Both arms' command for the next cycle, from the current state.
    fn command(&mut self, env: &DualArmEnv) -> Command;

    /// What replanning cost in this task (planners that replan while they act).
    fn replanning(&self) -> Replanning {
        Replanning::default()
    }

    /// Whether the planner needs the pick-place cell's turn-taking rule
    /// ([`DualArmEnv::set_take_turns`]): planners without avoidance of their own, and those
    /// whose plans need a collision-free goal (default: no rule).
    fn takes_turns(&self) -> bool {
        false
    }
}

/// A replanning planner's cost in one task: its planning time is charged against the 8 ms cycle,
/// the arms waiting while it plans.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Replanning {
    /// Plans made after the first.
    pub replans: u32,
    /// Replans that took longer than one cycle.
    pub deadline_misses: u32,
    /// Cycles the arms held while a plan was computed.
    pub wait_cycles: u32,
}

/// One synchronous joint-space step from `current` toward `goal`: the whole difference scaled so
/// that no joint moves more than `max_step_rad` (a straight line in joint space).
pub fn sync_step(current: &[f64; 7], goal: &[f64; 7], max_step_rad: f64) -> [f64; 7] {
    let largest = current
        .iter()
        .zip(goal)
        .map(|(c, g)| (g - c).abs())
        .fold(0.0, f64::max);
    if largest <= max_step_rad {
        return *goal;
    }
    let scale = max_step_rad / largest;
    std::array::from_fn(|i| current[i] + (goal[i] - current[i]) * scale)
}
