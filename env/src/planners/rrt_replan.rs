//! RRT-Connect replanned for moving targets: whenever either target has moved by more than the
//! tolerances from where the current plan ends, a new plan from the arms' current joints to the
//! targets' configurations. Its planning time is charged against the cycle: a plan that takes
//! longer than one cycle is a deadline miss, and the arms hold for every further cycle it took
//! (the planner computes while they wait), while the targets go on moving.

use std::time::Instant;

use nalgebra::Isometry3;

use super::planner::{Command, Planner, Replanning};
use super::rrt_connect::{RrtConfig, RrtConnect};
use crate::arm_state::quat_array;
use crate::curriculum::Curriculum;
use crate::env::DualArmEnv;
use crate::reward::quat_distance;
use crate::robot::ArmSide;
use crate::task::{ArmTask, Task};

/// Cycles the arms hold for a plan that took `plan_time_s`: the cycle it was started in is the
/// planner's own; every further cycle it needed, the arms wait.
pub fn cycles_waited(plan_time_s: f64, cycle_s: f64) -> u32 {
    (plan_time_s / cycle_s).ceil().max(1.0) as u32 - 1
}

/// [`RrtConnect`] replanning toward moving targets.
#[derive(Clone, Debug)]
pub struct RrtReplan {
    inner: RrtConnect,
    pos_tolerance_m: f64,
    quat_tolerance: f64,
    /// The targets the current plan ends at.
    planned_for: [Isometry3<f64>; 2],
    /// Cycles still to hold for the last plan.
    waiting: u32,
    stats: Replanning,
}

impl RrtReplan {
    /// Replans whenever a target moved by more than `curriculum`'s tolerances.
    pub fn new(config: RrtConfig, curriculum: &Curriculum) -> Self {
        Self {
            inner: RrtConnect::new(config),
            pos_tolerance_m: curriculum.pos_tolerance_m,
            quat_tolerance: curriculum.quat_tolerance,
            planned_for: [Isometry3::identity(); 2],
            waiting: 0,
            stats: Replanning::default(),
        }
    }

    /// Plans from the current joints to the env's current targets.
    fn plan_now(&mut self, env: &DualArmEnv) -> bool {
        let arm = |side: ArmSide| ArmTask {
            start_joints: *env.joints(side),
            target_joints: *env.target_joints(side),
            target_tool: env.target_tool(side),
        };
        self.planned_for = ArmSide::BOTH.map(|s| env.target_tool(s));
        let task = Task {
            right: arm(ArmSide::Right),
            left: arm(ArmSide::Left),
        };
        self.inner.plan(env, &task)
    }

    /// Whether either target left the tolerances of where the current plan ends.
    fn target_moved(&self, env: &DualArmEnv) -> bool {
        ArmSide::BOTH.into_iter().enumerate().any(|(i, side)| {
            let (now, planned) = (env.target_tool(side), &self.planned_for[i]);
            let moved = (now.translation.vector - planned.translation.vector).norm();
            let q = |r: &Isometry3<f64>| quat_array(&r.rotation);
            moved > self.pos_tolerance_m
                || quat_distance(&q(&now), &q(planned)) > self.quat_tolerance
        })
    }
}

fn hold(env: &DualArmEnv) -> Command {
    Command::Joints([*env.joints(ArmSide::Right), *env.joints(ArmSide::Left)])
}

impl Planner for RrtReplan {
    fn name(&self) -> &str {
        "rrt-connect"
    }

    fn takes_turns(&self) -> bool {
        true
    }

    fn plan(&mut self, env: &DualArmEnv, _task: &Task) -> bool {
        self.stats = Replanning::default();
        self.waiting = 0;
        self.plan_now(env);
        // A failed first plan is retried as the targets move.
        true
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        if self.waiting > 0 {
            self.waiting -= 1;
            return hold(env);
        }
        if self.target_moved(env) || self.inner.path().is_none() {
            let started = Instant::now();
            self.plan_now(env);
            let wait = cycles_waited(started.elapsed().as_secs_f64(), env.config().cycle_s);
            self.stats.replans += 1;
            self.stats.deadline_misses += u32::from(wait > 0);
            self.stats.wait_cycles += wait;
            if wait > 0 {
                // This cycle is the plan's too.
                self.waiting = wait - 1;
                return hold(env);
            }
        }
        self.inner.command(env)
    }

    fn replanning(&self) -> Replanning {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::cycles_waited;

    #[test]
    fn a_plan_within_the_cycle_costs_no_wait_and_each_further_cycle_one() {
        assert_eq!(cycles_waited(0.0, 0.008), 0);
        assert_eq!(cycles_waited(0.0079, 0.008), 0);
        assert_eq!(cycles_waited(0.0081, 0.008), 1);
        assert_eq!(cycles_waited(0.026, 0.008), 3);
    }
}
