//! Table 8 from runs: rows come from each run's config, a row's runs are summarised by their
//! mean and min–max, the paper's numbers are the paper's, and runs that are not one row each or
//! that draw other tasks are refused with the file and keys named.

use std::path::{Path, PathBuf};

use dual_arm_env::config::{CIndxScale, Scenario};
use dual_arm_env::observation::ObservationSpec;
use dual_arm_sac::evaluate::{
    EvalOptions, PlannerKind, Table8, Table8Line, Table8Row, evaluate, table8,
};
use dual_arm_sac::train::{TrainConfig, TrainOptions, train};

const TASKS: usize = 6;

/// smoke.toml with all inputs, as Table 8's base (default.toml leaves quat_rev out; its softened
/// C_indx stays: a table compares runs of one encoding, whichever it is).
fn smoke() -> TrainConfig {
    let mut config =
        TrainConfig::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs/smoke.toml"))
            .expect("smoke config");
    config.env.observation.quat_rev = true;
    config
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dual-arm-sac-t8-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A short smoke run (warm-up only, one checkpoint) of `config` into a fresh folder.
fn run(name: &str, mut config: TrainConfig) -> PathBuf {
    config.sac.obs_dim = ObservationSpec::new(config.env.observation).dim();
    config.train.total_steps = 60;
    config.train.checkpoint_every = 60;
    config.train.eval_tasks = 1;
    let dir = fresh_dir(name);
    let options = TrainOptions {
        run_dir: dir.clone(),
        resume: false,
        progress: false,
        stop: None,
    };
    train(&config, &options, &mut dual_arm_sac::train::NoHooks).unwrap();
    dir
}

/// One run's Table 8 columns read by the test itself from a plain `evaluate` of Table 5.
fn evaluated(dir: &Path, out: &Path) -> [f64; 7] {
    let results = evaluate(&EvalOptions {
        planners: vec![PlannerKind::Sac],
        checkpoint: Some(dir.to_path_buf()),
        scenarios: vec![Scenario::Random],
        tasks: TASKS,
        seed: 0,
        out_dir: out.to_path_buf(),
        plot_tasks: 0,
        ..EvalOptions::default()
    })
    .unwrap();
    let s = &results.scenarios[0].summaries[0];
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

#[test]
fn rows_come_from_the_configs_and_a_rows_runs_are_summarised() {
    let all_a = run("all-a", smoke());
    let mut seed_b = smoke();
    seed_b.train.seed = 8;
    let all_b = run("all-b", seed_b);
    let mut no_jinfo = smoke();
    no_jinfo.env.observation.j_info = false;
    let no_jinfo = run("no-jinfo", no_jinfo);
    let mut no_constant = smoke();
    no_constant.env.reward.constant_term = false;
    let no_constant = run("no-constant", no_constant);
    let out = fresh_dir("out");
    let runs = [
        all_a.clone(),
        no_constant.clone(),
        all_b.clone(),
        no_jinfo.clone(),
    ];
    let table = table8(&runs, TASKS, 0, &out).unwrap();

    // The paper's row order, whatever the order given.
    let rows: Vec<Table8Row> = table.lines.iter().map(|l| l.row).collect();
    assert_eq!(
        rows,
        [Table8Row::NoJinfo, Table8Row::NoConstant, Table8Row::All]
    );
    let check = fresh_dir("check");
    let [a, b] = [&all_a, &all_b].map(|d| evaluated(d, &check));
    let all = &table.lines[2];
    assert_eq!(all.runs, 2);
    for i in 0..7 {
        assert!(
            (all.mean[i] - (a[i] + b[i]) / 2.0).abs() < 1e-9,
            "column {i}"
        );
    }
    assert_spans(all, &a, &b);
    assert_eq!(table.lines[0].mean, evaluated(&no_jinfo, &check));
    assert_eq!(table.lines[1].mean, evaluated(&no_constant, &check));
    // The paper's Table 8 (self-collision, joint limit, singularity %), from its text.
    let paper: Vec<[f64; 3]> = table.lines.iter().map(|l| l.paper).collect();
    assert_eq!(
        paper,
        [[10.1, 6.3, 38.7], [18.4, 17.2, 43.7], [1.6, 1.3, 7.4]]
    );

    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(
        md.contains("| Network inputs without considering J_info | 1 |"),
        "{md}"
    );
    assert!(md.contains("| All network inputs and reward functions are considered | 2 |"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["runs"].as_array().unwrap().len(), 4);
    assert_eq!(json["lines"][2]["row"], "all");
    let png = std::fs::read(out.join("table8.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn runs_that_are_no_row_or_draw_other_tasks_are_refused() {
    let mut two_off = smoke();
    two_off.env.observation.j_info = false;
    two_off.env.observation.r_lim = false;
    let two_off = run("two-off", two_off);
    let err = table8(
        std::slice::from_ref(&two_off),
        TASKS,
        0,
        &fresh_dir("out-2"),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("config.toml"), "{err}");
    assert!(
        err.contains("env.observation.j_info, env.observation.r_lim"),
        "{err}"
    );

    let all = run("all-c", smoke());
    let mut other_tasks = smoke();
    other_tasks.env.task_joint_ranges_deg = None;
    let other_tasks = run("other-tasks", other_tasks);
    let err = table8(&[all.clone(), other_tasks], TASKS, 0, &fresh_dir("out-3"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("draws other Table 5 tasks"), "{err}");

    let mut other_encoding = smoke();
    other_encoding.env.observation.c_indx_scale = CIndxScale::Linear;
    let other_encoding = run("other-encoding", other_encoding);
    let err = table8(
        &[all.clone(), other_encoding],
        TASKS,
        0,
        &fresh_dir("out-5"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("(env.observation.c_indx_scale differ)"),
        "{err}"
    );
    // Another training task mix is another base too.
    let mut other_mix = smoke();
    other_mix.env.collision_prone_share = 0.0;
    let other_mix = run("other-mix", other_mix);
    let err = table8(&[all, other_mix], TASKS, 0, &fresh_dir("out-6"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("(env.collision_prone_share differ)"), "{err}");

    assert!(table8(&[], TASKS, 0, &fresh_dir("out-4")).is_err());
}

/// default.toml's base leaves quat_rev out: it is the row without quat_rev, and an ablation of it
/// sits beside the paper's row without the same group.
#[test]
fn on_default_tomls_base_an_ablation_is_the_papers_row_without_its_group() {
    let mut base = smoke();
    base.env.observation.quat_rev = false;
    let mut no_rlim = base.clone();
    no_rlim.env.observation.r_lim = false;
    let runs = [run("default-no-rlim", no_rlim), run("default", base)];
    let out = fresh_dir("out-7");
    let table = table8(&runs, TASKS, 0, &out).unwrap();
    let rows: Vec<(Table8Row, [f64; 3])> = table.lines.iter().map(|l| (l.row, l.paper)).collect();
    assert_eq!(
        rows,
        [
            (Table8Row::NoRlimNoQuatrev, [13.2, 11.7, 22.6]),
            (Table8Row::NoQuatrev, [3.2, 13.5, 18.7])
        ]
    );
    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(
        md.contains("| Network inputs without considering R_lmt (nor quat_rev) | 1 |"),
        "{md}"
    );
}

#[test]
fn the_shipped_table_8_runs_are_one_row_each_and_re_evaluate_on_a_fresh_clone() {
    // The trained runs the README's Table 8 comes from, as shipped in checkpoints/.
    let (runs, table) = shipped_table(
        &[
            "all-inputs",
            "all-inputs-seed1",
            "all-inputs-seed2",
            "all-inputs-no-constant",
            "all-inputs-no-rlim",
            "all-inputs-no-jinfo",
            "all-inputs-no-jinfo-seed1",
            "all-inputs-no-thetatar",
            "all-inputs-no-thetatar-seed1",
            "all-inputs-no-quatrev",
            "all-inputs-no-quatrev-seed1",
            "all-inputs-no-quatrev-seed2",
        ],
        "shipped",
    );
    assert_eq!(
        rows_of(&table),
        [
            (Table8Row::NoJinfo, 2),
            (Table8Row::NoRlim, 1),
            (Table8Row::NoThetatar, 2),
            (Table8Row::NoQuatrev, 3),
            (Table8Row::NoConstant, 1),
            (Table8Row::All, 3)
        ]
    );
    // A row's columns are those of a plain evaluation of its run on the same tasks.
    let check = fresh_dir("shipped-check");
    assert_eq!(table.lines[4].mean, evaluated(&runs[3], &check));
}

#[test]
fn the_shipped_ablations_of_default_toml_are_its_rows_and_re_evaluate_on_a_fresh_clone() {
    // The README's Table 8 on default.toml's base: the default's three seeds and its trained
    // ablations, as shipped in checkpoints/.
    let (runs, table) = shipped_table(
        &[
            "default-cpu",
            "default-cpu-seed1",
            "default-cpu-seed2",
            "ablation-no-rlim",
            "ablation-no-rlim-seed1",
            "ablation-no-jinfo",
            "ablation-no-jinfo-seed1",
            "ablation-no-thetatar",
            "ablation-no-thetatar-seed1",
            "ablation-no-constant",
            "ablation-with-quatrev",
        ],
        "shipped-default",
    );
    assert_eq!(
        rows_of(&table),
        [
            (Table8Row::NoJinfoNoQuatrev, 2),
            (Table8Row::NoRlimNoQuatrev, 2),
            (Table8Row::NoThetatarNoQuatrev, 2),
            (Table8Row::NoQuatrev, 3),
            (Table8Row::NoConstantNoQuatrev, 1),
            (Table8Row::All, 1)
        ]
    );
    // Each single-run row's columns are those of a plain evaluation of its run (line, run).
    let check = fresh_dir("shipped-default-check");
    for (line, run) in [(4, 9), (5, 10)] {
        assert_eq!(table.lines[line].mean, evaluated(&runs[run], &check));
    }
    // Each two-seed row spans its runs' plain evaluations (line, runs).
    for (line, [a, b]) in [(0, [5, 6]), (1, [3, 4]), (2, [7, 8])] {
        let (a, b) = (evaluated(&runs[a], &check), evaluated(&runs[b], &check));
        assert_spans(&table.lines[line], &a, &b);
    }
}

/// A two-run line's min and max are its runs' columns, column by column.
fn assert_spans(line: &Table8Line, a: &[f64; 7], b: &[f64; 7]) {
    let (min, max): (Vec<f64>, Vec<f64>) = (0..7).map(|k| (a[k].min(b[k]), a[k].max(b[k]))).unzip();
    assert_eq!(line.min.to_vec(), min, "min of {:?}", line.row);
    assert_eq!(line.max.to_vec(), max, "max of {:?}", line.row);
}

/// Table 8 of the runs shipped in `checkpoints/` under `names`, on `TASKS` tasks.
fn shipped_table(names: &[&str], out: &str) -> (Vec<PathBuf>, Table8) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("checkpoints");
    let runs: Vec<PathBuf> = names.iter().map(|n| root.join(n)).collect();
    let table = table8(&runs, TASKS, 0, &fresh_dir(out)).unwrap();
    (runs, table)
}

/// Each line's row and run count.
fn rows_of(table: &Table8) -> Vec<(Table8Row, usize)> {
    table.lines.iter().map(|l| (l.row, l.runs)).collect()
}
