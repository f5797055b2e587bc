//! Table 8: a base and its ablations (issue 29) on one Table 5 task list, in the
//! paper's layout with the paper's numbers beside ours. Each run's row is read from its own
//! `config.toml` (which input group or reward term is off), never from its name, and every run
//! must draw the same tasks; rows with several runs (seeds) report their mean and min–max.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use dual_arm_env::config::{EnvConfig, Scenario};
use plotters::prelude::*;
use serde::Serialize;

use super::results::create_dir;
use super::{EvalError, EvalOptions, PlannerKind, PlannerSummary, evaluate};

/// A row of Table 8: the input group or reward term the run trained without. Two bases: all
/// inputs (the paper's; `All` and one group off) and all but quat_rev (`default.toml`'s:
/// `NoQuatrev`, and one more group off, `No…NoQuatrev`, beside the paper's row without that
/// group, the nearest the paper measured).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Table8Row {
    /// Without J_info.
    NoJinfo,
    /// Without J_info and quat_rev.
    #[serde(rename = "no-jinfo-no-quatrev")]
    NoJinfoNoQuatrev,
    /// Without R_lim.
    NoRlim,
    /// Without R_lim and quat_rev.
    #[serde(rename = "no-rlim-no-quatrev")]
    NoRlimNoQuatrev,
    /// Without θ_tar.
    NoThetatar,
    /// Without θ_tar and quat_rev.
    #[serde(rename = "no-thetatar-no-quatrev")]
    NoThetatarNoQuatrev,
    /// Without quat_rev (`configs/default.toml`).
    NoQuatrev,
    /// Without the reward's constant term.
    NoConstant,
    /// Without the reward's constant term and quat_rev.
    #[serde(rename = "no-constant-no-quatrev")]
    NoConstantNoQuatrev,
    /// Everything on (`configs/all-inputs.toml`, `configs/ablation-with-quatrev.toml`).
    All,
}

/// The switches a Table 8 row turns off, as `EnvConfig` keys.
const SWITCHES: [&str; 5] = [
    "env.observation.j_info",
    "env.observation.r_lim",
    "env.observation.theta_tar",
    "env.observation.quat_rev",
    "env.reward.constant_term",
];

impl Table8Row {
    /// The rows in the paper's order, each base's rows in the same places (default.toml's base
    /// in quat_rev's).
    pub const ROWS: [Table8Row; 10] = [
        Table8Row::NoJinfo,
        Table8Row::NoJinfoNoQuatrev,
        Table8Row::NoRlim,
        Table8Row::NoRlimNoQuatrev,
        Table8Row::NoThetatar,
        Table8Row::NoThetatarNoQuatrev,
        Table8Row::NoQuatrev,
        Table8Row::NoConstant,
        Table8Row::NoConstantNoQuatrev,
        Table8Row::All,
    ];

    /// The row's name (`configs/ablation-<name>.toml` where one ablates default.toml).
    pub fn name(self) -> &'static str {
        match self {
            Table8Row::NoJinfo => "no-jinfo",
            Table8Row::NoJinfoNoQuatrev => "no-jinfo-no-quatrev",
            Table8Row::NoRlim => "no-rlim",
            Table8Row::NoRlimNoQuatrev => "no-rlim-no-quatrev",
            Table8Row::NoThetatar => "no-thetatar",
            Table8Row::NoThetatarNoQuatrev => "no-thetatar-no-quatrev",
            Table8Row::NoQuatrev => "no-quatrev",
            Table8Row::NoConstant => "no-constant",
            Table8Row::NoConstantNoQuatrev => "no-constant-no-quatrev",
            Table8Row::All => "all",
        }
    }

    /// The row's label: the paper's Table 8 label, "(nor quat_rev)" added on default.toml's base.
    pub fn paper_label(self) -> &'static str {
        match self {
            Table8Row::NoJinfo => "Network inputs without considering J_info",
            Table8Row::NoJinfoNoQuatrev => {
                "Network inputs without considering J_info (nor quat_rev)"
            }
            Table8Row::NoRlim => "Network inputs without considering R_lmt",
            Table8Row::NoRlimNoQuatrev => "Network inputs without considering R_lmt (nor quat_rev)",
            Table8Row::NoThetatar => "Network inputs without considering θ_tar",
            Table8Row::NoThetatarNoQuatrev => {
                "Network inputs without considering θ_tar (nor quat_rev)"
            }
            Table8Row::NoQuatrev => "Network inputs without considering quat_rev",
            Table8Row::NoConstant => "Reward functions without considering the constant term",
            Table8Row::NoConstantNoQuatrev => {
                "Reward functions without considering the constant term (nor quat_rev)"
            }
            Table8Row::All => "All network inputs and reward functions are considered",
        }
    }

    /// The paper's Table 8: self-collision, joint limit, singularity (%); a row on default.toml's
    /// base takes the paper's row without the same group.
    pub fn paper_pct(self) -> [f64; 3] {
        match self {
            Table8Row::NoJinfo | Table8Row::NoJinfoNoQuatrev => [10.1, 6.3, 38.7],
            Table8Row::NoRlim | Table8Row::NoRlimNoQuatrev => [13.2, 11.7, 22.6],
            Table8Row::NoThetatar | Table8Row::NoThetatarNoQuatrev => [2.4, 5.1, 21.8],
            Table8Row::NoQuatrev => [3.2, 13.5, 18.7],
            Table8Row::NoConstant | Table8Row::NoConstantNoQuatrev => [18.4, 17.2, 43.7],
            Table8Row::All => [1.6, 1.3, 7.4],
        }
    }

    /// The row a run's environment belongs to: none or one of J_info, R_lim, θ_tar, quat_rev and
    /// the constant term off, or quat_rev and one other; every other group on. Otherwise the
    /// switched-off keys, for the error.
    pub fn of(env: &EnvConfig) -> Result<Self, Vec<&'static str>> {
        let o = &env.observation;
        let switches = [
            o.j_info,
            o.r_lim,
            o.theta_tar,
            o.quat_rev,
            env.reward.constant_term,
        ];
        let always_on = [
            (o.s_curr, "env.observation.s_curr"),
            (o.t_vec, "env.observation.t_vec"),
            (o.c_indx, "env.observation.c_indx"),
        ];
        let off: Vec<&'static str> = SWITCHES
            .iter()
            .zip(switches)
            .filter(|&(_, on)| !on)
            .map(|(&key, _)| key)
            .chain(always_on.iter().filter(|(on, _)| !on).map(|&(_, key)| key))
            .collect();
        let row = match off.as_slice() {
            [] => Table8Row::All,
            ["env.observation.j_info"] => Table8Row::NoJinfo,
            ["env.observation.r_lim"] => Table8Row::NoRlim,
            ["env.observation.theta_tar"] => Table8Row::NoThetatar,
            ["env.observation.quat_rev"] => Table8Row::NoQuatrev,
            ["env.reward.constant_term"] => Table8Row::NoConstant,
            ["env.observation.j_info", "env.observation.quat_rev"] => Table8Row::NoJinfoNoQuatrev,
            ["env.observation.r_lim", "env.observation.quat_rev"] => Table8Row::NoRlimNoQuatrev,
            ["env.observation.theta_tar", "env.observation.quat_rev"] => {
                Table8Row::NoThetatarNoQuatrev
            }
            ["env.observation.quat_rev", "env.reward.constant_term"] => {
                Table8Row::NoConstantNoQuatrev
            }
            _ => return Err(off),
        };
        Ok(row)
    }
}

/// Success, self-collision, joint limit, singularity (% of tasks) and the per-arm self-collision,
/// joint limit, singularity by the authors' count (% of arms): the columns of one run.
pub type Table8Rates = [f64; 7];

fn rates(s: &PlannerSummary) -> Table8Rates {
    let a = &s.per_arm_authors;
    [
        s.success_pct,
        s.self_collision_pct,
        s.joint_limit_pct,
        s.singularity_pct,
        a.self_collision_pct,
        a.joint_limit_pct,
        a.singularity_pct,
    ]
}

/// One evaluated run.
#[derive(Clone, Debug, Serialize)]
pub struct Table8Run {
    /// Its row, from its config.
    pub row: Table8Row,
    /// The run directory given.
    pub run: PathBuf,
    /// Its columns ([`Table8Rates`]).
    pub rates: Table8Rates,
}

/// One row over its runs: mean, min and max of every column.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table8Line {
    /// The row.
    pub row: Table8Row,
    /// Runs (seeds) in it.
    pub runs: usize,
    /// Mean of each column.
    pub mean: Table8Rates,
    /// Smallest of each column.
    pub min: Table8Rates,
    /// Largest of each column.
    pub max: Table8Rates,
    /// The paper's self-collision, joint limit, singularity (%).
    pub paper: [f64; 3],
}

/// The whole table: every run and the rows that have runs, in the paper's order.
#[derive(Clone, Debug, Serialize)]
pub struct Table8 {
    /// Table 5 tasks per run.
    pub tasks: usize,
    /// Seed of the task list.
    pub seed: u64,
    /// Every run, in the order given.
    pub runs: Vec<Table8Run>,
    /// One line per row with at least one run.
    pub lines: Vec<Table8Line>,
}

/// The rows of `runs`, each over its runs.
pub fn lines_of(runs: &[Table8Run]) -> Vec<Table8Line> {
    Table8Row::ROWS
        .iter()
        .filter_map(|&row| {
            let of_row: Vec<&Table8Rates> = runs
                .iter()
                .filter(|r| r.row == row)
                .map(|r| &r.rates)
                .collect();
            let n = of_row.len();
            (n > 0).then(|| {
                let column = |f: fn(f64, f64) -> f64, init: f64| -> Table8Rates {
                    std::array::from_fn(|i| of_row.iter().map(|r| r[i]).fold(init, f))
                };
                let sum = column(|a, b| a + b, 0.0);
                Table8Line {
                    row,
                    runs: n,
                    mean: sum.map(|s| s / n as f64),
                    min: column(f64::min, f64::INFINITY),
                    max: column(f64::max, f64::NEG_INFINITY),
                    paper: row.paper_pct(),
                }
            })
        })
        .collect()
}

/// The keys of the observation's encodings and of the training task mix, which no Table 8 row
/// switches, in which `a` and `b` differ: the runs of one table share them, or a row's difference
/// would mix its input with an encoding or another training distribution.
fn differing_encodings(a: &EnvConfig, b: &EnvConfig) -> Vec<&'static str> {
    let (oa, ob) = (&a.observation, &b.observation);
    [
        ("env.observation.pos_vec", oa.pos_vec != ob.pos_vec),
        ("env.observation.quat_vec", oa.quat_vec != ob.quat_vec),
        ("env.observation.arc", oa.arc != ob.arc),
        (
            "env.observation.c_indx_scale",
            oa.c_indx_scale != ob.c_indx_scale,
        ),
        (
            "env.collision_prone_share",
            a.collision_prone_share != b.collision_prone_share,
        ),
        (
            "env.moving_target.share",
            a.moving_target.share != b.moving_target.share,
        ),
        (
            "env.pick_place.share",
            a.pick_place.share != b.pick_place.share,
        ),
    ]
    .into_iter()
    .filter_map(|(key, differs)| differs.then_some(key))
    .collect()
}

/// `run`'s encodings and task mix are the first run's (remembered in `first`), or an error naming
/// the keys.
fn same_encodings(
    first: &mut Option<(PathBuf, EnvConfig)>,
    run: &Path,
    env: &EnvConfig,
) -> Result<(), EvalError> {
    let Some((first_run, theirs)) = first else {
        *first = Some((run.to_path_buf(), env.clone()));
        return Ok(());
    };
    let keys = differing_encodings(env, theirs);
    if keys.is_empty() {
        return Ok(());
    }
    Err(EvalError::Table8(format!(
        "{} encodes the observation or draws its training tasks otherwise than {} ({} differ); \
         Table 8 compares runs of one base",
        run.display(),
        first_run.display(),
        keys.join(", ")
    )))
}

/// Evaluates every run on the same `tasks` Table 5 tasks of `seed` (each run's own config,
/// kinematic as configured), writes each run's evaluation to `out/<i>-<row>/` and the table to
/// `out/results.md`, `out/results.json` and `out/table8.png`.
pub fn table8(runs: &[PathBuf], tasks: usize, seed: u64, out: &Path) -> Result<Table8, EvalError> {
    if runs.is_empty() {
        return Err(EvalError::Table8("no run given".into()));
    }
    let mut evaluated = Vec::with_capacity(runs.len());
    let mut first_tasks = None;
    let mut first_encodings = None;
    for (i, run) in runs.iter().enumerate() {
        let dir = super::resolve_checkpoint(run)?;
        let config = crate::train::TrainConfig::load(&dir.join("config.toml"))?;
        same_encodings(&mut first_encodings, run, &config.env)?;
        let row = Table8Row::of(&config.env).map_err(|keys| {
            EvalError::Table8(format!(
                "{}: {} off; a Table 8 run has at most one of J_info, R_lim, θ_tar, quat_rev and \
                 the constant term off (or quat_rev and one other), and every other group on",
                dir.join("config.toml").display(),
                keys.join(", ")
            ))
        })?;
        let options = EvalOptions {
            planners: vec![PlannerKind::Sac],
            checkpoint: Some(run.clone()),
            scenarios: vec![Scenario::Random],
            tasks,
            seed,
            out_dir: out.join(format!("{i}-{}", row.name())),
            plot_tasks: 0,
            ..EvalOptions::default()
        };
        let results = evaluate(&options)?;
        let scenario = &results.scenarios[0];
        match &first_tasks {
            None => first_tasks = Some((run.clone(), scenario.tasks.clone())),
            Some((first, list)) if *list != scenario.tasks => {
                return Err(EvalError::Table8(format!(
                    "{} draws other Table 5 tasks than {} (their env task settings differ); \
                     Table 8 compares runs on one task list",
                    run.display(),
                    first.display()
                )));
            }
            Some(_) => {}
        }
        evaluated.push(Table8Run {
            row,
            run: run.clone(),
            rates: rates(&scenario.summaries[0]),
        });
    }
    let table = Table8 {
        tasks,
        seed,
        lines: lines_of(&evaluated),
        runs: evaluated,
    };
    write_table8(out, &table)?;
    Ok(table)
}

fn cell(line: &Table8Line, i: usize) -> String {
    if line.runs == 1 {
        format!("{:.1}", line.mean[i])
    } else {
        format!(
            "{:.1} ({:.1}–{:.1})",
            line.mean[i], line.min[i], line.max[i]
        )
    }
}

/// The table in the paper's layout: its three columns first, then success and the per-arm
/// authors' count, the paper's numbers last.
pub fn markdown(table: &Table8) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "### Table 8 — {} completely random tasks (Table 5's), seed {}; % of tasks, mean (min–max) over a row's runs\n",
        table.tasks, table.seed
    );
    md.push_str("| Network inputs or reward functions used in training mode | Runs | Self-Collision | Joint Limit | Singularity | Success | per arm SC / JL / Sing. (authors' count) | paper SC / JL / Sing. |\n");
    md.push_str("|---|---|---|---|---|---|---|---|\n");
    for l in &table.lines {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {:.1} / {:.1} / {:.1} | {:.1} / {:.1} / {:.1} |",
            l.row.paper_label(),
            l.runs,
            cell(l, 1),
            cell(l, 2),
            cell(l, 3),
            cell(l, 0),
            l.mean[4],
            l.mean[5],
            l.mean[6],
            l.paper[0],
            l.paper[1],
            l.paper[2],
        );
    }
    md
}

fn write_table8(out: &Path, table: &Table8) -> Result<(), EvalError> {
    create_dir(out)?;
    let io = |path: PathBuf| move |source| EvalError::Io { path, source };
    let md_path = out.join("results.md");
    crate::durable::write_file(&md_path, markdown(table).as_bytes()).map_err(io(md_path))?;
    let json = serde_json::to_string_pretty(table).expect("Table 8 serialises");
    let json_path = out.join("results.json");
    crate::durable::write_file(&json_path, json.as_bytes()).map_err(io(json_path))?;
    let png = out.join("table8.png");
    super::plots::draw_png(&png, |tmp| draw_bars(tmp, &table.lines)).map_err(EvalError::Plot)
}

/// Bar colours: ours (blue) and the paper's (orange), the rate chart's first two.
const OURS: RGBColor = super::plots::COLORS[0];
const PAPER: RGBColor = super::plots::COLORS[1];

/// Per event kind, one pair of bars per row: ours (mean, with its min–max) and the paper's.
fn draw_bars(path: &Path, lines: &[Table8Line]) -> super::plots::DrawResult {
    const KINDS: [&str; 3] = ["self-collision", "joint limit", "singularity"];
    let root = BitMapBackend::new(path, (1200, 420 * 3)).into_drawing_area();
    root.fill(&WHITE)?;
    let n = lines.len().max(1);
    for (k, area) in root.split_evenly((3, 1)).iter().enumerate() {
        let top = lines
            .iter()
            .flat_map(|l| [l.max[k + 1], l.paper[k]])
            .fold(10.0f64, f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!(
                    "{} (% of tasks): ours (blue, min–max) and the paper's (orange)",
                    KINDS[k]
                ),
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..n as f64, 0.0..top)?;
        chart.configure_mesh().disable_x_mesh().x_labels(0).draw()?;
        for (i, l) in lines.iter().enumerate() {
            let x = i as f64;
            chart.draw_series([
                Rectangle::new([(x + 0.15, 0.0), (x + 0.48, l.mean[k + 1])], OURS.filled()),
                Rectangle::new([(x + 0.52, 0.0), (x + 0.85, l.paper[k])], PAPER.filled()),
            ])?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{} ({})", l.row.name(), l.runs),
                (x + 0.2, top * 0.97),
                ("sans-serif", 16),
            )))?;
            if l.runs > 1 {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(x + 0.315, l.min[k + 1]), (x + 0.315, l.max[k + 1])],
                    BLACK.stroke_width(2),
                )))?;
            }
        }
    }
    root.present()?;
    Ok(())
}
