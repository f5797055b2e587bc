//! `EnvError`: why the environment refused a step, a reset or a measured state.

use crate::robot::ArmSide;
use crate::sampler::TaskError;
use crate::world::WorldError;

/// Errors of the environment.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The task sampler failed.
    #[error(transparent)]
    Task(#[from] TaskError),
    /// The pick-and-place cell cannot be built for the robot.
    #[error(transparent)]
    PickPlace(#[from] crate::pick_place::CellError),
    /// The rapier world could not be built or stepped.
    #[error(transparent)]
    World(#[from] WorldError),
    /// An action contained NaN or infinity.
    #[error("{side:?} arm action {action:?} is not finite")]
    NonFiniteAction {
        /// Which arm.
        side: ArmSide,
        /// The action as given.
        action: [f32; 8],
    },
    /// An action of one environment of a [`crate::vec_env::VecEnv`] step contained NaN or
    /// infinity (found before any environment stepped).
    #[error("environment {env}: {side:?} arm action {action:?} is not finite")]
    NonFiniteActionInEnv {
        /// Which environment.
        env: usize,
        /// Which arm.
        side: ArmSide,
        /// The action as given.
        action: [f32; 8],
    },
    /// A joint target contained NaN or infinity.
    #[error("{side:?} arm joint target {joints:?} is not finite")]
    NonFiniteJoints {
        /// Which arm.
        side: ArmSide,
        /// The joint targets as given (rad).
        joints: [f64; 7],
    },
    /// A target pose (or its θ_tar) contained NaN or infinity.
    #[error("{side:?} arm target is not finite")]
    NonFiniteTarget {
        /// Which arm.
        side: ArmSide,
    },
    /// The environment was stepped after its round ended without a reset.
    #[error("step after the round ended: call reset first")]
    RoundOver,
}
