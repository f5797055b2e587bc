//! `train`: trains both arms' SAC agents with a config file (default `configs/default.toml`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::Context;
use clap::Parser;
use dual_arm_sac::train::{NoHooks, TrainConfig, TrainOptions, train};

/// Train the dual-arm SAC planner.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Args {
    /// Config file.
    #[arg(long, default_value = "configs/default.toml")]
    config: PathBuf,
    /// Run directory (default: checkpoints/<config name>-<UTC timestamp>).
    #[arg(long)]
    run_dir: Option<PathBuf>,
    /// Run seed (overrides train.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Vector steps to train for in total (overrides train.total_steps; may extend a resumed run).
    #[arg(long)]
    steps: Option<u64>,
    /// Continue the run in this directory from its checkpoint, with the config it was started with.
    #[arg(long, conflicts_with_all = ["config", "run_dir", "seed"])]
    resume: Option<PathBuf>,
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
    let (mut config, run_dir) = match &args.resume {
        Some(dir) => {
            let path = dir.join("config.toml");
            (TrainConfig::load(&path)?, dir.clone())
        }
        None => {
            let config = TrainConfig::load(&args.config)?;
            let run_dir = args.run_dir.clone().unwrap_or_else(|| {
                let name = args
                    .config
                    .file_stem()
                    .map_or("run".into(), |s| s.to_string_lossy().into_owned());
                PathBuf::from("checkpoints").join(format!("{name}-{}", utc_timestamp()))
            });
            (config, run_dir)
        }
    };
    if let Some(seed) = args.seed {
        config.train.seed = seed;
    }
    if let Some(steps) = args.steps {
        config.train.total_steps = steps;
    }
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("installing the Ctrl-C handler")?;
    let options = TrainOptions {
        run_dir: run_dir.clone(),
        resume: args.resume.is_some(),
        progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        stop: Some(stop),
    };
    eprintln!("training into {}", run_dir.display());
    let summary = train(&config, &options, &mut NoHooks)
        .with_context(|| format!("training run {}", run_dir.display()))?;
    let r = &summary.last.recent;
    eprintln!(
        "{} after {} steps, {} rounds, {} updates per agent: recent success {:.3}, self-collision {:.3}, joint limit {:.3}, reach {:.3}, singularity {:.3}; checkpoint in {}",
        if summary.interrupted {
            "stopped"
        } else {
            "done"
        },
        summary.steps,
        summary.rounds,
        summary.updates,
        r.success,
        r.self_collision,
        r.joint_limit,
        r.reach,
        r.singularity,
        run_dir.join("checkpoint").display()
    );
    if config.train.average_window_share > 0.0 {
        eprintln!(
            "deployable policy (the average of the snapshots of the last {} % of the steps): {}; \
             `evaluate --checkpoint {}` and `export` take it",
            100.0 * config.train.average_window_share,
            run_dir.join("average").display(),
            run_dir.display()
        );
    }
    Ok(())
}

/// `YYYYmmdd-HHMMSS` in UTC.
fn utc_timestamp() -> String {
    let t = dual_arm_sac::utc::UtcTime::now();
    format!(
        "{:04}{:02}{:02}-{:02}{:02}{:02}",
        t.year, t.month, t.day, t.hour, t.minute, t.second
    )
}
