//! `PlannerSummary`: the rates and means of Tables 5–7 from a list of episode records.

use dual_arm_env::env::Events;
use dual_arm_env::planners::{EpisodeRecord, PickPlaceStats, Tracking};
use serde::{Deserialize, Serialize};

/// One planner on one scenario's task list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannerSummary {
    /// Planner name.
    pub planner: String,
    /// Tasks run.
    pub tasks: usize,
    /// Share of tasks with both arms at their targets before the timeout (%).
    pub success_pct: f64,
    /// Share of tasks with at least one self-collision event (%).
    pub self_collision_pct: f64,
    /// Share of tasks with at least one joint-limit event (%).
    pub joint_limit_pct: f64,
    /// Share of tasks with at least one reach event (%).
    pub reach_pct: f64,
    /// Share of tasks with at least one singularity event (%).
    pub singularity_pct: f64,
    /// Share of arms (two per task) that reached their target (%).
    pub arm_reached_pct: f64,
    /// Shares of arms with each event kind on at least one cycle (%).
    pub per_arm: EventShares,
    /// Shares of arms with each event kind as the authors' evaluation script counts them
    /// ([`dual_arm_env::planners::ArmEvents::authors`]) (%).
    pub per_arm_authors: EventShares,
    /// Mean time until both arms reached, over the successful tasks (s); `None` without any.
    pub mean_time_to_target_s: Option<f64>,
    /// Mean tool path length per arm, over the successful tasks (m); `None` without any.
    pub mean_path_length_m: Option<f64>,
    /// Tasks for which the planner found no plan (offline planners).
    pub plan_failures: usize,
    /// Mean planning time per task (ms).
    pub mean_plan_time_ms: f64,
    /// Mean command time per cycle (ms), averaged over the tasks.
    pub mean_cycle_time_ms: f64,
    /// With moving targets: both tools' errors over every cycle the targets moved, all tasks
    /// pooled.
    #[serde(default)]
    pub tracking: Option<TrackingSummary>,
    /// Replans, deadline misses and cycles waited for plans, per task (replanning planners).
    #[serde(default)]
    pub replanning_per_task: ReplanningShares,
    /// In the pick-place cell: cycles completed, their times, waits and deadlocks.
    #[serde(default)]
    pub pick_place: Option<PickPlaceSummary>,
}

/// A planner in the pick-place cell, over its rounds (two arm cycles per round).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPlaceSummary {
    /// Arms' pick-and-place cycles complete within the time limit (%).
    pub cycles_completed_pct: f64,
    /// Rounds whose picks conflict.
    pub conflicting_rounds: usize,
    /// Of their cycles, those complete (%).
    pub conflicting_completed_pct: f64,
    /// Time of a complete cycle from the round's start: mean and p95 (s).
    pub cycle_time_mean_s: f64,
    /// See `cycle_time_mean_s`.
    pub cycle_time_p95_s: f64,
    /// Rounds without any self-collision event (%).
    pub collision_free_pct: f64,
    /// Rounds in which both arms waited at once for 1 s or more.
    pub deadlocks: usize,
    /// Waits (≥ 0.1 s) per round, both arms.
    pub waits_per_round: f64,
    /// Time waited per round, both arms (s).
    pub wait_s_per_round: f64,
    /// The same per pair of picks drawn, in the order [right, left] = (a, b), (a, c), …: the
    /// cell is the same in every round but for the pair, so a deterministic planner's rounds of
    /// one pair are one outcome repeated.
    #[serde(default)]
    pub pairs: Vec<PickPairSummary>,
}

/// A planner's rounds of one pair of picks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickPairSummary {
    /// The picks [right, left] (0 = a, 1 = b, 2 = c).
    pub picks: [usize; 2],
    /// The picks conflict.
    pub conflicting: bool,
    /// Rounds that drew this pair.
    pub rounds: usize,
    /// Arms' cycles complete (%).
    pub cycles_completed_pct: f64,
    /// Rounds without any self-collision event (%).
    pub collision_free_pct: f64,
    /// Rounds with a deadlock.
    pub deadlocks: usize,
    /// Mean time of each arm's complete cycles [right, left] (s); `None` where none was.
    pub cycle_time_mean_s: [Option<f64>; 2],
}

impl PickPairSummary {
    /// Per pair of picks drawn, pairs in the order of `picks`.
    fn of(rounds: &[Round]) -> Vec<Self> {
        let mut pairs: Vec<[usize; 2]> = rounds.iter().map(|(_, p)| p.picks).collect();
        pairs.sort_unstable();
        pairs.dedup();
        pairs
            .into_iter()
            .map(|picks| {
                let of_pair: Vec<Round> = rounds
                    .iter()
                    .filter(|(_, p)| p.picks == picks)
                    .copied()
                    .collect();
                let n = of_pair.len();
                let arm_time = |arm: usize| mean(of_pair.iter().filter_map(|(_, p)| p.done_s[arm]));
                Self {
                    picks,
                    conflicting: of_pair.iter().any(|(_, p)| p.conflicting),
                    rounds: n,
                    cycles_completed_pct: cycles_completed_pct(&of_pair),
                    collision_free_pct: collision_free_pct(&of_pair),
                    deadlocks: deadlocks(&of_pair),
                    cycle_time_mean_s: [arm_time(0), arm_time(1)],
                }
            })
            .collect()
    }
}

/// A pick-place round: its record and the cell's statistics.
type Round<'a> = (&'a EpisodeRecord, &'a PickPlaceStats);

/// Of the rounds' arm cycles, those complete (%).
fn cycles_completed_pct(rounds: &[Round]) -> f64 {
    let done: usize = rounds
        .iter()
        .map(|(_, p)| p.done_s.iter().filter(|d| d.is_some()).count())
        .sum();
    pct(done, 2 * rounds.len())
}

/// Rounds without any self-collision event (%).
fn collision_free_pct(rounds: &[Round]) -> f64 {
    let free = rounds
        .iter()
        .filter(|(r, _)| !r.events.self_collision)
        .count();
    pct(free, rounds.len())
}

/// Rounds with a deadlock.
fn deadlocks(rounds: &[Round]) -> usize {
    rounds.iter().filter(|(_, p)| p.deadlock()).count()
}

impl PickPlaceSummary {
    /// Over the records of pick-place rounds (`None` if none is one).
    fn of(records: &[EpisodeRecord]) -> Option<Self> {
        let rounds: Vec<Round> = records
            .iter()
            .filter_map(|r| Some((r, r.pick_place.as_ref()?)))
            .collect();
        if rounds.is_empty() {
            return None;
        }
        let conflicting: Vec<Round> = rounds
            .iter()
            .filter(|(_, p)| p.conflicting)
            .copied()
            .collect();
        let times: Vec<f32> = rounds
            .iter()
            .flat_map(|(_, p)| p.done_s.iter().flatten().map(|&t| t as f32))
            .collect();
        let (cycle_time_mean_s, cycle_time_p95_s) = mean_and_p95(&times).unwrap_or((0.0, 0.0));
        Some(Self {
            cycles_completed_pct: cycles_completed_pct(&rounds),
            conflicting_rounds: conflicting.len(),
            conflicting_completed_pct: cycles_completed_pct(&conflicting),
            cycle_time_mean_s,
            cycle_time_p95_s,
            collision_free_pct: collision_free_pct(&rounds),
            deadlocks: deadlocks(&rounds),
            waits_per_round: mean(
                rounds
                    .iter()
                    .map(|(_, p)| f64::from(p.waits[0] + p.waits[1])),
            )
            .unwrap_or(0.0),
            wait_s_per_round: mean(rounds.iter().map(|(_, p)| p.wait_s[0] + p.wait_s[1]))
                .unwrap_or(0.0),
            pairs: PickPairSummary::of(&rounds),
        })
    }
}

/// Tracking errors while the targets move: mean and 95th percentile (nearest rank).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackingSummary {
    /// Mean position error (m).
    pub position_mean_m: f64,
    /// 95th percentile of the position error (m).
    pub position_p95_m: f64,
    /// Mean orientation error (rad).
    pub angle_mean_rad: f64,
    /// 95th percentile of the orientation error (rad).
    pub angle_p95_rad: f64,
}

/// [`Replanning`](dual_arm_env::planners::Replanning) per task, averaged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ReplanningShares {
    /// Plans after the first.
    pub replans: f64,
    /// Plans that took longer than one cycle.
    pub deadline_misses: f64,
    /// Cycles the arms held while planning.
    pub wait_cycles: f64,
}

/// The mean and the nearest-rank 95th percentile of `values` (`None` when empty).
pub fn mean_and_p95(values: &[f32]) -> Option<(f64, f64)> {
    if values.is_empty() {
        return None;
    }
    let mut sorted = values.to_vec();
    sorted.sort_by(f32::total_cmp);
    let rank = (0.95 * sorted.len() as f64).ceil() as usize;
    let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / values.len() as f64;
    Some((mean, f64::from(sorted[rank.max(1) - 1])))
}

impl TrackingSummary {
    /// Pooled over the records that tracked moving targets (`None` if none did).
    fn of(records: &[EpisodeRecord]) -> Option<Self> {
        let pooled = |f: fn(&Tracking) -> &Vec<f32>| -> Vec<f32> {
            records
                .iter()
                .filter_map(|r| r.tracking.as_ref())
                .flat_map(|t| f(t).iter().copied())
                .collect()
        };
        let (position_mean_m, position_p95_m) = mean_and_p95(&pooled(|t| &t.position_m))?;
        let (angle_mean_rad, angle_p95_rad) = mean_and_p95(&pooled(|t| &t.angle_rad))?;
        Some(Self {
            position_mean_m,
            position_p95_m,
            angle_mean_rad,
            angle_p95_rad,
        })
    }
}

/// Shares with each event kind (%).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventShares {
    /// Self-collision.
    pub self_collision_pct: f64,
    /// Joint limit.
    pub joint_limit_pct: f64,
    /// Reach.
    pub reach_pct: f64,
    /// Singularity.
    pub singularity_pct: f64,
}

impl EventShares {
    /// The shares of `events` with each kind.
    fn of<'a>(events: impl Iterator<Item = &'a Events> + Clone) -> Self {
        let n = events.clone().count();
        let share = |f: fn(&Events) -> bool| pct(events.clone().filter(|e| f(e)).count(), n);
        Self {
            self_collision_pct: share(|e| e.self_collision),
            joint_limit_pct: share(|e| e.joint_limit),
            reach_pct: share(|e| e.reach),
            singularity_pct: share(|e| e.singularity),
        }
    }
}

fn pct(count: usize, n: usize) -> f64 {
    if n == 0 {
        0.0
    } else {
        100.0 * count as f64 / n as f64
    }
}

fn mean(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    (n > 0).then(|| sum / n as f64)
}

impl PlannerSummary {
    /// The summary of `records` (one per task).
    pub fn from_records(planner: &str, records: &[EpisodeRecord]) -> Self {
        let n = records.len();
        let share = |f: fn(&EpisodeRecord) -> bool| pct(records.iter().filter(|r| f(r)).count(), n);
        let successes = || records.iter().filter(|r| r.success);
        let per_task = EventShares::of(records.iter().map(|r| &r.events));
        Self {
            planner: planner.to_string(),
            tasks: n,
            success_pct: share(|r| r.success),
            self_collision_pct: per_task.self_collision_pct,
            joint_limit_pct: per_task.joint_limit_pct,
            reach_pct: per_task.reach_pct,
            singularity_pct: per_task.singularity_pct,
            arm_reached_pct: pct(
                records
                    .iter()
                    .flat_map(|r| r.reached_cycle)
                    .filter(Option::is_some)
                    .count(),
                2 * n,
            ),
            per_arm: EventShares::of(
                records
                    .iter()
                    .flat_map(|r| r.arm_events.iter().map(|a| &a.any)),
            ),
            per_arm_authors: EventShares::of(
                records
                    .iter()
                    .flat_map(|r| r.arm_events.iter().map(|a| &a.authors)),
            ),
            mean_time_to_target_s: mean(successes().filter_map(|r| r.time_to_target_s)),
            mean_path_length_m: mean(
                successes().map(|r| 0.5 * (r.path_length_m[0] + r.path_length_m[1])),
            ),
            plan_failures: records.iter().filter(|r| !r.planned).count(),
            mean_plan_time_ms: mean(records.iter().map(|r| 1e3 * r.plan_time_s)).unwrap_or(0.0),
            mean_cycle_time_ms: mean(records.iter().map(|r| 1e3 * r.command_time_per_cycle_s))
                .unwrap_or(0.0),
            tracking: TrackingSummary::of(records),
            pick_place: PickPlaceSummary::of(records),
            replanning_per_task: ReplanningShares {
                replans: mean(records.iter().map(|r| f64::from(r.replanning.replans)))
                    .unwrap_or(0.0),
                deadline_misses: mean(
                    records
                        .iter()
                        .map(|r| f64::from(r.replanning.deadline_misses)),
                )
                .unwrap_or(0.0),
                wait_cycles: mean(records.iter().map(|r| f64::from(r.replanning.wait_cycles)))
                    .unwrap_or(0.0),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::mean_and_p95;

    #[test]
    fn the_95th_percentile_is_the_nearest_rank() {
        // 1..=100 shuffled: mean 50.5, the 95th value 95; 1..=10: rank ⌈9.5⌉ = 10.
        let mut v: Vec<f32> = (1..=100).map(|i| i as f32).collect();
        v.reverse();
        assert_eq!(mean_and_p95(&v), Some((50.5, 95.0)));
        let v: Vec<f32> = (1..=10).map(|i| i as f32).collect();
        assert_eq!(mean_and_p95(&v), Some((5.5, 10.0)));
        assert_eq!(mean_and_p95(&[]), None);
    }
}
