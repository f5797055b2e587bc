//! `EvalOptions`: which planners, scenarios, tasks and outputs an evaluation covers.

use std::path::PathBuf;

use dual_arm_env::config::{Scenario, SimMode};
use serde::{Deserialize, Serialize};

/// A planner the evaluation can run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlannerKind {
    /// The learned planner (a checkpoint's two policies, mean actions).
    Sac,
    /// The same with the pick-place cell's turn-taking rule (beyond the paper; other
    /// scenarios: as `sac`).
    SacTurns,
    /// Joint-space interpolation, speed-limited.
    JointLinear,
    /// Straight line + slerp in the workspace, arm angle interpolated, IK each cycle.
    WorkspaceLinear,
    /// The same with the arm angle held at its start value.
    WorkspaceLinearHeld,
    /// RRT-Connect in the 14-D joint space, replayed at the joint speed limit.
    RrtConnect,
}

impl PlannerKind {
    /// Every planner, in table order.
    pub const ALL: [PlannerKind; 6] = [
        PlannerKind::JointLinear,
        PlannerKind::WorkspaceLinear,
        PlannerKind::RrtConnect,
        PlannerKind::WorkspaceLinearHeld,
        PlannerKind::Sac,
        PlannerKind::SacTurns,
    ];

    /// Whether the planner is a checkpoint's policies.
    pub fn is_learned(self) -> bool {
        matches!(self, PlannerKind::Sac | PlannerKind::SacTurns)
    }

    /// The name on the command line and in the tables.
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Sac => "sac",
            PlannerKind::SacTurns => "sac-turns",
            PlannerKind::JointLinear => "joint-linear",
            PlannerKind::WorkspaceLinear => "workspace-linear",
            PlannerKind::WorkspaceLinearHeld => "workspace-linear-held",
            PlannerKind::RrtConnect => "rrt-connect",
        }
    }

    /// The method's name as the paper's tables write it.
    pub fn table_name(self) -> &'static str {
        match self {
            PlannerKind::Sac => "Proposed (SAC), sac",
            PlannerKind::SacTurns => "Proposed (SAC) taking turns, sac-turns",
            PlannerKind::JointLinear => "Trajectory planning in joint space, joint-linear",
            PlannerKind::WorkspaceLinear => "Trajectory planning in workspace, workspace-linear",
            PlannerKind::WorkspaceLinearHeld => {
                "Trajectory planning in workspace (φ held), workspace-linear-held"
            }
            PlannerKind::RrtConnect => "RRT-Connect (offline), rrt-connect",
        }
    }
}

/// What to evaluate.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalOptions {
    /// Planners, in the order given.
    pub planners: Vec<PlannerKind>,
    /// Run directory (or its `checkpoint/` folder) of the learned planner; its `config.toml`
    /// then sets the robot and environment.
    pub checkpoint: Option<PathBuf>,
    /// Config file for the robot and environment when there is no checkpoint
    /// (default: configs/default.toml).
    pub config: PathBuf,
    /// Scenarios, each with its own task list.
    pub scenarios: Vec<Scenario>,
    /// Tasks per scenario (default: 1000).
    pub tasks: usize,
    /// Seed of the task lists (default: 0).
    pub seed: u64,
    /// Eq. 25's S of the task lists (default: 1, the paper's text; the authors' evaluation
    /// script draws at 0.7).
    pub range: f64,
    /// Override of the config's simulation mode.
    pub mode: Option<SimMode>,
    /// Override of the timeout in cycles (default: the config's `env.max_steps`).
    pub max_steps: Option<usize>,
    /// Output directory for results.md, results.json and the PNGs.
    pub out_dir: PathBuf,
    /// Tasks per scenario and planner drawn as trajectory pictures (default: 2).
    pub plot_tasks: usize,
    /// Planners that issue tool actions (`sac`, `workspace-linear`, `workspace-linear-held`): probability that an arm
    /// held in its last cycle acts uniformly at random (default: 0, off; see `HeldEscape`).
    pub held_escape: f64,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            planners: PlannerKind::ALL[..3].to_vec(),
            checkpoint: None,
            config: PathBuf::from("configs/default.toml"),
            scenarios: vec![
                Scenario::Random,
                Scenario::FixedOrientation,
                Scenario::CollisionProne,
            ],
            tasks: 1000,
            seed: 0,
            range: 1.0,
            mode: None,
            max_steps: None,
            out_dir: PathBuf::from("evaluation"),
            plot_tasks: 2,
            held_escape: 0.0,
        }
    }
}
