//! Hindsight relabelling in training (`train.hindsight_relabels = k`, HER's "future" strategy):
//! each arm's transitions of a round are kept until the arm's part of the round ends (it reached
//! its target, or the round timed out); then every transition is stored k more times, each with
//! the target replaced by a pose the arm reached later in the same round — observations, reward
//! and "reached" rewritten by the environment's own rules (`dual_arm_env::hindsight`).

use dual_arm_env::ArmModel;
use dual_arm_env::config::EnvConfig;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::hindsight::{ArmTransitionPoses, HindsightGoal, relabel};
use dual_arm_env::observation::ObservationSpec;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::sac::{ReplayError, ReplaySet};

/// One arm's transitions of the round in progress in one environment.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ArmEpisode {
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<[f32; 8]>,
    truncated: Vec<bool>,
    poses: Vec<ArmTransitionPoses>,
}

/// Where relabelled transitions go and what rewrites them.
pub struct Relabelling<'a> {
    /// Relabelled copies per transition.
    pub relabels: usize,
    /// The arm.
    pub arm: &'a ArmModel,
    /// The observation layout.
    pub spec: &'a ObservationSpec,
    /// The environment's reward settings.
    pub env: &'a EnvConfig,
    /// The tolerances of "reached".
    pub curriculum: &'a Curriculum,
}

impl ArmEpisode {
    /// Transitions kept.
    pub fn len(&self) -> usize {
        self.actions.len()
    }

    /// Whether none is kept.
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Keeps one transition (as stored in replay) and its poses.
    pub fn push(
        &mut self,
        obs: &[f32],
        action: &[f32; 8],
        next_obs: &[f32],
        truncated: bool,
        poses: ArmTransitionPoses,
    ) {
        self.obs.extend_from_slice(obs);
        self.next_obs.extend_from_slice(next_obs);
        self.actions.push(*action);
        self.truncated.push(truncated);
        self.poses.push(poses);
    }

    /// The arm's part of the round ended: stores `how.relabels` copies of every kept transition
    /// in buffer `env_index` of `replay`, each toward the pose reached after a transition drawn
    /// uniformly from itself to the last, then forgets them (keeping the allocations). Returns
    /// the number stored.
    pub fn relabel_into(
        &mut self,
        how: &Relabelling,
        rng: &mut ChaCha8Rng,
        replay: &mut ReplaySet,
        env_index: usize,
    ) -> Result<usize, ReplayError> {
        let n = self.len();
        let dim = how.spec.dim();
        let goals: Vec<HindsightGoal> = self
            .poses
            .iter()
            .map(|p| HindsightGoal::reached(how.arm, p))
            .collect();
        let (mut obs, mut next_obs) = (vec![0.0f32; dim], vec![0.0f32; dim]);
        let mut stored = 0;
        for t in 0..n {
            for _ in 0..how.relabels {
                let goal = &goals[rng.random_range(t..n)];
                obs.copy_from_slice(&self.obs[t * dim..(t + 1) * dim]);
                next_obs.copy_from_slice(&self.next_obs[t * dim..(t + 1) * dim]);
                let (reward, reached) = relabel(
                    how.arm,
                    how.spec,
                    how.env,
                    how.curriculum,
                    &self.poses[t],
                    goal,
                    &mut obs,
                    &mut next_obs,
                );
                let truncated = self.truncated[t] && !reached;
                replay.push(
                    env_index,
                    &obs,
                    &self.actions[t],
                    reward,
                    &next_obs,
                    reached,
                    truncated,
                )?;
                stored += 1;
            }
        }
        self.obs.clear();
        self.next_obs.clear();
        self.actions.clear();
        self.truncated.clear();
        self.poses.clear();
        Ok(stored)
    }
}
