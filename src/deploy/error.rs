//! `DeployError`: everything that can go wrong exporting, loading or running a bundle; every
//! variant names the file (and the field or tensor) it is about.

use std::path::PathBuf;

use dual_arm_env::ArmSide;

/// An export, a bundle load or a planner cycle that failed.
#[derive(Debug, thiserror::Error)]
pub enum DeployError {
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// File or directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The checkpoint to export cannot be used.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The checkpoint folder or file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The checkpoint's config does not load.
    #[error(transparent)]
    TrainConfig(#[from] crate::train::TrainConfigError),
    /// A checkpoint's policy does not load.
    #[error(transparent)]
    Policy(#[from] crate::sac::CheckpointError),
    /// `manifest.json` is not valid JSON or misses / mistypes a field.
    #[error("bundle manifest {path}: `{field}`: {message}")]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// The JSON field (dotted path).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The manifest is of a format version this build does not read.
    #[error(
        "bundle manifest {path}: `format_version` is {found}, this build reads version {supported} \
         (export the checkpoint again with this build)"
    )]
    UnsupportedVersion {
        /// The manifest file.
        path: PathBuf,
        /// Version in the file.
        found: u64,
        /// Version this build reads.
        supported: u32,
    },
    /// A weight file is corrupt, or its tensors do not have the shapes the manifest gives.
    #[error("bundle weights {path}: {field}: {message}")]
    Weights {
        /// The safetensors file.
        path: PathBuf,
        /// Tensor name (or `file`).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A file of the bundle is not the one the manifest recorded (URDF, role map, weights).
    #[error(
        "bundle file {path} differs from the one recorded in the manifest (`{field}`: expected \
         sha256 {expected}, found {actual}){hint}"
    )]
    HashMismatch {
        /// The file.
        path: PathBuf,
        /// Manifest field holding the hash.
        field: &'static str,
        /// Hash in the manifest.
        expected: String,
        /// Hash of the file.
        actual: String,
        /// What this means for the user.
        hint: &'static str,
    },
    /// The bundle's robot does not load.
    #[error("bundle robot {path}: {source}")]
    Robot {
        /// Role map or URDF.
        path: PathBuf,
        /// Why.
        source: Box<dual_arm_env::RobotError>,
    },
    /// The environment (safety layer) could not be built.
    #[error("planner environment: {0}")]
    Env(#[from] dual_arm_env::env::EnvError),
    /// A planner input is NaN, infinite or out of range.
    #[error("planner input `{field}[{index}]` = {value}: {reason}")]
    Input {
        /// `joints_right`, `joints_left`, `target_right.position_m`, ...
        field: &'static str,
        /// Entry within the field.
        index: usize,
        /// The value given.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
    /// The policy produced a non-finite action (corrupt weights or extreme input).
    #[error("{side:?} policy output is not finite for this input")]
    NonFiniteAction {
        /// Which arm.
        side: ArmSide,
    },
}

/// `map_err` helper for file system errors.
pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> DeployError {
    let path = path.into();
    move |source| DeployError::Io { path, source }
}
