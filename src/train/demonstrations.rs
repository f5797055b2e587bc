//! Demonstrations (`train.demonstrations`, issue 28's teacher lever): after a training round
//! with a self-collision, RRT-Connect's collision-free path for the same task is driven through
//! the policies' own action space ([`RrtTeacher`]) in a scratch environment, and every cycle
//! of it goes into both agents' replays beside the round's own transitions (SACfD-style mixing,
//! without a behaviour-cloning term). The critics then see, for the states the policy collided
//! from, a way around with its return.

use std::sync::Arc;

use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::{DualArmEnv, EnvError};
use dual_arm_env::planners::{Command, Planner, RrtConfig, RrtTeacher};
use dual_arm_env::task::Task;
use dual_arm_env::{ArmSide, DualArmRobot};

use crate::sac::DualAgents;
use crate::sac::replay::ReplayError;

/// A demonstration that could not be recorded.
#[derive(Debug, thiserror::Error)]
pub enum DemonstrationError {
    /// The scratch environment refused a step.
    #[error(transparent)]
    Env(#[from] EnvError),
    /// A transition could not be stored.
    #[error(transparent)]
    Replay(#[from] ReplayError),
}

/// The teacher's scratch environment (the training env's config, its own state).
pub struct Teacher {
    env: DualArmEnv,
}

impl Teacher {
    /// A teacher for environments built from `config`.
    pub fn new(
        robot: Arc<DualArmRobot>,
        config: &dual_arm_env::config::EnvConfig,
    ) -> Result<Self, EnvError> {
        Ok(Self {
            env: DualArmEnv::new(robot, config, 0, 1.0)?,
        })
    }

    /// Drives `task` from its start with the teacher and stores each arm's active cycles in its
    /// agent's replay buffer `buffer`, rewarded and terminated at `curriculum`'s tolerances as
    /// the training round was. Returns the transitions stored per agent (none where RRT-Connect
    /// found no path).
    pub fn demonstrate(
        &mut self,
        task: &Task,
        curriculum: &Curriculum,
        buffer: usize,
        agents: &mut DualAgents,
    ) -> Result<[u64; 2], DemonstrationError> {
        let env = &mut self.env;
        env.start_round(*task);
        let mut teacher = RrtTeacher::new(RrtConfig::default());
        let mut stored = [0; 2];
        if !teacher.plan(env, task) {
            return Ok(stored);
        }
        let dim = env.spec().dim();
        let mut obs = [vec![0.0f32; dim], vec![0.0f32; dim]];
        loop {
            for (o, side) in obs.iter_mut().zip(ArmSide::BOTH) {
                o.copy_from_slice(env.observation(side));
            }
            let Command::Actions(actions) = teacher.command(env) else {
                unreachable!("the teacher commands tool actions")
            };
            let r = env.step(&actions, curriculum)?;
            for (a, (agent, step)) in [(&mut agents.right, &r.right), (&mut agents.left, &r.left)]
                .into_iter()
                .enumerate()
            {
                if !step.active {
                    continue;
                }
                agent.replay_mut().push(
                    buffer,
                    &obs[a],
                    &actions[a],
                    step.reward,
                    &step.observation[..dim],
                    step.terminated,
                    step.truncated,
                )?;
                stored[a] += 1;
            }
            if r.round_ended {
                return Ok(stored);
            }
        }
    }
}
