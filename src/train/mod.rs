//! Training (`cargo run --release --bin train`): config files, the loop, metrics, plots and
//! run checkpoints.

pub mod checkpoint;
pub mod config;
mod error;
pub mod evaluation;
pub mod hindsight;
pub mod metrics;
pub mod plots;
pub mod policies;
pub(crate) mod run_config;
pub mod run_dir;
pub mod tensorboard;
pub mod trainer;

pub use config::{TrainConfig, TrainConfigError, TrainSection};
pub use trainer::{NoHooks, TrainError, TrainHooks, TrainOptions, TrainSummary, train};
