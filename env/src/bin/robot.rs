//! `robot`: check a dual-arm SRS robot description, and run its FK / IK from the command line.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use dual_arm_env::robot::measure_reach_overlap;
use dual_arm_env::{ArmModel, ArmSide, DualArmRobot};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

#[derive(Parser)]
#[command(about = "Check a dual-arm SRS robot (URDF + role map) and run its kinematics")]
struct Cli {
    /// Config file whose [robot] table names the role map.
    #[arg(long, global = true, default_value = "configs/default.toml")]
    config: PathBuf,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate the robot; print link lengths, reach, joint limits and the reach-overlap ratio.
    Check {
        /// Random configurations per arm for the overlap ratio.
        #[arg(long, default_value_t = 1_000_000)]
        overlap_samples: usize,
        /// Voxel edge for the overlap ratio (m).
        #[arg(long, default_value_t = 0.05)]
        voxel_m: f64,
    },
    /// Forward kinematics of one arm.
    Fk {
        #[arg(long, value_enum)]
        arm: Side,
        /// Seven joint angles (rad), comma-separated.
        #[arg(long, allow_hyphen_values = true)]
        joints: String,
        #[arg(long)]
        json: bool,
    },
    /// Inverse kinematics of one arm for a tool pose and arm angle.
    Ik {
        #[arg(long, value_enum)]
        arm: Side,
        /// Tool position x,y,z (m, world frame).
        #[arg(long, allow_hyphen_values = true)]
        position: String,
        /// Tool orientation as a unit quaternion w,x,y,z.
        #[arg(long, allow_hyphen_values = true)]
        quat: String,
        /// Arm angle φ (rad).
        #[arg(long, allow_hyphen_values = true)]
        arm_angle: f64,
        /// Joints (rad) the solution should be nearest (default: the middle of each range).
        #[arg(long, allow_hyphen_values = true)]
        near: Option<String>,
        #[arg(long)]
        json: bool,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Side {
    Right,
    Left,
}

impl From<Side> for ArmSide {
    fn from(side: Side) -> Self {
        match side {
            Side::Right => ArmSide::Right,
            Side::Left => ArmSide::Left,
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", dual_arm_env::report::error_chain(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    let robot = DualArmRobot::from_config_file(&cli.config)
        .with_context(|| format!("loading the robot of {}", cli.config.display()))?;
    match cli.command {
        Command::Check {
            overlap_samples,
            voxel_m,
        } => check(&robot, overlap_samples, voxel_m),
        Command::Fk { arm, joints, json } => {
            let arm = robot.arm(arm.into());
            let q = parse_numbers::<7>(&joints, "--joints")?;
            report(arm, &q, json)
        }
        Command::Ik {
            arm,
            position,
            quat,
            arm_angle,
            near,
            json,
        } => {
            let arm = robot.arm(arm.into());
            let p = parse_numbers::<3>(&position, "--position")?;
            let [w, x, y, z] = parse_numbers::<4>(&quat, "--quat")?;
            let near = match near {
                Some(text) => parse_numbers::<7>(&text, "--near")?,
                None => arm.limits().middle_rad(),
            };
            // Unchecked on purpose: the IK rejects a non-unit quaternion with its norm.
            let tool = Isometry3::from_parts(
                Translation3::new(p[0], p[1], p[2]),
                UnitQuaternion::new_unchecked(Quaternion::new(w, x, y, z)),
            );
            let q = arm
                .ik(&tool, arm_angle, &near)
                .with_context(|| format!("no IK solution for the {} arm", arm.side()))?;
            report(arm, &q, json)
        }
    }
}

fn parse_numbers<const N: usize>(text: &str, flag: &str) -> Result<[f64; N]> {
    let values: Vec<f64> = text
        .split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>()
                .with_context(|| format!("{flag}: `{s}` is not a number"))
        })
        .collect::<Result<_>>()?;
    let Ok(values) = <[f64; N]>::try_from(values.as_slice()) else {
        bail!(
            "{flag}: expected {N} comma-separated numbers, got {}",
            values.len()
        );
    };
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        bail!("{flag}: {v} is not finite");
    }
    Ok(values)
}

/// Pose, elbow, wrist, joints, arm angle and limit status of a configuration.
fn report(arm: &ArmModel, q: &[f64; 7], json: bool) -> Result<()> {
    let fk = arm.fk(q);
    let mut quaternion = fk.tool.rotation.into_inner();
    if quaternion.w < 0.0 {
        quaternion = -quaternion;
    }
    let position = fk.tool.translation.vector;
    let out = serde_json::json!({
        "position": [position.x, position.y, position.z],
        "quaternion": [quaternion.w, quaternion.i, quaternion.j, quaternion.k],
        "elbow": [fk.elbow.x, fk.elbow.y, fk.elbow.z],
        "wrist": [fk.wrist.x, fk.wrist.y, fk.wrist.z],
        "joints": q,
        "arm_angle": arm.arm_angle(q),
        "within_limits": arm.within_limits(q),
    });
    if json {
        println!("{out}");
    } else {
        let v3 = |v: &serde_json::Value| {
            let a: Vec<String> = v
                .as_array()
                .into_iter()
                .flatten()
                .map(|x| format!("{:.6}", x.as_f64().unwrap_or(f64::NAN)))
                .collect();
            a.join(", ")
        };
        println!("{} arm", arm.side());
        println!("  joints (rad)    {}", v3(&out["joints"]));
        println!("  tool position   {} m", v3(&out["position"]));
        println!("  tool quaternion {} (w, x, y, z)", v3(&out["quaternion"]));
        println!("  elbow           {} m", v3(&out["elbow"]));
        println!("  wrist           {} m", v3(&out["wrist"]));
        println!("  arm angle       {:.6} rad", arm.arm_angle(q));
        println!("  within limits   {}", arm.within_limits(q));
    }
    Ok(())
}

fn check(robot: &DualArmRobot, overlap_samples: usize, voxel_m: f64) -> Result<()> {
    if !(voxel_m.is_finite() && voxel_m > 0.0) {
        bail!("--voxel-m must be a positive length, got {voxel_m}");
    }
    println!("robot `{}`: OK (two SRS arms)", robot.name);
    println!("  role map  {}", robot.role_map_path.display());
    println!("  URDF      {}", robot.urdf_path.display());
    let b = &robot.body;
    println!(
        "  body capsule r = {:.3} m, ({:.3}, {:.3}, {:.3}) – ({:.3}, {:.3}, {:.3})",
        b.radius_m, b.a.x, b.a.y, b.a.z, b.b.x, b.b.y, b.b.z
    );
    for side in ArmSide::BOTH {
        let arm = robot.arm(side);
        let s = arm.shoulder_point();
        println!("{side} arm (tool frame `{}`)", arm.tool_frame());
        println!("  shoulder point   ({:.4}, {:.4}, {:.4}) m", s.x, s.y, s.z);
        println!(
            "  upper arm {:.4} m, forearm {:.4} m, end link {:.4} m; reach limit r_lim {:.4} m",
            arm.upper_arm_length_m(),
            arm.forearm_length_m(),
            arm.end_link_length_m(),
            arm.reach_limit_m()
        );
        for role in dual_arm_env::robot::LinkRole::ALL {
            println!(
                "  {:<9} link `{}`, capsule r = {:.3} m",
                role.key(),
                arm.link_name(role),
                arm.capsule_radius_m(role)
            );
        }
        let l = arm.limits();
        for (k, name) in arm.joint_names().iter().enumerate() {
            println!(
                "  joint {} {:<12} [{:>8.2}°, {:>8.2}°]  [{:>7.4}, {:>7.4}] rad",
                k + 1,
                name,
                l.lower_rad[k].to_degrees(),
                l.upper_rad[k].to_degrees(),
                l.lower_rad[k],
                l.upper_rad[k]
            );
        }
    }
    let overlap = measure_reach_overlap(robot, overlap_samples, voxel_m, 0);
    println!(
        "reach-volume overlap ratio {:.3} (|R ∩ L| / |R ∪ L| of tool-point voxels; {} samples per arm, {} m voxels, seed 0)",
        overlap.ratio(),
        overlap.samples_per_arm,
        overlap.voxel_m
    );
    println!(
        "  right {:.3} m³, left {:.3} m³, common {:.3} m³; common share of one arm's volume {:.3}",
        overlap.right_voxels as f64 * overlap.voxel_volume_m3(),
        overlap.left_voxels as f64 * overlap.voxel_volume_m3(),
        overlap.common_voxels as f64 * overlap.voxel_volume_m3(),
        overlap.share_of_one_arm()
    );
    Ok(())
}
