//! `VecEnv`: N dual-arm environments stepped in parallel with rayon (§II-D-2), each with its own
//! seed, sharing one curriculum. Results do not depend on the number of threads: every
//! environment owns its RNG, and the curriculum advances after the parallel step, in
//! environment order. In kinematic mode a step is so cheap (≈ 4 µs) that waking another thread
//! costs more than it saves, so by default (`parallel = "auto"`) only dynamic mode uses rayon.

use std::sync::Arc;

use rayon::prelude::*;

use crate::config::{EnvConfig, Parallelism, SimMode};
use crate::curriculum::Curriculum;
use crate::env::{DualArmEnv, EnvError, StepResult};
use crate::robot::{ArmSide, DualArmRobot};

/// Per-environment seed derived from the run seed (SplitMix64 of seed + index), so that
/// neighbouring run seeds do not give overlapping streams.
pub fn env_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed.wrapping_add((index as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Parallel environments and their shared curriculum.
pub struct VecEnv {
    envs: Vec<DualArmEnv>,
    curriculum: Curriculum,
    results: Vec<Option<StepResult>>,
    parallel: bool,
}

impl VecEnv {
    /// `config.num_envs` environments seeded from `seed`.
    pub fn new(robot: Arc<DualArmRobot>, config: &EnvConfig, seed: u64) -> Result<Self, EnvError> {
        let curriculum = Curriculum::new(config.curriculum);
        let envs = (0..config.num_envs)
            .into_par_iter()
            .map(|i| {
                DualArmEnv::new(
                    Arc::clone(&robot),
                    config,
                    env_seed(seed, i),
                    curriculum.range,
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let results = vec![None; envs.len()];
        let parallel = match config.parallel {
            Parallelism::Auto => config.mode == SimMode::Dynamic,
            Parallelism::Always => true,
            Parallelism::Never => false,
        };
        Ok(Self {
            envs,
            curriculum,
            results,
            parallel,
        })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are no environments.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Whether `step` spreads the environments over rayon's threads.
    pub fn is_parallel(&self) -> bool {
        self.parallel
    }

    /// The environments.
    pub fn envs(&self) -> &[DualArmEnv] {
        &self.envs
    }

    /// Mutable access, e.g. to restore RNG states from a checkpoint.
    pub fn envs_mut(&mut self) -> &mut [DualArmEnv] {
        &mut self.envs
    }

    /// The shared curriculum.
    pub fn curriculum(&self) -> &Curriculum {
        &self.curriculum
    }

    /// Restores the curriculum from a checkpoint.
    pub fn set_curriculum(&mut self, curriculum: Curriculum) {
        self.curriculum = curriculum;
    }

    /// Steps every environment with its pair of actions (`actions[i]` = [right, left] of env i).
    /// Rounds that ended advance the curriculum (if both arms reached) and are reset; the
    /// returned results hold each round's final observations, the environments already hold
    /// the next round's.
    pub fn step(&mut self, actions: &[[[f32; 8]; 2]]) -> Result<&[Option<StepResult>], EnvError> {
        assert_eq!(
            actions.len(),
            self.envs.len(),
            "one action pair per environment"
        );
        // All checked before any environment steps: a bad action must not leave some stepped.
        for (env, pair) in actions.iter().enumerate() {
            for (action, side) in pair.iter().zip(ArmSide::BOTH) {
                if action.iter().any(|v| !v.is_finite()) {
                    return Err(EnvError::NonFiniteActionInEnv {
                        env,
                        side,
                        action: *action,
                    });
                }
            }
        }
        let curriculum = self.curriculum;
        let step_one = |((env, slot), a): (
            (&mut DualArmEnv, &mut Option<StepResult>),
            &[[f32; 8]; 2],
        )|
         -> Result<(), EnvError> {
            *slot = Some(env.step(a, &curriculum)?);
            Ok(())
        };
        if self.parallel {
            self.envs
                .par_iter_mut()
                .zip(self.results.par_iter_mut())
                .zip(actions.par_iter())
                .try_for_each(step_one)?;
        } else {
            self.envs
                .iter_mut()
                .zip(self.results.iter_mut())
                .zip(actions.iter())
                .try_for_each(step_one)?;
        }
        for r in self.results.iter().flatten() {
            if r.round_succeeded {
                self.curriculum.advance();
            }
        }
        let range = self.curriculum.range;
        let ended = |r: &Option<StepResult>| r.as_ref().is_some_and(|r| r.round_ended);
        if self.parallel {
            self.envs
                .par_iter_mut()
                .zip(self.results.par_iter())
                .filter(|(_, r)| ended(r))
                .try_for_each(|(env, _)| env.reset(range))?;
        } else {
            self.envs
                .iter_mut()
                .zip(self.results.iter())
                .filter(|(_, r)| ended(r))
                .try_for_each(|(env, _)| env.reset(range))?;
        }
        Ok(&self.results)
    }
}
