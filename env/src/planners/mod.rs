//! Motion planners judged by the environment's rules (SPEC §8): the classical baselines of the
//! paper's Tables 5–7 and RRT-Connect, the episode runner that steps them through
//! [`DualArmEnv`](crate::env::DualArmEnv)'s safety layer, and the seeded evaluation task lists.

mod episode;
mod joint_linear;
mod planner;
mod rrt_connect;
mod rrt_replan;
mod task_list;
mod workspace_linear;

pub use episode::{
    ArmEvents, DEADLOCK_CYCLES, EpisodeOptions, EpisodeRecord, EventCycles, PickPlaceStats,
    Tracking, rotation_angle_rad, run_episode,
};
pub use joint_linear::{JointLinear, SPEED_MARGIN};
pub use planner::{Command, Planner, Replanning, sync_step};
pub use rrt_connect::{RrtConfig, RrtConnect, RrtPath, plan_rrt_connect};
pub use rrt_replan::{RrtReplan, cycles_waited};
pub use task_list::{sample_tasks, scenario_seed};
pub use workspace_linear::{ArmAnglePath, WorkspaceLinear};
