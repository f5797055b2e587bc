//! What an evaluation produced: per scenario its task list, every planner's records and
//! summaries (the runner fills it, the report and the plots read it).

use std::path::Path;

use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::planners::EpisodeRecord;
use dual_arm_env::task::Task;

use super::{EvalError, PlannerKind, PlannerSummary};

/// Everything an evaluation produced.
#[derive(Clone, Debug)]
pub struct EvalResults {
    /// The environment settings used (mode and timeout included).
    pub env: EnvConfig,
    /// Per scenario, in the order asked.
    pub scenarios: Vec<ScenarioResults>,
}

/// One scenario's task list, records and summaries.
#[derive(Clone, Debug)]
pub struct ScenarioResults {
    /// The scenario.
    pub scenario: Scenario,
    /// The task list every planner ran.
    pub tasks: Vec<Task>,
    /// Per planner, one record per task.
    pub records: Vec<(PlannerKind, Vec<EpisodeRecord>)>,
    /// Per planner, in the same order.
    pub summaries: Vec<PlannerSummary>,
}

/// Creates `dir` (and parents).
pub(crate) fn create_dir(dir: &Path) -> Result<(), EvalError> {
    std::fs::create_dir_all(dir).map_err(|source| EvalError::Io {
        path: dir.to_path_buf(),
        source,
    })
}
