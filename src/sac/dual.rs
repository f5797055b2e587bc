//! The two agents of the dual-arm robot (right, left), each with its own networks and replay.

use rand::Rng;

use super::agent::{Agent, AgentError, UpdateStats};
use super::checkpoint::CheckpointError;
use super::config::{ConfigError, SacConfig};

/// Right- and left-arm agents.
pub struct DualAgents {
    /// Agent of the right arm (y < 0).
    pub right: Agent,
    /// Agent of the left arm (y > 0).
    pub left: Agent,
}

impl DualAgents {
    /// Two fresh agents with the same config; their weights come from `seed` and `seed + 1`.
    pub fn new(config: &SacConfig, seed: u64) -> Result<Self, ConfigError> {
        Ok(Self {
            right: Agent::new(config.clone(), seed)?,
            left: Agent::new(config.clone(), seed.wrapping_add(1))?,
        })
    }

    /// Both agents of a checkpoint folder (`right/`, `left/`: networks and optimisers, no replay).
    pub fn load(dir: &std::path::Path, config: &SacConfig) -> Result<Self, CheckpointError> {
        Ok(Self {
            right: Agent::load(dir.join("right"), config)?,
            left: Agent::load(dir.join("left"), config)?,
        })
    }

    /// One gradient step of each agent, the two as a `rayon::join` (each agent draws from its own
    /// RNG, so the result does not depend on the scheduling). Both run on rayon workers, so
    /// Burn's intra-op parallel loops of one agent are only stolen by a worker the other agent
    /// leaves idle; with plain OS threads both agents would queue their loops on the same pool.
    pub fn update_both<R: Rng + Send>(
        &mut self,
        rng_right: &mut R,
        rng_left: &mut R,
    ) -> (
        Result<UpdateStats, AgentError>,
        Result<UpdateStats, AgentError>,
    ) {
        let (right, left) = (&mut self.right, &mut self.left);
        rayon::join(|| right.update(rng_right), || left.update(rng_left))
    }

    /// The same two steps one after the other on the calling thread.
    pub fn update_both_sequential(
        &mut self,
        rng_right: &mut impl Rng,
        rng_left: &mut impl Rng,
    ) -> (
        Result<UpdateStats, AgentError>,
        Result<UpdateStats, AgentError>,
    ) {
        (self.right.update(rng_right), self.left.update(rng_left))
    }
}
