//! Policy snapshots and their average. A run keeps both policies of every checkpoint in
//! `policies/<step>/` (about 0.7 MB per snapshot with 2 × 256 networks) and, at every
//! checkpoint, the average of the latest ones in `average/` ([`write_average`],
//! `train.average_window_share`), the policy `evaluate` and `export` take for the run;
//! `average_policies` (also `examples/average_policies`) averages the snapshots from any step on
//! into such a policy-only run folder. Why: updated every second cycle, a policy changes quickly, and
//! any one snapshot reaches far fewer tasks than their average (docs/experiments.md).

use std::fs;
use std::path::{Path, PathBuf};

use super::run_dir::{
    AGENT_DIRS, AVERAGE_DIR, CHECKPOINT_DIR, CONFIG_FILE, POLICIES_DIR, ROBOT_DIR,
};
use super::{TrainConfig, TrainConfigError};
use crate::sac::checkpoint::write_policy;
use crate::sac::{CheckpointError, LayerWeights, Mlp, PolicyInference, PolicyNetwork};

/// The files of an agent checkpoint that make up its policy.
const POLICY_FILES: [&str; 2] = ["agent.json", "policy.bpk"];

/// Why averaging failed.
#[derive(Debug, thiserror::Error)]
pub enum AverageError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The failure.
        source: std::io::Error,
    },
    /// The run's config does not load.
    #[error(transparent)]
    Config(#[from] TrainConfigError),
    /// A snapshot does not load, or the average cannot be written.
    #[error(transparent)]
    Policy(#[from] CheckpointError),
    /// No snapshot at or after the step.
    #[error("{dir}: no policy snapshot at or after step {from}")]
    Empty {
        /// The run's `policies/`.
        dir: PathBuf,
        /// The first step asked for.
        from: u64,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> AverageError + '_ {
    move |source| AverageError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Copies both policies of the checkpoint in `run_dir` to `policies/<step>/`, durably
/// ([`crate::durable::replace_dir`]), so that a snapshot is whole or absent.
pub fn keep_snapshot(run_dir: &Path, step: u64) -> std::io::Result<()> {
    let dst = run_dir.join(POLICIES_DIR).join(step.to_string());
    crate::durable::replace_dir(
        &dst,
        |tmp| {
            for side in AGENT_DIRS {
                fs::create_dir_all(tmp.join(side))?;
                for f in POLICY_FILES {
                    fs::copy(
                        run_dir.join(CHECKPOINT_DIR).join(side).join(f),
                        tmp.join(side).join(f),
                    )?;
                }
            }
            Ok(())
        },
        |_, e| e,
    )
}

/// The first step of the average at `step`: the last `share` of the steps done.
pub fn average_from(step: u64, share: f64) -> u64 {
    step - ((share.clamp(0.0, 1.0) * step as f64) as u64).min(step)
}

/// Writes the run's deployable policy `run_dir/average/` durably: the average of its snapshots
/// from [`average_from`] to `step` ([`average_policies`]). Returns the steps averaged.
pub fn write_average(run_dir: &Path, step: u64, share: f64) -> Result<Vec<u64>, AverageError> {
    let mut steps = Vec::new();
    crate::durable::replace_dir(
        &run_dir.join(AVERAGE_DIR),
        |tmp| {
            steps = average_policies(run_dir, average_from(step, share), tmp)?;
            Ok(())
        },
        |path, source| AverageError::Io {
            path: path.to_path_buf(),
            source,
        },
    )?;
    Ok(steps)
}

/// Whether the run has a policy snapshot at `step`.
pub fn has_snapshot(run_dir: &Path, step: u64) -> bool {
    run_dir.join(POLICIES_DIR).join(step.to_string()).is_dir()
}

/// The snapshot steps of a run, ascending.
pub fn snapshot_steps(run_dir: &Path) -> Result<Vec<u64>, AverageError> {
    let dir = run_dir.join(POLICIES_DIR);
    let mut steps: Vec<u64> = fs::read_dir(&dir)
        .map_err(io(&dir))?
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse().ok())
        .collect();
    steps.sort_unstable();
    Ok(steps)
}

/// Averages the weights of the run's snapshots at steps ≥ `from` (each arm separately) into a
/// policy-only checkpoint `out/` (`config.toml`, `robot/`, `checkpoint/{config.toml, right,
/// left}`) and returns the steps averaged.
pub fn average_policies(run_dir: &Path, from: u64, out: &Path) -> Result<Vec<u64>, AverageError> {
    let ck = run_dir.join(CHECKPOINT_DIR);
    let config = TrainConfig::load(&ck.join(CONFIG_FILE))?;
    let steps: Vec<u64> = snapshot_steps(run_dir)?
        .into_iter()
        .filter(|s| *s >= from)
        .collect();
    if steps.is_empty() {
        return Err(AverageError::Empty {
            dir: run_dir.join(POLICIES_DIR),
            from,
        });
    }
    let device = config.sac.backend.device();
    let snapshot = |s: u64, side: &str| run_dir.join(POLICIES_DIR).join(s.to_string()).join(side);
    fs::create_dir_all(out.join(CHECKPOINT_DIR)).map_err(io(out))?;
    for side in AGENT_DIRS {
        let mut sum: Option<Vec<LayerWeights>> = None;
        for &s in &steps {
            let layers = PolicyInference::load(snapshot(s, side), &config.sac)?
                .policy()
                .mlp
                .to_weights();
            match &mut sum {
                None => sum = Some(layers),
                Some(acc) => {
                    for (a, l) in acc.iter_mut().zip(&layers) {
                        a.weight
                            .iter_mut()
                            .zip(&l.weight)
                            .for_each(|(x, y)| *x += y);
                        a.bias.iter_mut().zip(&l.bias).for_each(|(x, y)| *x += y);
                    }
                }
            }
        }
        let mut layers = sum.expect("at least one snapshot");
        let k = steps.len() as f32;
        for l in &mut layers {
            l.weight.iter_mut().for_each(|x| *x /= k);
            l.bias.iter_mut().for_each(|x| *x /= k);
        }
        let mlp = Mlp::from_weights(&layers, config.sac.leaky_relu_slope, &device);
        let policy = PolicyNetwork::new(mlp, &config.sac);
        let dir = out.join(CHECKPOINT_DIR).join(side);
        fs::create_dir_all(&dir).map_err(io(&dir))?;
        let manifest = snapshot(*steps.last().expect("non-empty"), side).join("agent.json");
        fs::copy(&manifest, dir.join("agent.json")).map_err(io(&manifest))?;
        write_policy(&dir, policy)?;
    }
    for f in [
        PathBuf::from(CONFIG_FILE),
        Path::new(CHECKPOINT_DIR).join(CONFIG_FILE),
    ] {
        let from = run_dir.join(&f);
        fs::copy(&from, out.join(&f)).map_err(io(&from))?;
    }
    let robot = run_dir.join(ROBOT_DIR);
    fs::create_dir_all(out.join(ROBOT_DIR)).map_err(io(out))?;
    for e in fs::read_dir(&robot).map_err(io(&robot))? {
        let p = e.map_err(io(&robot))?.path();
        fs::copy(
            &p,
            out.join(ROBOT_DIR).join(p.file_name().unwrap_or_default()),
        )
        .map_err(io(&p))?;
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::average_from;

    /// A 700 000-step run's window (the earlier default's), and the early stop of issue 28.
    #[test]
    fn the_window_is_the_last_share_of_the_steps() {
        assert_eq!(average_from(700_000, 0.3), 490_000); // snapshots 500 000 … 700 000
        assert_eq!(average_from(104_000, 0.3), 72_800); // 80 000, 100 000, 104 000
        assert_eq!(average_from(300, 1.0), 0);
        assert_eq!(average_from(300, 0.0), 300); // the checkpoint's own snapshot only
        assert_eq!(average_from(0, 0.3), 0);
    }
}
