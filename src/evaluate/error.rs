//! `EvalError`: what can stop an evaluation, each naming its file or input.

use std::path::PathBuf;

/// An evaluation that cannot run or write its results.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The config file does not load.
    #[error(transparent)]
    Config(#[from] crate::train::TrainConfigError),
    /// The robot does not load.
    #[error(transparent)]
    Robot(#[from] dual_arm_env::RobotError),
    /// The environment failed (task sampling, rapier world).
    #[error(transparent)]
    Env(#[from] dual_arm_env::env::EnvError),
    /// No task list could be drawn for a scenario.
    #[error(transparent)]
    Task(#[from] dual_arm_env::sampler::TaskError),
    /// `sac` was asked for without `--checkpoint`.
    #[error("planner sac needs a checkpoint (--checkpoint RUN_DIR)")]
    MissingCheckpoint,
    /// `--held-escape` outside [0, 1].
    #[error("--held-escape {0}: a probability, must be in [0, 1]")]
    HeldEscape(f64),
    /// `--range` outside (0, 1].
    #[error("--range {0}: eq. 25's S, must be in (0, 1]")]
    Range(f64),
    /// The checkpoint directory has no agents.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The directory given.
        path: PathBuf,
        /// What is missing or wrong.
        message: String,
    },
    /// A policy does not load.
    #[error("checkpoint {path}: {source}")]
    Policy {
        /// The agent directory.
        path: PathBuf,
        /// Why.
        source: crate::sac::CheckpointError,
    },
    /// An output file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Table 8's runs do not form a table (a run with two groups off, different task lists).
    #[error("table 8: {0}")]
    Table8(String),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::train::plots::PlotError),
}
