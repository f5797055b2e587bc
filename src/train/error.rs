//! `TrainError`: why training stopped early, naming the file, the arm and the step.

use std::path::{Path, PathBuf};

use dual_arm_env::ArmSide;

use super::checkpoint::RunCheckpointError;
use super::plots::PlotError;
use super::policies::AverageError;
use crate::sac::{AgentError, ConfigError};

/// Why training stopped early.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// The robot does not load.
    #[error("robot: {0}")]
    Robot(#[from] dual_arm_env::RobotError),
    /// The environment failed.
    #[error("environment: {0}")]
    Env(#[from] dual_arm_env::env::EnvError),
    /// The SAC config is invalid.
    #[error("sac config: {0}")]
    Config(#[from] ConfigError),
    /// A gradient step failed, e.g. a loss turned NaN; the last checkpoint was left as it was.
    #[error(
        "{arm} agent at step {step}: {source}; training stopped, the last good checkpoint is in {checkpoint}"
    )]
    Update {
        /// Which agent.
        arm: ArmSide,
        /// Vector step.
        step: u64,
        /// The failure.
        source: AgentError,
        /// Where the last good checkpoint is.
        checkpoint: PathBuf,
    },
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] RunCheckpointError),
    /// A log file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The evaluation during training failed.
    #[error("evaluation during training: {0}")]
    Evaluation(#[from] crate::evaluate::EvalError),
    /// The deployable policy (`average/`) could not be written.
    #[error("the average policy: {0}")]
    Average(#[from] AverageError),
    /// `--resume` on a run with another config.
    #[error("resume {run_dir}: {message}")]
    Resume {
        /// The run.
        run_dir: PathBuf,
        /// What differs.
        message: String,
    },
}

/// An OS error on `path` as a [`TrainError::Io`].
pub(crate) fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> TrainError + '_ {
    move |source| TrainError::Io {
        path: path.to_path_buf(),
        source,
    }
}
