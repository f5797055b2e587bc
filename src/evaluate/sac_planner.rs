//! The learned planner `sac`: each arm's policy of a training checkpoint, deterministic mean
//! actions tanh(μ(s)), one per arm per cycle, as deployed.

use std::path::{Path, PathBuf};

use dual_arm_env::ArmSide;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::planners::{Command, Planner};
use dual_arm_env::task::Task;

use super::EvalError;
use crate::sac::PolicyInference;
use crate::train::TrainConfig;

/// The agent folder of a run: its deployable policy `RUN/average/checkpoint/` if present (the
/// average of the latest snapshots, `train.average_window_share`), else `RUN/checkpoint/` (the
/// latest raw policy), else `dir` itself when it holds `right/`, `left/` and `config.toml` (so
/// `RUN/checkpoint` selects the raw policy of a run that has an average).
pub fn resolve_checkpoint(dir: &Path) -> Result<PathBuf, EvalError> {
    use crate::train::run_dir::{AVERAGE_DIR, CHECKPOINT_DIR};
    let candidates = [
        dir.join(AVERAGE_DIR).join(CHECKPOINT_DIR),
        dir.join(CHECKPOINT_DIR),
        dir.to_path_buf(),
    ];
    candidates
        .into_iter()
        .find(|d| d.join("config.toml").is_file() && d.join("right").is_dir() && d.join("left").is_dir())
        .ok_or_else(|| EvalError::Checkpoint {
            path: dir.to_path_buf(),
            message: "no config.toml, right/ and left/ here, in average/checkpoint/ or in checkpoint/ (give a run directory of `train`)".into(),
        })
}

/// Both arms' policies.
#[derive(Clone, Debug)]
pub struct SacPlanner {
    policies: [PolicyInference; 2],
    action: [f32; 8],
    takes_turns: bool,
}

impl SacPlanner {
    /// Loads `right/` and `left/` of a checkpoint folder with the learner settings of `config`.
    pub fn load(checkpoint: &Path, config: &TrainConfig) -> Result<Self, EvalError> {
        let load = |side: &str| {
            let path = checkpoint.join(side);
            PolicyInference::load(&path, &config.sac)
                .map_err(|source| EvalError::Policy { path, source })
        };
        let policies = [load("right")?, load("left")?];
        for (p, side) in policies.iter().zip(["right", "left"]) {
            if p.action_dim() != 8 {
                return Err(EvalError::Checkpoint {
                    path: checkpoint.join(side),
                    message: format!(
                        "policy outputs {} actions, the environment takes 8",
                        p.action_dim()
                    ),
                });
            }
        }
        Ok(Self {
            policies,
            action: [0.0; 8],
            takes_turns: false,
        })
    }

    /// The planner with the pick-place cell's turn-taking rule (`sac-turns`).
    pub fn taking_turns(self) -> Self {
        Self {
            takes_turns: true,
            ..self
        }
    }

    /// Observation size the policies take.
    pub fn obs_dim(&self) -> usize {
        self.policies[0].obs_dim()
    }
}

impl Planner for SacPlanner {
    fn name(&self) -> &str {
        if self.takes_turns { "sac-turns" } else { "sac" }
    }

    fn takes_turns(&self) -> bool {
        self.takes_turns
    }

    fn plan(&mut self, _env: &DualArmEnv, _task: &Task) -> bool {
        true
    }

    fn command(&mut self, env: &DualArmEnv) -> Command {
        let mut actions = [[0.0f32; 8]; 2];
        for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
            // A reached arm is held by the environment: no inference for it.
            if !env.reached(side) {
                self.policies[i].mean_action_into(env.observation(side), 1, &mut self.action);
                actions[i] = self.action;
            }
        }
        Command::Actions(actions)
    }
}
