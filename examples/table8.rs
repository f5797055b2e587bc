//! The paper's Table 8 from trained runs: each run's row is read from its config (which input
//! group or reward term is off), all are evaluated on the same Table 5 tasks, and the table is
//! written in the paper's layout with the paper's numbers beside ours (`OUT/results.md`,
//! `OUT/results.json`, `OUT/table8.png`). Give a row several runs (seeds) for its spread.
//!
//! ```sh
//! cargo run --release --example table8 -- [--tasks 1000] [--seed 0] [--out table8] RUN...
//! ```

use std::path::PathBuf;

use anyhow::{Context, bail};
use dual_arm_sac::evaluate::{table8, table8_markdown};

fn main() -> anyhow::Result<()> {
    let (mut tasks, mut seed, mut out, mut runs) =
        (1000usize, 0u64, PathBuf::from("table8"), vec![]);
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().with_context(|| format!("{name} needs a value"));
        match arg.as_str() {
            "--tasks" => tasks = value("--tasks")?.parse().context("--tasks: a count")?,
            "--seed" => seed = value("--seed")?.parse().context("--seed: an integer")?,
            "--out" => out = PathBuf::from(value("--out")?),
            flag if flag.starts_with("--") => bail!("unknown option {flag}"),
            run => runs.push(PathBuf::from(run)),
        }
    }
    let table = table8(&runs, tasks, seed, &out)?;
    print!("{}", table8_markdown(&table));
    println!("written to {}", out.display());
    Ok(())
}
