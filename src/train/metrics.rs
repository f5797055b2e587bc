//! Training metrics: per-round records (`rounds.csv`), per-interval rows (`metrics.csv`) and the
//! recent success and event rates shown in the progress bar.

use std::collections::VecDeque;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use dual_arm_env::env::Events;
use serde::{Deserialize, Serialize};

use super::run_dir::{METRICS_FILE, ROUNDS_FILE};
use crate::sac::UpdateStats;

/// One finished round of one environment.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RoundRecord {
    /// Vector step at which the round ended.
    pub step: u64,
    /// Which environment.
    pub env_index: usize,
    /// Cycles the round lasted.
    pub cycles: usize,
    /// Both arms reached their targets (not truncated).
    pub success: bool,
    /// Events of any cycle of the round, per arm (right, left).
    pub events: [Events; 2],
    /// Sum of each arm's rewards over its active cycles.
    pub reward_sum: [f64; 2],
    /// Whether each arm reached its target (a round succeeds when both do; absent in
    /// checkpoints written before it existed).
    #[serde(default)]
    pub reached: [bool; 2],
}

/// Share of rounds with at least one event of each kind (either arm), and the success share.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Rates {
    /// Rounds in the window.
    pub rounds: usize,
    /// Both arms reached.
    pub success: f64,
    /// At least one self-collision event.
    pub self_collision: f64,
    /// At least one joint-limit event.
    pub joint_limit: f64,
    /// At least one reach event.
    pub reach: f64,
    /// At least one singularity (speed-clamp) event.
    pub singularity: f64,
}

impl Rates {
    /// The rates over some rounds.
    pub fn over<'a>(rounds: impl IntoIterator<Item = &'a RoundRecord>) -> Self {
        let mut r = Rates::default();
        for rec in rounds {
            let mut e = rec.events[0];
            e.merge(&rec.events[1]);
            r.rounds += 1;
            r.success += f64::from(u8::from(rec.success));
            r.self_collision += f64::from(u8::from(e.self_collision));
            r.joint_limit += f64::from(u8::from(e.joint_limit));
            r.reach += f64::from(u8::from(e.reach));
            r.singularity += f64::from(u8::from(e.singularity));
        }
        if r.rounds > 0 {
            let n = r.rounds as f64;
            r.success /= n;
            r.self_collision /= n;
            r.joint_limit /= n;
            r.reach /= n;
            r.singularity /= n;
        }
        r
    }
}

/// Means of one agent's update statistics over an interval.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LossMeans {
    /// Updates averaged.
    pub count: u64,
    /// J_V.
    pub v_loss: f64,
    /// J_Q1.
    pub q1_loss: f64,
    /// J_Q2.
    pub q2_loss: f64,
    /// J_π.
    pub policy_loss: f64,
    /// J(α).
    pub alpha_loss: f64,
    /// α.
    pub alpha: f64,
    /// min(Q1, Q2).
    pub mean_q: f64,
    /// −log π.
    pub entropy: f64,
}

impl LossMeans {
    /// Adds one update.
    pub fn add(&mut self, s: &UpdateStats) {
        self.count += 1;
        self.v_loss += f64::from(s.v_loss);
        self.q1_loss += f64::from(s.q1_loss);
        self.q2_loss += f64::from(s.q2_loss);
        self.policy_loss += f64::from(s.policy_loss);
        self.alpha_loss += f64::from(s.alpha_loss);
        self.alpha += f64::from(s.alpha);
        self.mean_q += f64::from(s.mean_q);
        self.entropy += f64::from(s.entropy);
    }

    /// The means (all zero without updates).
    pub fn mean(&self) -> [f64; 8] {
        let n = self.count.max(1) as f64;
        [
            self.v_loss / n,
            self.q1_loss / n,
            self.q2_loss / n,
            self.policy_loss / n,
            self.alpha_loss / n,
            self.alpha / n,
            self.mean_q / n,
            self.entropy / n,
        ]
    }
}

/// Names of the per-agent loss columns, in [`LossMeans::mean`] order.
pub const LOSS_NAMES: [&str; 8] = [
    "v_loss",
    "q1_loss",
    "q2_loss",
    "policy_loss",
    "alpha_loss",
    "alpha",
    "mean_q",
    "entropy",
];

/// One row of `metrics.csv`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IntervalRow {
    /// Vector steps done.
    pub step: u64,
    /// Transitions stored per agent (right, left).
    pub transitions: [u64; 2],
    /// Rounds completed or truncated so far.
    pub rounds: u64,
    /// Gradient steps per agent so far.
    pub updates: u64,
    /// Seconds since the run (first) started.
    pub wall_s: f64,
    /// Environment cycles (all environments) per second over the interval.
    pub env_steps_per_s: f64,
    /// Gradient steps per agent per second over the interval.
    pub updates_per_s: f64,
    /// Rates over the recent rounds.
    pub recent: Rates,
    /// Curriculum: position tolerance (m), quaternion tolerance, S.
    pub curriculum: [f64; 3],
    /// Loss means of the interval (right, left).
    pub losses: [[f64; 8]; 2],
    /// Mean reward per active cycle over the interval (right, left).
    pub mean_reward: [f64; 2],
}

/// The columns of `metrics.csv`.
pub fn csv_header() -> String {
    let mut cols: Vec<String> = [
        "step",
        "transitions_right",
        "transitions_left",
        "rounds",
        "updates",
        "wall_s",
        "env_steps_per_s",
        "updates_per_s",
        "recent_rounds",
        "success_rate",
        "self_collision_rate",
        "joint_limit_rate",
        "reach_rate",
        "singularity_rate",
        "pos_tolerance_m",
        "quat_tolerance",
        "range_s",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for arm in ["right", "left"] {
        cols.extend(LOSS_NAMES.iter().map(|n| format!("{arm}_{n}")));
    }
    cols.push("right_mean_reward".into());
    cols.push("left_mean_reward".into());
    cols.join(",")
}

impl IntervalRow {
    /// The CSV line (no newline).
    pub fn csv(&self) -> String {
        let r = &self.recent;
        let mut v: Vec<String> = vec![
            self.step.to_string(),
            self.transitions[0].to_string(),
            self.transitions[1].to_string(),
            self.rounds.to_string(),
            self.updates.to_string(),
            format!("{:.3}", self.wall_s),
            format!("{:.1}", self.env_steps_per_s),
            format!("{:.2}", self.updates_per_s),
            r.rounds.to_string(),
        ];
        for x in [
            r.success,
            r.self_collision,
            r.joint_limit,
            r.reach,
            r.singularity,
        ] {
            v.push(format!("{x}"));
        }
        v.extend(self.curriculum.iter().map(|x| format!("{x}")));
        for arm in &self.losses {
            v.extend(arm.iter().map(|x| format!("{x}")));
        }
        v.extend(self.mean_reward.iter().map(|x| format!("{x}")));
        v.join(",")
    }

    /// Parses a line written by [`Self::csv`].
    pub fn parse(line: &str) -> Option<Self> {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 17 + 16 + 2 {
            return None;
        }
        let num = |i: usize| f[i].parse::<f64>().ok();
        let int = |i: usize| f[i].parse::<u64>().ok();
        let mut losses = [[0.0; 8]; 2];
        for (a, arm) in losses.iter_mut().enumerate() {
            for (k, x) in arm.iter_mut().enumerate() {
                *x = num(17 + 8 * a + k)?;
            }
        }
        Some(Self {
            step: int(0)?,
            transitions: [int(1)?, int(2)?],
            rounds: int(3)?,
            updates: int(4)?,
            wall_s: num(5)?,
            env_steps_per_s: num(6)?,
            updates_per_s: num(7)?,
            recent: Rates {
                rounds: f[8].parse().ok()?,
                success: num(9)?,
                self_collision: num(10)?,
                joint_limit: num(11)?,
                reach: num(12)?,
                singularity: num(13)?,
            },
            curriculum: [num(14)?, num(15)?, num(16)?],
            losses,
            mean_reward: [num(33)?, num(34)?],
        })
    }
}

/// Reads every row of a `metrics.csv`.
pub fn read_metrics(path: &Path) -> std::io::Result<Vec<IntervalRow>> {
    let file = File::open(path)?;
    let mut rows = Vec::new();
    for line in BufReader::new(file).lines().skip(1) {
        if let Some(row) = IntervalRow::parse(&line?) {
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Keeps the header and the rows of a `metrics.csv` / `rounds.csv` whose first column (the step)
/// is at most `step`; rewrites the file durably. A last line without its newline (a process killed
/// while writing it) is dropped. A missing file is left missing.
pub fn truncate_after_step(path: &Path, step: u64) -> std::io::Result<()> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    };
    let mut kept = String::with_capacity(text.len());
    let whole_lines = text.split_inclusive('\n').filter(|l| l.ends_with('\n'));
    for (i, line) in whole_lines
        .map(|l| l.trim_end_matches(['\n', '\r']))
        .enumerate()
    {
        let row_step = line.split(',').next().and_then(|s| s.parse::<u64>().ok());
        if i == 0 || row_step.is_some_and(|s| s <= step) {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    if kept.len() == text.len() {
        return Ok(());
    }
    crate::durable::write_file(path, kept.as_bytes())
}

/// The CSV header of `rounds.csv`.
pub const ROUNDS_HEADER: &str = "step,env,cycles,success,right_self_collision,right_joint_limit,right_reach,right_singularity,left_self_collision,left_joint_limit,left_reach,left_singularity,right_reward_sum,left_reward_sum,right_reached,left_reached";

fn round_csv(r: &RoundRecord) -> String {
    let b = |x: bool| u8::from(x).to_string();
    let e = |e: &Events| {
        [
            b(e.self_collision),
            b(e.joint_limit),
            b(e.reach),
            b(e.singularity),
        ]
        .join(",")
    };
    format!(
        "{},{},{},{},{},{},{},{},{},{}",
        r.step,
        r.env_index,
        r.cycles,
        b(r.success),
        e(&r.events[0]),
        e(&r.events[1]),
        r.reward_sum[0],
        r.reward_sum[1],
        b(r.reached[0]),
        b(r.reached[1])
    )
}

/// Appends to `metrics.csv` and `rounds.csv` and keeps the recent-round window.
pub struct MetricsLog {
    metrics: BufWriter<File>,
    rounds: BufWriter<File>,
    recent: VecDeque<RoundRecord>,
    window: usize,
}

fn open_csv(path: &Path, header: &str, resume: bool) -> std::io::Result<BufWriter<File>> {
    let fresh = !(resume && path.exists());
    let file = OpenOptions::new()
        .create(true)
        .append(!fresh)
        .write(true)
        .truncate(fresh)
        .open(path)?;
    let mut w = BufWriter::new(file);
    if fresh {
        writeln!(w, "{header}")?;
    }
    Ok(w)
}

impl MetricsLog {
    /// Opens the two CSV files in `dir` (appending on resume) with a window of `window` rounds.
    pub fn open(
        dir: &Path,
        window: usize,
        resume: bool,
        recent: Vec<RoundRecord>,
    ) -> std::io::Result<Self> {
        Ok(Self {
            metrics: open_csv(&dir.join(METRICS_FILE), &csv_header(), resume)?,
            rounds: open_csv(&dir.join(ROUNDS_FILE), ROUNDS_HEADER, resume)?,
            recent: recent.into_iter().collect(),
            window,
        })
    }

    /// Records a finished round.
    pub fn round(&mut self, record: RoundRecord) -> std::io::Result<()> {
        writeln!(self.rounds, "{}", round_csv(&record))?;
        if self.recent.len() == self.window {
            self.recent.pop_front();
        }
        self.recent.push_back(record);
        Ok(())
    }

    /// Rates over the recent rounds.
    pub fn recent_rates(&self) -> Rates {
        Rates::over(&self.recent)
    }

    /// The recent rounds (for checkpoints).
    pub fn recent_rounds(&self) -> Vec<RoundRecord> {
        self.recent.iter().copied().collect()
    }

    /// Writes an interval row.
    pub fn interval(&mut self, row: &IntervalRow) -> std::io::Result<()> {
        writeln!(self.metrics, "{}", row.csv())
    }

    /// Flushes both files.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.metrics.flush()?;
        self.rounds.flush()
    }

    /// Flushes both files and `fsync`s them: what a checkpoint's step has logged survives a
    /// power cut once the checkpoint does.
    pub fn sync(&mut self) -> std::io::Result<()> {
        self.flush()?;
        self.metrics.get_ref().sync_all()?;
        self.rounds.get_ref().sync_all()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round(success: bool, right: Events, left: Events) -> RoundRecord {
        RoundRecord {
            step: 1,
            env_index: 0,
            cycles: 10,
            success,
            events: [right, left],
            reward_sum: [0.0, 0.0],
            reached: [success, success],
        }
    }

    #[test]
    fn rates_count_rounds_with_an_event_of_either_arm() {
        let none = Events::default();
        let col = Events {
            self_collision: true,
            ..none
        };
        let lim = Events {
            joint_limit: true,
            ..none
        };
        let both = Events {
            self_collision: true,
            singularity: true,
            ..none
        };
        let rounds = [
            round(true, none, none),
            round(false, col, col),
            round(true, none, lim),
            round(false, both, lim),
        ];
        let r = Rates::over(&rounds);
        assert_eq!(r.rounds, 4);
        assert_eq!(r.success, 0.5);
        assert_eq!(r.self_collision, 0.5); // rounds 2 and 4; both arms in round 2 count once
        assert_eq!(r.joint_limit, 0.5);
        assert_eq!(r.singularity, 0.25);
        assert_eq!(r.reach, 0.0);
    }

    #[test]
    fn rows_after_the_checkpoint_step_are_dropped_on_resume() {
        let path = std::env::temp_dir().join(format!("metrics-trunc-{}.csv", std::process::id()));
        std::fs::write(&path, "step,x\n100,a\n200,b\n300,c\n").unwrap();
        truncate_after_step(&path, 200).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "step,x\n100,a\n200,b\n"
        );
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn interval_rows_round_trip_through_csv() {
        let row = IntervalRow {
            step: 1000,
            transitions: [3900, 3850],
            rounds: 12,
            updates: 125,
            wall_s: 12.5,
            env_steps_per_s: 320.0,
            updates_per_s: 10.0,
            recent: Rates {
                rounds: 12,
                success: 0.25,
                self_collision: 1.0 / 3.0,
                joint_limit: 0.0,
                reach: 0.5,
                singularity: 0.75,
            },
            curriculum: [0.0795, 0.39, 0.504],
            losses: [[1.0, 2.0, 3.0, -4.0, 0.0, 0.2, -10.5, 3.25], [0.5; 8]],
            mean_reward: [-1.75, -2.0],
        };
        assert_eq!(
            csv_header().split(',').count(),
            row.csv().split(',').count()
        );
        assert_eq!(IntervalRow::parse(&row.csv()), Some(row));
    }
}
