//! The SAC-v1 learner (Haarnoja et al. 2018, the paper's §II-A): networks, replay, losses,
//! agents, checkpoints and policy inference.

pub mod agent;
pub mod backend;
pub mod checkpoint;
pub mod config;
pub mod dual;
pub mod fused_adam;
pub mod inference;
pub mod losses;
pub mod networks;
pub mod noise;
pub mod pendulum;
pub mod replay;
pub mod scalar_adam;
pub mod squashed_gaussian;

pub use agent::{
    Agent, AgentError, AgentWeights, CriticSnapshot, Optimizers, TrainedNetworks, UpdateStats,
};
pub use backend::Backend;
pub use checkpoint::CheckpointError;
pub use config::{AlphaConfig, AlphaMode, ConfigError, NetworkShape, SacConfig};
pub use dual::DualAgents;
pub use fused_adam::{AdamStateError, MlpAdam, Moments};
pub use inference::PolicyInference;
pub use networks::{LayerWeights, Mlp, MlpConfig, PolicyNetwork, SoftQNetwork, ValueNetwork};
pub use replay::{ReplayBatch, ReplayBuffer, ReplayError, ReplaySet, TransitionRef};
