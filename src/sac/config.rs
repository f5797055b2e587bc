//! `SacConfig`: network shapes and SAC-v1 hyperparameters of one agent, strict serde + `validate()`.

use serde::{Deserialize, Serialize};

use super::backend::Backend;

/// Width and depth of one multilayer perceptron (all hidden layers have the same width).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkShape {
    /// Neurons per hidden layer (Table 1: 512).
    pub hidden_width: usize,
    /// Number of hidden layers (Table 1: policy 5, soft Q 3, value 3).
    pub hidden_layers: usize,
}

/// How the entropy temperature α is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum AlphaMode {
    /// α stays at `initial` (the authors' code: 0.2).
    #[default]
    Fixed,
    /// log α is trained by its own Adam toward `target_entropy` (Haarnoja et al. 2018b).
    Tuned,
}

/// Entropy temperature settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlphaConfig {
    /// Fixed or tuned (default: fixed).
    pub mode: AlphaMode,
    /// α, or its starting value when tuned (default: 0.2).
    pub initial: f32,
    /// Target entropy of the tuned α, usually −action_dim (default: −8).
    pub target_entropy: f32,
    /// Adam learning rate of log α (default: 3e-4).
    pub lr: f64,
}

impl Default for AlphaConfig {
    fn default() -> Self {
        Self {
            mode: AlphaMode::Fixed,
            initial: 0.2,
            target_entropy: -8.0,
            lr: 3e-4,
        }
    }
}

/// Everything one SAC-v1 agent needs. Parse user files with serde (`deny_unknown_fields`), then
/// call [`SacConfig::validate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SacConfig {
    /// Observation size (default: 55, the paper's Table 3; a config file that does not write it
    /// gets the size of the observation groups its `env.observation` switches on).
    pub obs_dim: usize,
    /// Action size (default: 8: Δp 3, Δq 4, Δφ 1).
    pub action_dim: usize,
    /// Policy network shape (default: 2 × 256; Table 1: 5 × 512).
    pub policy: NetworkShape,
    /// Shape of each soft Q network (default: 2 × 256; Table 1: 3 × 512).
    pub q: NetworkShape,
    /// Shape of the value network and its target (default: 2 × 256; Table 1: 3 × 512).
    pub v: NetworkShape,
    /// Leaky-ReLU negative slope of every hidden layer (default: 0.2, TensorFlow's
    /// `tf.nn.leaky_relu` default, which the authors' TF1 code uses; PyTorch/Burn default 0.01).
    pub leaky_relu_slope: f64,
    /// Lower clamp of the policy's log-std (default: −20, as the original SAC code).
    pub log_std_min: f32,
    /// Upper clamp of the policy's log-std (default: 2).
    pub log_std_max: f32,
    /// Discount γ (default: 0.99).
    pub gamma: f32,
    /// Polyak coefficient τ of the target value network, applied every gradient step (default: 0.01).
    pub tau: f32,
    /// Adam learning rate of the policy (default: 3e-4).
    pub lr_policy: f64,
    /// Adam learning rate of each soft Q network (default: 3e-4).
    pub lr_q: f64,
    /// Adam learning rate of the value network (default: 3e-4).
    pub lr_v: f64,
    /// Adam ε of every optimiser (default: 1e-8, as PyTorch and the SAC paper; Burn's own default is 1e-5).
    pub adam_epsilon: f32,
    /// Minibatch size of a gradient step (default: 256).
    pub batch_size: usize,
    /// Entropy temperature.
    pub alpha: AlphaConfig,
    /// Replay capacity of one agent summed over its buffers (default: 10^6, Table 1).
    pub replay_capacity: usize,
    /// Replay buffers per agent, one per parallel environment (default: 4).
    pub n_buffers: usize,
    /// Burn CPU backend (default: flex; see the README's learner section for the measurements).
    pub backend: Backend,
}

impl Default for SacConfig {
    /// Sized for a 2-core CPU: the paper's SAC-v1 with 2 × 256 networks (about 8× fewer FLOPs per
    /// update than Table 1's).
    fn default() -> Self {
        let small = NetworkShape {
            hidden_width: 256,
            hidden_layers: 2,
        };
        Self {
            obs_dim: 55,
            action_dim: 8,
            policy: small,
            q: small,
            v: small,
            leaky_relu_slope: 0.2,
            log_std_min: -20.0,
            log_std_max: 2.0,
            gamma: 0.99,
            tau: 0.01,
            lr_policy: 3e-4,
            lr_q: 3e-4,
            lr_v: 3e-4,
            adam_epsilon: 1e-8,
            batch_size: 256,
            alpha: AlphaConfig::default(),
            replay_capacity: 1_000_000,
            n_buffers: 4,
            backend: Backend::default(),
        }
    }
}

/// A configuration value that cannot work, named by its key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A key has an unusable value.
    #[error("invalid SAC config: `{key}` = {value}: {reason}")]
    Invalid {
        /// Dotted key, e.g. `policy.hidden_width`.
        key: &'static str,
        /// The value found.
        value: String,
        /// What it must be.
        reason: &'static str,
    },
    /// The TOML text does not parse into a `SacConfig` (unknown key, wrong type, ...).
    #[error("cannot parse SAC config {origin}: {message}")]
    Parse {
        /// Where the text came from (a file name).
        origin: String,
        /// The parser's message, which names the key and line.
        message: String,
    },
}

impl SacConfig {
    /// Table 1 of the paper exactly: policy 55 → 5 × 512 → 8, soft Q 63 → 3 × 512 → 1, value
    /// 55 → 3 × 512 → 1, Adam 3e-4, γ 0.99, τ 0.01, replay 10^6, batch 256 (Table 1 names no batch
    /// size; 256 is the SAC paper's), α fixed at 0.2 (the authors' code).
    pub fn paper() -> Self {
        let wide = |hidden_layers| NetworkShape {
            hidden_width: 512,
            hidden_layers,
        };
        Self {
            policy: wide(5),
            q: wide(3),
            v: wide(3),
            ..Self::default()
        }
    }

    /// Parses TOML text (`origin` names the file in errors) and validates it.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every value; the error names the first bad key and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        fn bad(key: &'static str, value: impl ToString, reason: &'static str) -> ConfigError {
            ConfigError::Invalid {
                key,
                value: value.to_string(),
                reason,
            }
        }
        let positive = |key, v: usize| {
            if v == 0 {
                Err(bad(key, v, "must be at least 1"))
            } else {
                Ok(())
            }
        };
        let positive_f64 = |key, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(key, v, "must be a finite number > 0"))
            }
        };
        positive("obs_dim", self.obs_dim)?;
        positive("action_dim", self.action_dim)?;
        positive("policy.hidden_width", self.policy.hidden_width)?;
        positive("policy.hidden_layers", self.policy.hidden_layers)?;
        positive("q.hidden_width", self.q.hidden_width)?;
        positive("q.hidden_layers", self.q.hidden_layers)?;
        positive("v.hidden_width", self.v.hidden_width)?;
        positive("v.hidden_layers", self.v.hidden_layers)?;
        positive("batch_size", self.batch_size)?;
        positive("n_buffers", self.n_buffers)?;
        if self.replay_capacity < self.n_buffers {
            return Err(bad(
                "replay_capacity",
                self.replay_capacity,
                "must be at least n_buffers (one slot per buffer)",
            ));
        }
        if !(self.leaky_relu_slope.is_finite() && self.leaky_relu_slope >= 0.0) {
            return Err(bad(
                "leaky_relu_slope",
                self.leaky_relu_slope,
                "must be finite and >= 0",
            ));
        }
        if !self.log_std_min.is_finite() {
            return Err(bad("log_std_min", self.log_std_min, "must be finite"));
        }
        if !(self.log_std_max.is_finite() && self.log_std_max > self.log_std_min) {
            return Err(bad(
                "log_std_max",
                self.log_std_max,
                "must be finite and > log_std_min",
            ));
        }
        if !(0.0..1.0).contains(&self.gamma) {
            return Err(bad("gamma", self.gamma, "must be in [0, 1)"));
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return Err(bad("tau", self.tau, "must be in (0, 1]"));
        }
        // A zero learning rate freezes that network (an ablation), so only negatives are refused.
        for (key, lr) in [
            ("lr_policy", self.lr_policy),
            ("lr_q", self.lr_q),
            ("lr_v", self.lr_v),
        ] {
            if !(lr.is_finite() && lr >= 0.0) {
                return Err(bad(key, lr, "must be a finite number >= 0"));
            }
        }
        positive_f64("adam_epsilon", self.adam_epsilon as f64)?;
        positive_f64("alpha.initial", self.alpha.initial as f64)?;
        positive_f64("alpha.lr", self.alpha.lr)?;
        if !self.alpha.target_entropy.is_finite() {
            return Err(bad(
                "alpha.target_entropy",
                self.alpha.target_entropy,
                "must be finite",
            ));
        }
        Ok(())
    }

    /// Replay capacity of each of the `n_buffers` buffers (the total split evenly, rounded down).
    pub fn capacity_per_buffer(&self) -> usize {
        self.replay_capacity / self.n_buffers
    }
}
