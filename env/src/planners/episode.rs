//! The evaluation episode (SPEC §8): one task, one planner, stepped through the environment until
//! both arms are within the tolerances or the round times out (`max_steps`); events never stop
//! it, they are counted by kind.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::planner::{Command, Planner, Replanning};
use crate::curriculum::Curriculum;
use crate::env::{DualArmEnv, EnvError, Events};
use crate::robot::ArmSide;
use crate::task::Task;

/// Cycles with at least one event of each kind (either arm).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EventCycles {
    /// Cycles with a self-collision hold.
    pub self_collision: u32,
    /// Cycles with a joint-limit hold.
    pub joint_limit: u32,
    /// Cycles with a reach hold.
    pub reach: u32,
    /// Cycles with a singularity clamp.
    pub singularity: u32,
}

impl EventCycles {
    fn count(&mut self, e: &Events) {
        self.self_collision += u32::from(e.self_collision);
        self.joint_limit += u32::from(e.joint_limit);
        self.reach += u32::from(e.reach);
        self.singularity += u32::from(e.singularity);
    }
}

/// One arm's event kinds in one episode, counted two ways.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArmEvents {
    /// Kinds on at least one cycle (the tables' count, SPEC §8).
    pub any: Events,
    /// Kinds as the authors' evaluation script (`train/src/test_run.py`) counts them: a
    /// self-collision, joint-limit or reach event on two consecutive cycles; a singularity
    /// clamp on a cycle after the first six that the arm outlives by a cycle.
    pub authors: Events,
}

/// The per-arm state of [`ArmEvents::authors`] across cycles.
#[derive(Clone, Copy, Debug, Default)]
struct AuthorsCount {
    last: Events,
    singularity_pending: bool,
}

impl AuthorsCount {
    /// Adds the arm's events `e` of cycle `cycle` (1-based) to `tally`.
    fn count(&mut self, tally: &mut ArmEvents, e: &Events, cycle: usize) {
        tally.any.merge(e);
        let a = &mut tally.authors;
        a.self_collision |= e.self_collision && self.last.self_collision;
        a.joint_limit |= e.joint_limit && self.last.joint_limit;
        a.reach |= e.reach && self.last.reach;
        // test_run.py: from its seventh cycle on (`__ > 5`), a flagged cycle arms the count and
        // any later cycle of the arm records it.
        a.singularity |= self.singularity_pending;
        self.singularity_pending |= cycle > 6 && e.singularity;
        self.last = *e;
    }
}

/// What to keep of an episode beyond its record.
#[derive(Clone, Copy, Debug, Default)]
pub struct EpisodeOptions {
    /// Keep both arms' joints at every cycle (for trajectory pictures) (default: false).
    pub record_trajectory: bool,
}

/// The outcome of one task for one planner.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Index of the task in its scenario's list.
    pub task_index: usize,
    /// Both arms ended within the tolerances before the timeout.
    pub success: bool,
    /// The planner found a plan (always true for reactive planners).
    pub planned: bool,
    /// Cycles run.
    pub cycles: usize,
    /// Cycle (1-based) at which each arm [right, left] reached its target, if it did.
    pub reached_cycle: [Option<usize>; 2],
    /// Event kinds that happened at least once (either arm).
    pub events: Events,
    /// Cycles with each event kind.
    pub event_cycles: EventCycles,
    /// Each arm's event kinds [right, left], up to the cycle it reached.
    pub arm_events: [ArmEvents; 2],
    /// Time until both arms reached (s), on success.
    pub time_to_target_s: Option<f64>,
    /// Length of each tool's path [right, left] (m).
    pub path_length_m: [f64; 2],
    /// Wall time of the planning phase (s).
    pub plan_time_s: f64,
    /// Mean wall time of one cycle's command (s).
    pub command_time_per_cycle_s: f64,
    /// Replanning's cost (planners that replan while they act).
    #[serde(default)]
    pub replanning: Replanning,
    /// In a pick-place round: the picks, and how the arms waited (`reached_cycle` is when each
    /// arm's whole cycle was complete).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pick_place: Option<PickPlaceStats>,
    /// With moving targets: both tools' errors after every cycle the targets moved.
    #[serde(skip)]
    pub tracking: Option<Tracking>,
    /// Joints [right, left] at the start and after every cycle, if recorded.
    #[serde(skip)]
    pub trajectory: Option<Vec<[[f64; 7]; 2]>>,
}

/// Both tools' distance from their moving targets, after each cycle they moved (both arms'
/// values, right then left per cycle).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tracking {
    /// Position error (m).
    pub position_m: Vec<f32>,
    /// Orientation error: the angle of the rotation from tool to target (rad).
    pub angle_rad: Vec<f32>,
}

/// A tool that moves less than this in a cycle (m) while a pose is pending waits (0.03 m/s).
pub const WAIT_MOVE_M: f64 = 0.25e-3;
/// ... unless it is this close to its pose (m): the last approach is slow, not a wait.
pub const WAIT_NEAR_M: f64 = 0.02;
/// Cycles of waiting that count as one wait (0.1 s).
pub const MIN_WAIT_CYCLES: u32 = 13;
/// Cycles both arms wait at once that make a deadlock (1 s).
pub const DEADLOCK_CYCLES: u32 = 125;

/// How the arms of a pick-place round waited. An arm waits in a cycle where a pose of its
/// cycle is pending and its tool moves less than [`WAIT_MOVE_M`] at more than [`WAIT_NEAR_M`]
/// from the pose, or where it holds for its turn (the turn-taking rule).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceStats {
    /// The picks [right, left] (0 = a, 1 = b, 2 = c).
    pub picks: [usize; 2],
    /// The picks conflict: the arms cannot be at both at once.
    pub conflicting: bool,
    /// When each arm's pick-and-place cycle was complete (s from the round's start).
    pub done_s: [Option<f64>; 2],
    /// Time each arm waited (s).
    pub wait_s: [f64; 2],
    /// Waits of at least [`MIN_WAIT_CYCLES`] of each arm.
    pub waits: [u32; 2],
    /// The longest run of cycles in which both arms waited.
    pub both_waiting_cycles: u32,
}

impl PickPlaceStats {
    /// Both arms waited at once for [`DEADLOCK_CYCLES`] or more.
    pub fn deadlock(&self) -> bool {
        self.both_waiting_cycles >= DEADLOCK_CYCLES
    }
}

/// [`PickPlaceStats`] as the cycles come.
#[derive(Default)]
struct WaitCount {
    stats: PickPlaceStats,
    wait_cycles: [u32; 2],
    run: [u32; 2],
    both: u32,
}

impl WaitCount {
    fn count(&mut self, waiting: [bool; 2]) {
        for (i, &waiting) in waiting.iter().enumerate() {
            if waiting {
                self.wait_cycles[i] += 1;
                self.run[i] += 1;
                if self.run[i] == MIN_WAIT_CYCLES {
                    self.stats.waits[i] += 1;
                }
            } else {
                self.run[i] = 0;
            }
        }
        self.both = if waiting[0] && waiting[1] {
            self.both + 1
        } else {
            0
        };
        self.stats.both_waiting_cycles = self.stats.both_waiting_cycles.max(self.both);
    }
}

/// Which arms wait in the cycle that moved the tools by `moved_m` (see [`PickPlaceStats`]).
fn pick_place_waiting(env: &DualArmEnv, moved_m: [f64; 2]) -> [bool; 2] {
    let Some(round) = env.pick_place_round() else {
        return [false; 2];
    };
    [0, 1].map(|i| {
        let side = ArmSide::BOTH[i];
        round.waiting_turn[i]
            || (!round.stage[i].holds()
                && !env.reached(side)
                && moved_m[i] < WAIT_MOVE_M
                && env.pos_error_m(side) > WAIT_NEAR_M)
    })
}

/// The angle of the rotation between two unit quaternions [w, x, y, z] (rad).
pub fn rotation_angle_rad(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    2.0 * dot.abs().min(1.0).acos()
}

impl EpisodeRecord {
    /// The record with its wall-clock timings zeroed: what must be identical across runs.
    pub fn without_timing(&self) -> Self {
        Self {
            plan_time_s: 0.0,
            command_time_per_cycle_s: 0.0,
            ..self.clone()
        }
    }
}

fn joints_pair(env: &DualArmEnv) -> [[f64; 7]; 2] {
    [*env.joints(ArmSide::Right), *env.joints(ArmSide::Left)]
}

/// Runs `task` with `planner` in `env` (tolerances from `curriculum`, timeout the env's
/// `max_steps`).
pub fn run_episode(
    env: &mut DualArmEnv,
    task: &Task,
    task_index: usize,
    planner: &mut dyn Planner,
    curriculum: &Curriculum,
    options: EpisodeOptions,
) -> Result<EpisodeRecord, EnvError> {
    env.set_take_turns(planner.takes_turns());
    env.start_round(*task);
    let mut waits = env.pick_place_round().map(|r| WaitCount {
        stats: PickPlaceStats {
            picks: r.picks,
            conflicting: env
                .pick_place_cell()
                .is_some_and(|c| c.conflicts(r.picks[0], r.picks[1])),
            ..PickPlaceStats::default()
        },
        ..WaitCount::default()
    });
    let started = Instant::now();
    let planned = planner.plan(env, task);
    let plan_time_s = started.elapsed().as_secs_f64();
    let hold = Command::Joints(joints_pair(env));

    let mut trajectory = options.record_trajectory.then(|| vec![joints_pair(env)]);
    let mut events = Events::default();
    let mut event_cycles = EventCycles::default();
    let mut arm_events = [ArmEvents::default(); 2];
    let mut authors = [AuthorsCount::default(); 2];
    let mut reached_cycle = [None; 2];
    let mut path_length_m = [0.0; 2];
    let mut command_time_s = 0.0;
    let mut tracking = env.moving_cycles().map(|n| Tracking {
        position_m: Vec::with_capacity(2 * n),
        angle_rad: Vec::with_capacity(2 * n),
    });
    loop {
        let before = ArmSide::BOTH.map(|s| env.arm_fk(s).tool.translation.vector);
        let started = Instant::now();
        let command = if planned { planner.command(env) } else { hold };
        command_time_s += started.elapsed().as_secs_f64();
        let result = match command {
            Command::Actions(actions) => env.step(&actions, curriculum)?,
            Command::Joints(joints) => env.step_joints(&joints, curriculum)?,
        };
        for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
            let arm = result.arm(side);
            events.merge(&arm.events);
            if reached_cycle[i].is_none() {
                authors[i].count(&mut arm_events[i], &arm.events, result.cycle_in_round);
            }
            path_length_m[i] += (env.arm_fk(side).tool.translation.vector - before[i]).norm();
            if arm.terminated {
                reached_cycle[i] = Some(result.cycle_in_round);
            }
        }
        if let Some(w) = &mut waits {
            let moved = [0, 1]
                .map(|i| (env.arm_fk(ArmSide::BOTH[i]).tool.translation.vector - before[i]).norm());
            w.count(pick_place_waiting(env, moved));
        }
        let mut cycle_events = result.right.events;
        cycle_events.merge(&result.left.events);
        event_cycles.count(&cycle_events);
        if let Some(t) = &mut trajectory {
            t.push(joints_pair(env));
        }
        if let Some(t) = &mut tracking
            && env
                .moving_cycles()
                .is_some_and(|n| result.cycle_in_round <= n)
        {
            for side in ArmSide::BOTH {
                t.position_m.push(env.pos_error_m(side) as f32);
                let target = env.goal(side).pose.quat;
                t.angle_rad
                    .push(rotation_angle_rad(&env.tool_quat(side), &target) as f32);
            }
        }
        if result.round_ended {
            let cycles = result.cycle_in_round;
            return Ok(EpisodeRecord {
                task_index,
                success: result.round_succeeded,
                planned,
                cycles,
                reached_cycle,
                events,
                event_cycles,
                arm_events,
                time_to_target_s: result
                    .round_succeeded
                    .then(|| cycles as f64 * env.config().cycle_s),
                path_length_m,
                plan_time_s,
                command_time_per_cycle_s: command_time_s / cycles as f64,
                replanning: planner.replanning(),
                pick_place: waits.map(|w| {
                    let dt = env.config().cycle_s;
                    PickPlaceStats {
                        done_s: reached_cycle.map(|c| c.map(|c| c as f64 * dt)),
                        wait_s: w.wait_cycles.map(|c| f64::from(c) * dt),
                        ..w.stats
                    }
                }),
                tracking,
                trajectory,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn events(self_collision: bool, joint_limit: bool, singularity: bool) -> Events {
        Events {
            self_collision,
            joint_limit,
            singularity,
            ..Events::default()
        }
    }

    /// Counts a cycle sequence (cycle 1 first) the way `run_episode` does for one arm.
    fn tally(cycles: &[Events]) -> ArmEvents {
        let mut tally = ArmEvents::default();
        let mut count = AuthorsCount::default();
        for (i, e) in cycles.iter().enumerate() {
            count.count(&mut tally, e, i + 1);
        }
        tally
    }

    #[test]
    fn the_authors_count_needs_two_consecutive_cycles_and_skips_six_for_singularity() {
        let none = Events::default();
        // Self-collision and joint limit on alternating cycles, a clamp on cycles 1–6: each kind
        // on some cycle, none as test_run.py counts.
        let mut cycles = vec![
            events(true, false, true),
            events(false, true, true),
            events(true, false, true),
            events(false, true, true),
            none,
            events(false, false, true),
        ];
        let t = tally(&cycles);
        assert_eq!(t.any, events(true, true, true));
        assert_eq!(t.authors, none);
        // A joint-limit event on cycles 7 and 8: counted. A clamp on cycle 9, the arm's last:
        // not counted (nothing records it); one more cycle records it.
        cycles.extend([events(false, true, false), events(false, true, false)]);
        assert_eq!(tally(&cycles).authors, events(false, true, false));
        cycles.push(events(false, false, true));
        assert_eq!(tally(&cycles).authors, events(false, true, false));
        cycles.push(none);
        assert_eq!(tally(&cycles).authors, events(false, true, true));
    }
}
