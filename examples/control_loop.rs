//! A 125 Hz control loop around `Planner::step`, with the environment standing in for the robot.
//!
//! ```sh
//! cargo run --release --bin export -- --checkpoint checkpoints/default-cpu --out bundle
//! cargo run --release --example control_loop -- bundle [--cycles 2000] [--dynamic] [--free-run]
//! ```
//!
//! Every 8 ms: read the "robot's" measured joints, call `planner.step` with both arms' targets,
//! send the joint targets to the "robot" (`DualArmEnv::step_joints`: its joint servos in
//! `--dynamic` mode, exact tracking otherwise). A new pair of targets is drawn when both arms
//! reach theirs or after `env.max_steps` cycles. Prints the latency of `planner.step` (p50, p99,
//! max), deadline misses and how many motions reached their targets. `--free-run` skips the
//! sleeping (latency statistics only).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use dual_arm_env::config::{EnvConfig, SimMode};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::{ArmSide, DualArmRobot};
use dual_arm_sac::deploy::{Planner, ToolTarget};

struct Args {
    bundle: PathBuf,
    cycles: usize,
    dynamic: bool,
    free_run: bool,
}

fn parse_args() -> Result<Args, String> {
    let mut args = std::env::args().skip(1);
    let mut parsed = Args {
        bundle: PathBuf::new(),
        cycles: 2_000,
        dynamic: false,
        free_run: false,
    };
    let mut bundle = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--cycles" => {
                let v = args.next().ok_or("--cycles needs a number")?;
                parsed.cycles = v
                    .parse()
                    .map_err(|_| format!("--cycles {v}: not a number"))?;
            }
            "--dynamic" => parsed.dynamic = true,
            "--free-run" => parsed.free_run = true,
            _ if bundle.is_none() && !a.starts_with("--") => bundle = Some(PathBuf::from(a)),
            _ => return Err(format!("unexpected argument {a:?}")),
        }
    }
    parsed.bundle =
        bundle.ok_or("usage: control_loop BUNDLE [--cycles N] [--dynamic] [--free-run]")?;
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

    // The stand-in robot: the bundle's robot in an environment that draws the motions.
    let robot = Arc::new(DualArmRobot::load(
        &args.bundle.join(&planner.manifest().robot.role_map),
    )?);
    let trained = &planner.manifest().training_config.env;
    let config = EnvConfig {
        mode: if args.dynamic {
            SimMode::Dynamic
        } else {
            SimMode::Kinematic
        },
        ..trained.clone()
    };
    let tolerances = Curriculum::final_values(config.curriculum);
    let mut robot_sim = DualArmEnv::new(robot, &config, 1, 1.0)?;
    let targets =
        |env: &DualArmEnv| ArmSide::BOTH.map(|s| ToolTarget::from_isometry(&env.target_tool(s)));
    let mut target = targets(&robot_sim);

    let mut latencies_us = Vec::with_capacity(args.cycles);
    let (mut motions, mut reached, mut misses, mut events) = (0usize, 0usize, 0usize, 0usize);
    let started = Instant::now();
    let mut deadline = Instant::now() + cycle;
    for _ in 0..args.cycles {
        let joints = [
            *robot_sim.joints(ArmSide::Right),
            *robot_sim.joints(ArmSide::Left),
        ];
        let t0 = Instant::now();
        let out = planner.step(&joints[0], &joints[1], &target[0], &target[1])?;
        latencies_us.push(t0.elapsed().as_secs_f64() * 1e6);
        events += usize::from(out.right.events.any()) + usize::from(out.left.events.any());

        let commanded = [out.right.joint_targets_rad, out.left.joint_targets_rad];
        let r = robot_sim.step_joints(&commanded, &tolerances)?;
        if r.round_ended {
            motions += 1;
            reached += usize::from(r.round_succeeded);
            robot_sim.reset(1.0)?;
            target = targets(&robot_sim);
            planner.reset();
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
    }
    let wall = started.elapsed().as_secs_f64();
    let mean = latencies_us.iter().sum::<f64>() / latencies_us.len().max(1) as f64;
    latencies_us.sort_by(f64::total_cmp);
    let widths: Vec<String> = planner
        .manifest()
        .policy
        .layers
        .iter()
        .map(|l| l.d_output.to_string())
        .collect();
    println!(
        "{} cycles in {wall:.2} s ({} mode, {}), policies {} → {}",
        args.cycles,
        if args.dynamic { "dynamic" } else { "kinematic" },
        if args.free_run {
            "free-running"
        } else {
            "paced at 8 ms"
        },
        planner.manifest().observation.dim,
        widths.join(" → "),
    );
    if !latencies_us.is_empty() {
        println!(
            "planner.step latency: mean {mean:.1} µs, p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs (cycle {:.0} µs)",
            percentile(&latencies_us, 0.5),
            percentile(&latencies_us, 0.99),
            percentile(&latencies_us, 0.999),
            latencies_us[latencies_us.len() - 1],
            cycle.as_secs_f64() * 1e6,
        );
    }
    println!(
        "deadline misses: {misses}; motions finished: {motions} ({reached} reached both targets); arm-cycles with safety events: {events}"
    );
    Ok(())
}
