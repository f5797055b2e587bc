//! The paper's pick-and-place cell (its Fig. 5) driven by a bundle's `Planner::step` in a paced
//! 125 Hz loop, with the environment standing in for the robot and the cell.
//!
//! ```sh
//! cargo run --release --bin export -- --checkpoint checkpoints/default-cpu --out bundle
//! cargo run --release --example pick_place -- bundle [--rounds 6] [--take-turns] [--free-run] [--out pick_place]
//! ```
//!
//! Round k runs the k-th of the six pairs of picks (right, left): ab, ac, ba, bc, ca, cb, then
//! again. Every 8 ms: the cell's current pose of each arm (approach, pick, lift, carry, place; the
//! cell holds an arm through its dwells, `env.pick_place`) goes to `planner.step` with the
//! measured joints, its taught configuration as the joint hint; the joint targets go to the
//! "robot" (`DualArmEnv::step_joints`). `--take-turns`: the cell's rule for conflicting picks
//! (the left arm waits above its place area until the right has lifted); without it, as in the
//! paper, the learned planner's own avoidance has to make one arm wait. Prints each round (picks,
//! each arm's cycle time, cycles held for self-collision), the latency of `planner.step` and
//! deadline misses; writes `round_<k>.png` (both arms, tool paths, the cell's poses) to `--out`.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use dual_arm_env::config::{EnvConfig, Scenario, SimMode};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::pick_place::{PICK_NAMES, Stage};
use dual_arm_env::{ArmSide, DualArmRobot};
use dual_arm_sac::deploy::{Planner, ToolTarget};
use dual_arm_sac::evaluate::write_paths_picture;

/// The six ordered pairs of different picks (right, left).
const PAIRS: [[usize; 2]; 6] = [[0, 1], [0, 2], [1, 0], [1, 2], [2, 0], [2, 1]];

struct Args {
    bundle: PathBuf,
    rounds: usize,
    take_turns: bool,
    free_run: bool,
    out: PathBuf,
}

fn parse_args() -> Result<Args, String> {
    let usage = "usage: pick_place BUNDLE [--rounds N] [--take-turns] [--free-run] [--out DIR]";
    let mut args = std::env::args().skip(1);
    let mut parsed = Args {
        bundle: PathBuf::new(),
        rounds: 6,
        take_turns: false,
        free_run: false,
        out: PathBuf::from("pick_place"),
    };
    let mut bundle = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--rounds" => {
                let v = args.next().ok_or("--rounds needs a number")?;
                parsed.rounds = v
                    .parse()
                    .map_err(|_| format!("--rounds {v}: not a number"))?;
            }
            "--out" => parsed.out = PathBuf::from(args.next().ok_or("--out needs a folder")?),
            "--take-turns" => parsed.take_turns = true,
            "--free-run" => parsed.free_run = true,
            _ if bundle.is_none() && !a.starts_with("--") => bundle = Some(PathBuf::from(a)),
            _ => return Err(format!("unexpected argument {a:?}; {usage}")),
        }
    }
    parsed.bundle = bundle.ok_or(usage)?;
    Ok(parsed)
}

fn percentile(sorted_us: &[f64], p: f64) -> f64 {
    let i = ((sorted_us.len() as f64 - 1.0) * p).round() as usize;
    sorted_us[i.min(sorted_us.len() - 1)]
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = parse_args()?;
    let mut planner = Planner::load(&args.bundle)?;
    let cycle = Duration::from_secs_f64(planner.cycle_s());
    let robot = Arc::new(DualArmRobot::load(
        &args.bundle.join(&planner.manifest().robot.role_map),
    )?);
    let config = EnvConfig {
        scenario: Scenario::PickPlace,
        mode: SimMode::Kinematic,
        ..planner.manifest().training_config.env.clone()
    };
    let tolerances = Curriculum::final_values(config.curriculum);
    let mut cell_sim = DualArmEnv::new(Arc::clone(&robot), &config, 1, 1.0)?;
    cell_sim.set_take_turns(args.take_turns);
    // The env's own cell: the poses it drives the arms through.
    let cell = Arc::clone(
        cell_sim
            .pick_place_cell()
            .ok_or("the pick-place env has its cell")?,
    );
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;

    let mut latencies_us = Vec::new();
    let (mut misses, mut completed) = (0usize, 0usize);
    let started = Instant::now();
    for k in 0..args.rounds {
        let [right, left] = PAIRS[k % PAIRS.len()];
        cell_sim.start_round(cell.task(right, left));
        planner.reset();
        let mut trajectory = vec![[
            *cell_sim.joints(ArmSide::Right),
            *cell_sim.joints(ArmSide::Left),
        ]];
        let (mut collisions, mut done_s) = (0usize, [None; 2]);
        let mut deadline = Instant::now() + cycle;
        loop {
            let joints = trajectory[trajectory.len() - 1];
            // The cell gives each arm its current pose and the configuration it was taught at.
            let target = ArmSide::BOTH.map(|s| ToolTarget {
                near_joints_rad: Some(*cell_sim.target_joints(s)),
                ..ToolTarget::from_isometry(&cell_sim.target_tool(s))
            });
            let t0 = Instant::now();
            let out = planner.step(&joints[0], &joints[1], &target[0], &target[1])?;
            latencies_us.push(t0.elapsed().as_secs_f64() * 1e6);
            let commanded = [out.right.joint_targets_rad, out.left.joint_targets_rad];
            let r = cell_sim.step_joints(&commanded, &tolerances)?;
            // A move that would collide is held by the planner's safety layer before it is
            // commanded; the robot's own check is the backstop.
            collisions += usize::from(
                [
                    &out.right.events,
                    &out.left.events,
                    &r.right.events,
                    &r.left.events,
                ]
                .iter()
                .any(|e| e.self_collision),
            );
            trajectory.push([
                *cell_sim.joints(ArmSide::Right),
                *cell_sim.joints(ArmSide::Left),
            ]);
            if let Some(round) = cell_sim.pick_place_round() {
                for (done_s, &stage) in done_s.iter_mut().zip(&round.stage) {
                    if stage == Stage::Done && done_s.is_none() {
                        *done_s = Some(r.cycle_in_round as f64 * config.cycle_s);
                    }
                }
            }
            if !args.free_run {
                let now = Instant::now();
                if now > deadline {
                    misses += 1;
                    deadline = now + cycle;
                } else {
                    std::thread::sleep(deadline - now);
                    deadline += cycle;
                }
            }
            if r.round_ended {
                break;
            }
        }
        completed += done_s.iter().filter(|d| d.is_some()).count();
        let time = |d: Option<f64>| d.map_or("not done".to_string(), |t| format!("{t:.2} s"));
        let picks = format!("right {}, left {}", PICK_NAMES[right], PICK_NAMES[left]);
        let line = format!(
            "round {k}: {picks}{}: right {}, left {}; {collisions} cycles held for self-collision",
            if cell.conflicts(right, left) {
                " (conflicting)"
            } else {
                ""
            },
            time(done_s[0]),
            time(done_s[1]),
        );
        println!("{line}");
        let paths = [ArmSide::Right, ArmSide::Left].map(|s| {
            let pick = if s == ArmSide::Right { right } else { left };
            cell.path(s, pick)
                .iter()
                .map(|p| p.tool.translation.vector.into())
                .collect::<Vec<[f64; 3]>>()
        });
        let marks = [
            cell.pose(ArmSide::Right, right, Stage::Descend),
            cell.pose(ArmSide::Left, left, Stage::Descend),
        ]
        .map(|p| p.map_or([0.0; 3], |p| p.tool.translation.vector.into()));
        write_paths_picture(
            &args.out.join(format!("round_{k}.png")),
            &robot,
            &line,
            &trajectory,
            &marks,
            Some(&paths),
        )?;
    }
    let wall = started.elapsed().as_secs_f64();
    latencies_us.sort_by(f64::total_cmp);
    let mean = latencies_us.iter().sum::<f64>() / latencies_us.len().max(1) as f64;
    println!(
        "{} rounds, {completed} of {} arm cycles complete, in {wall:.1} s ({}, {})",
        args.rounds,
        2 * args.rounds,
        if args.free_run {
            "free-running"
        } else {
            "paced at 8 ms"
        },
        if args.take_turns {
            "turn-taking rule"
        } else {
            "no rule"
        },
    );
    if !latencies_us.is_empty() {
        println!(
            "planner.step latency over {} cycles: mean {mean:.1} µs, p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; deadline misses: {misses}; pictures in {}",
            latencies_us.len(),
            percentile(&latencies_us, 0.5),
            percentile(&latencies_us, 0.99),
            latencies_us[latencies_us.len() - 1],
            args.out.display(),
        );
    }
    Ok(())
}
