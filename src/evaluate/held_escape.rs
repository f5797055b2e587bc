//! `--held-escape p`: an arm that the safety layer held in its last cycle
//! ([`DualArmEnv::held`]) acts uniformly at random with probability p instead of taking the
//! planner's action (planners that issue joint targets are left as they are). A held state does not change, so a deterministic planner held once
//! repeats the rejected action for good; every random action still goes through the same
//! safety layer, so it can only move the arm where a
//! step is allowed. Seeded per task, so results stay independent of the thread count.

use dual_arm_env::ArmSide;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::planners::{Command, Planner, Replanning};
use dual_arm_env::task::Task;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::random_action::random_action_with_probability;

/// `inner` with random actions for held arms.
pub struct HeldEscape {
    inner: Box<dyn Planner>,
    probability: f64,
    rng: ChaCha8Rng,
}

impl HeldEscape {
    /// Wraps `inner`; `seed` seeds this task's draws.
    pub fn new(inner: Box<dyn Planner>, probability: f64, seed: u64) -> Self {
        Self {
            inner,
            probability,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }
}

impl Planner for HeldEscape {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn plan(&mut self, env: &DualArmEnv, task: &Task) -> bool {
        self.inner.plan(env, task)
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        let mut command = self.inner.command(env);
        if let Command::Actions(actions) = &mut command {
            for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                if env.held(side) {
                    random_action_with_probability(
                        self.probability,
                        &mut self.rng,
                        &mut actions[i],
                    );
                }
            }
        }
        command
    }

    fn replanning(&self) -> Replanning {
        self.inner.replanning()
    }

    fn takes_turns(&self) -> bool {
        self.inner.takes_turns()
    }
}
