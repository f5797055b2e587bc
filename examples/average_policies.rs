//! Averages a run's policy snapshots (`policies/<step>/`, kept at every checkpoint) from a step on
//! into a policy-only checkpoint that `evaluate` and `export` take.
//!
//! ```sh
//! cargo run --release --example average_policies -- RUN_DIR FROM_STEP OUT_DIR
//! ```

use std::path::PathBuf;

use anyhow::Context;
use dual_arm_sac::train::policies::average_policies;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: average_policies RUN_DIR FROM_STEP OUT_DIR";
    let run = PathBuf::from(args.first().context(usage)?);
    let from: u64 = args.get(1).context(usage)?.parse().context("FROM_STEP")?;
    let out = PathBuf::from(args.get(2).context(usage)?);
    let steps = average_policies(&run, from, &out)?;
    println!(
        "averaged {} snapshots (steps {}–{}) into {}",
        steps.len(),
        steps[0],
        steps[steps.len() - 1],
        out.display()
    );
    Ok(())
}
