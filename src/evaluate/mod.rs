//! Evaluation (`cargo run --release --bin evaluate`, SPEC §8): the paper's test scenarios for the
//! learned planner and the baselines on identical seeded task lists, with Tables 5–7, JSON and
//! plots.

mod error;
mod held_escape;
mod options;
mod plots;
mod report;
mod results;
mod runner;
mod sac_planner;
mod summary;
mod table8;

pub use error::EvalError;
pub use held_escape::HeldEscape;
pub use options::{EvalOptions, PlannerKind};
pub use plots::{write_paths_picture, write_rate_chart, write_trajectory_picture};
pub use report::{markdown_tables, write_results};
pub use results::{EvalResults, ScenarioResults};
pub use runner::{TaskListSpec, evaluate, evaluate_scenario};
pub use sac_planner::{SacPlanner, resolve_checkpoint};
pub use summary::{EventShares, PlannerSummary, ReplanningShares, TrackingSummary, mean_and_p95};
pub use table8::{
    Table8, Table8Line, Table8Rates, Table8Row, Table8Run, lines_of, markdown as table8_markdown,
    table8,
};
