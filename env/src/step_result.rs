//! What one cycle of [`crate::env::DualArmEnv`] gives back: per arm an [`ArmStep`] (the
//! transition's s', reward, events, termination), for both a [`StepResult`].

use crate::hindsight::ToolPose;
use crate::observation::FULL_OBS_DIM;
use crate::reward::DenseReward;
use crate::robot::ArmSide;
use crate::safety::Events;

/// An observation vector; the first `ObservationSpec::dim()` entries are used.
pub type Observation = [f32; FULL_OBS_DIM];

/// What one arm got from one cycle.
#[derive(Clone, Copy, Debug)]
pub struct ArmStep {
    /// The observation after the cycle (the transition's s').
    pub observation: Observation,
    /// Reward of the cycle.
    pub reward: f32,
    /// Dense reward terms (reported even on event cycles).
    pub dense: DenseReward,
    /// Events of the cycle.
    pub events: Events,
    /// The arm reached its target within the current tolerances this cycle.
    pub terminated: bool,
    /// The round hit `max_steps` before the arm reached its target.
    pub truncated: bool,
    /// The arm acted this cycle; false while it waits, reached, for the other arm (no transition).
    pub active: bool,
    /// The arm acted but did not move: the safety layer held it (every step it tried was
    /// rejected), so its joint target is where it was.
    pub held: bool,
    /// Tool position error after the cycle (m).
    pub pos_error_m: f64,
    /// Tool orientation error after the cycle (quaternion distance).
    pub quat_error: f64,
    /// The 15 collision indices after the cycle.
    pub collision_indices: [f64; 15],
    /// The tool pose after the cycle, as observed (hindsight relabelling).
    pub tool: ToolPose,
    /// The arm's joints after the cycle (rad).
    pub joints_rad: [f64; 7],
}

/// What one cycle gave both arms.
#[derive(Clone, Copy, Debug)]
pub struct StepResult {
    /// Right arm.
    pub right: ArmStep,
    /// Left arm.
    pub left: ArmStep,
    /// The round is over (both reached, or truncated); call `reset` before the next step.
    pub round_ended: bool,
    /// The round ended with both arms at their targets.
    pub round_succeeded: bool,
    /// Cycles of the round so far, this one included.
    pub cycle_in_round: usize,
}

impl StepResult {
    /// The step of one arm.
    pub fn arm(&self, side: ArmSide) -> &ArmStep {
        match side {
            ArmSide::Right => &self.right,
            ArmSide::Left => &self.left,
        }
    }
}
