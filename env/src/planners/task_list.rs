//! Evaluation task lists: N tasks of one scenario from a seed, each drawn from its own derived
//! RNG, so the list is the same for every planner, run and thread count.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::config::Scenario;
use crate::robot::DualArmRobot;
use crate::sampler::{TaskError, TaskSampler};
use crate::task::Task;
use crate::vec_env::env_seed;

/// The seed of one scenario's task list, derived from the evaluation seed.
pub fn scenario_seed(seed: u64, scenario: Scenario) -> u64 {
    let k = match scenario {
        Scenario::Random => 0,
        Scenario::FixedOrientation => 1,
        Scenario::CollisionProne => 2,
        Scenario::MovingTarget => 3,
        Scenario::PickPlace => 4,
    };
    // Offset from the training environments' indices (0, 1, 2, ...) of the same seed.
    env_seed(seed, 1_000_000 + k)
}

/// `n` tasks of `sampler.scenario()` at S = `range`; task i comes from its own RNG seeded from
/// (`seed`, scenario, i).
pub fn sample_tasks(
    robot: &DualArmRobot,
    sampler: &TaskSampler,
    range: f64,
    n: usize,
    seed: u64,
) -> Result<Vec<Task>, TaskError> {
    let base = scenario_seed(seed, sampler.scenario());
    (0..n)
        .into_par_iter()
        .map(|i| {
            sampler.sample(
                robot,
                range,
                &mut ChaCha8Rng::seed_from_u64(env_seed(base, i)),
            )
        })
        .collect()
}
