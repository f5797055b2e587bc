//! `TrainConfig`: a whole config file — `[robot]`, `[env]`, `[sac]`, `[train]` — parsed strictly,
//! validated, with paths resolved relative to the file.

use std::path::Path;

use dual_arm_env::RobotConfig;
use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::config_file::{self, ConfigFileError};
use dual_arm_env::observation::ObservationSpec;
use serde::{Deserialize, Serialize};

use crate::sac::SacConfig;

/// The `[train]` table: the loop's schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainSection {
    /// Run seed; every RNG (environments, exploration, weights, sampling) derives from it (default: 0).
    pub seed: u64,
    /// Vector steps to train for; one vector step is one 8 ms cycle of every environment
    /// (default: 200 000).
    pub total_steps: u64,
    /// Vector steps of uniformly random actions before the policies act (default: 2 000).
    pub warmup_steps: u64,
    /// A round of gradient steps every this many vector steps (default: 8).
    pub update_every: u64,
    /// Gradient steps per agent in each round (default: 1).
    pub updates_per_round: u64,
    /// Vector steps between checkpoints (default: 20 000).
    pub checkpoint_every: u64,
    /// Vector steps between metric rows and progress updates (default: 1 000).
    pub log_every: u64,
    /// Completed rounds averaged in the "recent" success and event rates (default: 100).
    pub recent_rounds: usize,
    /// Hindsight relabelling (HER, "future" goals): each transition is stored this many more
    /// times, the target replaced by a pose the arm reached later in the same round (default:
    /// 0, off).
    pub hindsight_relabels: usize,
    /// At every checkpoint the run writes `average/`, the deployable policy: the mean weights of
    /// its policy snapshots of the last this share of the steps done, the checkpoint's included
    /// (0.3 at `default.toml`'s 600 000 steps: the 10 snapshots from 420 000 on; at 104 000 the 3
    /// from 80 000 on). `evaluate` and `export` take it for the run; 0: none (default: 0.3).
    pub average_window_share: f64,
    /// Tasks per scenario of the evaluation at every checkpoint (`evaluations.csv`, TensorBoard
    /// `eval/…`, `best/`); 0: none (default: 100).
    pub eval_tasks: usize,
    /// Seed of that evaluation's task lists: not the README's 0 nor the 1–3 of
    /// docs/experiments.md, since the best checkpoint is chosen on them (default: 100).
    pub eval_seed: u64,
}

impl Default for TrainSection {
    fn default() -> Self {
        Self {
            seed: 0,
            total_steps: 200_000,
            warmup_steps: 2_000,
            update_every: 8,
            updates_per_round: 1,
            checkpoint_every: 20_000,
            log_every: 1_000,
            recent_rounds: 100,
            hindsight_relabels: 0,
            average_window_share: 0.3,
            eval_tasks: 100,
            eval_seed: 100,
        }
    }
}

/// A config file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// The robot (role map path, relative to the config file as written).
    pub robot: RobotConfig,
    /// The environment.
    #[serde(default)]
    pub env: EnvConfig,
    /// Both agents' learner settings.
    #[serde(default)]
    pub sac: SacConfig,
    /// The training loop.
    #[serde(default)]
    pub train: TrainSection,
}

/// A config file that cannot be used: the environment's loader's error, which names the file.
pub type TrainConfigError = ConfigFileError;

impl TrainConfig {
    /// Reads, parses and validates a config file; `robot.role_map` comes back resolved
    /// against the file's folder.
    pub fn load(path: &Path) -> Result<Self, TrainConfigError> {
        Self::from_toml_str(&config_file::read(path)?, path)
    }

    /// As [`Self::load`], from text that came from `path` (`extends` resolved against `path`'s
    /// folder). Where `sac.obs_dim` is not written, it is the dimension of the observation groups
    /// `env.observation` switches on.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, TrainConfigError> {
        let (mut config, table): (Self, _) = config_file::deserialize(text, path)?;
        let obs_dim_given = table
            .get("sac")
            .and_then(|sac| sac.get("obs_dim"))
            .is_some();
        if !obs_dim_given {
            config.sac.obs_dim = ObservationSpec::new(config.env.observation).dim();
        }
        // The same resolution and checks as the environment's own loader (Python package).
        config.robot = config_file::check_robot_and_env(config.robot, &config.env, path)?.0;
        config
            .validate()
            .map_err(|message| ConfigFileError::invalid(path, message))?;
        Ok(config)
    }

    /// Range and consistency checks; the message names the key and value.
    pub fn validate(&self) -> Result<(), String> {
        self.env.validate().map_err(|e| e.to_string())?;
        self.sac.validate().map_err(|e| e.to_string())?;
        let obs_dim = ObservationSpec::new(self.env.observation).dim();
        if self.sac.obs_dim != obs_dim {
            return Err(format!(
                "sac.obs_dim = {}: the observation groups switched on in env.observation give {obs_dim} values",
                self.sac.obs_dim
            ));
        }
        if self.sac.n_buffers != self.env.num_envs {
            return Err(format!(
                "sac.n_buffers = {}: must equal env.num_envs = {} (one replay buffer per environment)",
                self.sac.n_buffers, self.env.num_envs
            ));
        }
        let scenario = self.env.scenario;
        if matches!(scenario, Scenario::MovingTarget | Scenario::PickPlace) {
            // Evaluation scenarios: their rounds are not the paper's training distribution
            // (they train through `env.moving_target.share` and `env.pick_place.share` instead).
            return Err(format!(
                "env.scenario = \"{0}\": an evaluation scenario (evaluate --scenario {0}); training on it is not supported",
                scenario.name()
            ));
        }
        if self.sac.action_dim != 8 {
            return Err(format!(
                "sac.action_dim = {}: the environment's action has 8 values (Δp 3, Δq 4, Δφ 1)",
                self.sac.action_dim
            ));
        }
        let t = &self.train;
        for (key, v) in [
            ("update_every", t.update_every),
            ("checkpoint_every", t.checkpoint_every),
            ("log_every", t.log_every),
        ] {
            if v == 0 {
                return Err(format!("train.{key} = 0: must be at least 1"));
            }
        }
        if !(0.0..=1.0).contains(&t.average_window_share) {
            return Err(format!(
                "train.average_window_share = {}: must be a share from 0 (no average) to 1 (the whole run)",
                t.average_window_share
            ));
        }
        if t.recent_rounds == 0 {
            return Err("train.recent_rounds = 0: must be at least 1".to_string());
        }
        Ok(())
    }

    /// The config as TOML (the resolved config saved next to the weights).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# config not serialisable: {e}\n"))
    }
}
