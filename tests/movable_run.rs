//! A run directory carries what it needs: the shipped checkpoint copied anywhere evaluates and
//! exports from there, and a fresh run trains with its own copy of the robot and still resumes
//! after its folder moved.

use std::path::{Path, PathBuf};

use dual_arm_env::config::Scenario;
use dual_arm_sac::deploy::{ExportOptions, Planner, export_checkpoint};
use dual_arm_sac::evaluate::{EvalOptions, PlannerKind, evaluate};
use dual_arm_sac::train::{NoHooks, TrainConfig, TrainOptions, train};

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dual-arm-move-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn a_copy_of_the_shipped_checkpoint_evaluates_and_exports_from_its_new_place() {
    let shipped = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("checkpoints/default-cpu");
    let dir = scratch("shipped");
    let copy = dir.join("somewhere/else/default-cpu");
    copy_dir(&shipped, &copy);
    let results = evaluate(&EvalOptions {
        planners: vec![PlannerKind::Sac],
        checkpoint: Some(copy.clone()),
        scenarios: vec![Scenario::Random],
        tasks: 3,
        max_steps: Some(200),
        out_dir: dir.join("evaluation"),
        plot_tasks: 0,
        ..EvalOptions::default()
    })
    .unwrap();
    assert_eq!(results.scenarios[0].summaries[0].tasks, 3);
    let bundle = dir.join("bundle");
    export_checkpoint(&copy, &bundle, &ExportOptions::default()).unwrap();
    Planner::load(&bundle).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_fresh_run_trains_with_its_own_robot_and_resumes_after_moving() {
    let config =
        TrainConfig::load(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("configs/smoke.toml"))
            .unwrap();
    let dir = scratch("fresh");
    let run = dir.join("run");
    let options = |run: &Path, resume: bool| TrainOptions {
        run_dir: run.to_path_buf(),
        resume,
        progress: false,
        stop: None,
    };
    let mut half = config.clone();
    half.train.total_steps = config.train.total_steps / 2;
    train(&half, &options(&run, false), &mut NoHooks).unwrap();
    for saved in [run.join("config.toml"), run.join("checkpoint/config.toml")] {
        let text = std::fs::read_to_string(&saved).unwrap();
        assert!(
            text.contains("robot/role_map.toml"),
            "{}: {text}",
            saved.display()
        );
    }
    assert!(run.join("robot/robot.urdf").is_file());
    // Moved, and resumed from its own config as `train --resume` does.
    let moved = dir.join("moved/run");
    std::fs::create_dir_all(moved.parent().unwrap()).unwrap();
    std::fs::rename(&run, &moved).unwrap();
    let mut resumed = TrainConfig::load(&moved.join("config.toml")).unwrap();
    assert!(
        resumed
            .robot
            .role_map
            .starts_with(std::fs::canonicalize(&moved).unwrap())
    );
    resumed.train.total_steps = config.train.total_steps;
    let summary = train(&resumed, &options(&moved, true), &mut NoHooks).unwrap();
    assert_eq!(summary.steps, config.train.total_steps);
    std::fs::remove_dir_all(&dir).unwrap();
}
