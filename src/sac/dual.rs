//! The two agents of the dual-arm robot (right, left), each with its own networks and replay.

use rand::Rng;

use super::agent::{Agent, AgentError, UpdateStats};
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

    /// One gradient step of each agent, the two on two OS threads at once (each agent draws from
    /// its own RNG, so the result does not depend on the scheduling). On a 2-core machine this
    /// beats running them one after the other with intra-op threads: see the README's bench table.
    pub fn update_both<R: Rng + Send>(
        &mut self,
        rng_right: &mut R,
        rng_left: &mut R,
    ) -> (
        Result<UpdateStats, AgentError>,
        Result<UpdateStats, AgentError>,
    ) {
        let (right, left) = (&mut self.right, &mut self.left);
        std::thread::scope(|scope| {
            let handle = scope.spawn(|| left.update(rng_left));
            let stats_right = right.update(rng_right);
            let stats_left = handle.join().expect("left-arm update thread panicked");
            (stats_right, stats_left)
        })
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
