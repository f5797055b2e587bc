//! `export`: writes a self-contained deployment bundle of a training checkpoint (policy weights as
//! safetensors, URDF + role map, manifest.json, optionally ONNX graphs), then loads it back as a
//! `Planner` to check it.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use dual_arm_sac::deploy::{ExportOptions, Planner, export_checkpoint};

/// Export a checkpoint as a deployment bundle.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// Run directory of `train`: its average policy (average/), else its latest checkpoint; give
    /// RUN/checkpoint for the latest raw policy.
    #[arg(long)]
    checkpoint: PathBuf,
    /// Bundle directory to write (replaced atomically if it is an older bundle).
    #[arg(long)]
    out: PathBuf,
    /// Also write each arm's deterministic policy as ONNX (right.onnx, left.onnx).
    #[arg(long)]
    onnx: bool,
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", dual_arm_env::report::error_chain(e.as_ref()));
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<()> {
    let args = Args::parse();
    let manifest = export_checkpoint(
        &args.checkpoint,
        &args.out,
        &ExportOptions { onnx: args.onnx },
    )
    .context("export failed")?;
    Planner::load(&args.out).context("the written bundle does not load")?;
    let p = &manifest.policy;
    let widths: Vec<String> = p.layers.iter().map(|l| l.d_output.to_string()).collect();
    let mut files = vec![p.right.weights.clone(), p.left.weights.clone()];
    files.extend(p.right.onnx.iter().chain(&p.left.onnx).cloned());
    println!(
        "bundle {} written (robot {:?}): policy {} → {} per arm; files: manifest.json, {}, {}, {}",
        args.out.display(),
        manifest.robot.name,
        manifest.observation.dim,
        widths.join(" → "),
        files.join(", "),
        manifest.robot.urdf,
        manifest.robot.role_map,
    );
    Ok(())
}
