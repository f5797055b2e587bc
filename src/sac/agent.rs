//! One arm's SAC-v1 agent: networks, optimisers, α, counters, replay, acting and the update.

use burn::optim::GradientsParams;
use burn::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::config::{AlphaMode, ConfigError, SacConfig};
use super::fused_adam::MlpAdam;
use super::inference::PolicyInference;
use super::losses::{BatchTensors, LossNetworks, SacLosses, alpha_loss_and_grad, sac_v1_losses};
use super::networks::{LayerWeights, Mlp, PolicyNetwork, SoftQNetwork, ValueNetwork};
use super::noise::fill_standard_normal;
use super::replay::{ReplayBatch, ReplayError, ReplaySet};
use super::scalar_adam::ScalarAdam;

/// What one gradient step measured (losses before the step).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UpdateStats {
    /// J_V, eq. (1).
    pub v_loss: f32,
    /// J_Q of Q1, eq. (3).
    pub q1_loss: f32,
    /// J_Q of Q2.
    pub q2_loss: f32,
    /// J_π, eq. (6).
    pub policy_loss: f32,
    /// J(α) (0 when α is fixed).
    pub alpha_loss: f32,
    /// α used in this step's losses.
    pub alpha: f32,
    /// Batch mean of min(Q1, Q2)(s, ã).
    pub mean_q: f32,
    /// Batch estimate of the policy entropy, −mean log π(ã|s).
    pub entropy: f32,
    /// Replay buffer the batch came from.
    pub buffer_index: usize,
    /// Gradient steps done, this one included.
    pub updates: u64,
}

/// A failed gradient step; the agent is left as it was before the step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AgentError {
    /// No transition to sample.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// A loss came out NaN or infinite; nothing was stepped.
    #[error("SAC update {update}: {quantity} is not finite ({value})")]
    NonFinite {
        /// Which loss.
        quantity: &'static str,
        /// Its value.
        value: f32,
        /// The update number it happened at.
        update: u64,
    },
    /// Invalid configuration.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// Host weights of all five networks, input layer first (Burn layout `[in, out]`).
#[derive(Debug, Clone, PartialEq)]
pub struct AgentWeights {
    /// π.
    pub policy: Vec<LayerWeights>,
    /// Q1.
    pub q1: Vec<LayerWeights>,
    /// Q2.
    pub q2: Vec<LayerWeights>,
    /// V.
    pub v: Vec<LayerWeights>,
    /// V̄.
    pub v_target: Vec<LayerWeights>,
}

/// The trained networks, on the autodiff device.
#[derive(Debug, Clone)]
pub struct TrainedNetworks {
    /// π_φ.
    pub policy: PolicyNetwork,
    /// Q_ϑ1.
    pub q1: SoftQNetwork,
    /// Q_ϑ2.
    pub q2: SoftQNetwork,
    /// V_ψ.
    pub v: ValueNetwork,
}

/// One Adam per trained network.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimizers {
    /// Adam of π.
    pub policy: MlpAdam,
    /// Adam of Q1.
    pub q1: MlpAdam,
    /// Adam of Q2.
    pub q2: MlpAdam,
    /// Adam of V.
    pub v: MlpAdam,
}

impl Optimizers {
    pub(crate) fn new(config: &SacConfig) -> Self {
        let adam = || MlpAdam::new(config.adam_epsilon);
        Self {
            policy: adam(),
            q1: adam(),
            q2: adam(),
            v: adam(),
        }
    }
}

/// `Agent::nets` is `None` only inside `step_networks` and checkpoint loading, which put the
/// networks back before returning.
const NETWORKS_PRESENT: &str = "the trained networks are present outside an update";

/// The scalars of one update's losses, read back from the device at once.
struct LossScalars {
    v_loss: f32,
    q1_loss: f32,
    q2_loss: f32,
    policy_loss: f32,
    mean_log_prob: f32,
    mean_q: f32,
}

impl LossScalars {
    /// One read-back of every reported scalar.
    fn read(losses: &SacLosses) -> Self {
        let scalars = Tensor::cat(
            vec![
                losses.v_loss.clone().detach().inner(),
                losses.q1_loss.clone().detach().inner(),
                losses.q2_loss.clone().detach().inner(),
                losses.policy_loss.clone().detach().inner(),
                losses.log_prob.clone().inner().mean(),
                losses.min_q_new.clone().inner().mean(),
            ],
            0,
        )
        .into_data()
        .try_to_vec::<f32>()
        .expect("losses are f32");
        let [v_loss, q1_loss, q2_loss, policy_loss, mean_log_prob, mean_q] = scalars[..] else {
            unreachable!("six scalars were concatenated")
        };
        Self {
            v_loss,
            q1_loss,
            q2_loss,
            policy_loss,
            mean_log_prob,
            mean_q,
        }
    }

    /// [`AgentError::NonFinite`] naming the first loss that is NaN or infinite.
    fn check_finite(&self, update: u64) -> Result<(), AgentError> {
        for (quantity, value) in [
            ("v_loss", self.v_loss),
            ("q1_loss", self.q1_loss),
            ("q2_loss", self.q2_loss),
            ("policy_loss", self.policy_loss),
        ] {
            if !value.is_finite() {
                return Err(AgentError::NonFinite {
                    quantity,
                    value,
                    update,
                });
            }
        }
        Ok(())
    }
}

/// One arm's SAC-v1 learner.
pub struct Agent {
    pub(crate) config: SacConfig,
    pub(crate) device: Device,
    /// `None` only while `update` has moved the networks into the optimisers.
    pub(crate) nets: Option<TrainedNetworks>,
    pub(crate) v_target: ValueNetwork,
    pub(crate) acting: PolicyInference,
    pub(crate) optimizers: Optimizers,
    pub(crate) log_alpha: f32,
    pub(crate) alpha_adam: ScalarAdam,
    pub(crate) updates: u64,
    pub(crate) replay: ReplaySet,
    batch: ReplayBatch,
    eps: Vec<f32>,
}

impl Agent {
    /// Fresh agent: weights from `seed` (PyTorch's default init, drawn on the host), V̄ = V,
    /// empty replay.
    pub fn new(config: SacConfig, seed: u64) -> Result<Self, ConfigError> {
        config.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let plain = config.backend.device();
        let init = |mlp: crate::sac::networks::MlpConfig, rng: &mut ChaCha8Rng| {
            mlp.init(&plain, rng).to_weights()
        };
        let policy = init(PolicyNetwork::mlp_config(&config), &mut rng);
        let q1 = init(SoftQNetwork::mlp_config(&config), &mut rng);
        let q2 = init(SoftQNetwork::mlp_config(&config), &mut rng);
        let v = init(ValueNetwork::mlp_config(&config), &mut rng);
        let weights = AgentWeights {
            v_target: v.clone(),
            policy,
            q1,
            q2,
            v,
        };
        Self::from_weights(config, &weights)
    }

    /// Agent with the given weights (e.g. a reference fixture), fresh optimisers, α = `alpha.initial`.
    pub fn from_weights(config: SacConfig, weights: &AgentWeights) -> Result<Self, ConfigError> {
        config.validate()?;
        let plain = config.backend.device();
        let device = plain.clone().autodiff();
        let slope = config.leaky_relu_slope;
        let nets = TrainedNetworks {
            policy: PolicyNetwork::new(Mlp::from_weights(&weights.policy, slope, &device), &config),
            q1: SoftQNetwork {
                mlp: Mlp::from_weights(&weights.q1, slope, &device),
            },
            q2: SoftQNetwork {
                mlp: Mlp::from_weights(&weights.q2, slope, &device),
            },
            v: ValueNetwork {
                mlp: Mlp::from_weights(&weights.v, slope, &device),
            },
        };
        let v_target = ValueNetwork {
            mlp: Mlp::from_weights(&weights.v_target, slope, &plain),
        };
        let acting = PolicyInference::new(&nets.policy, plain);
        Ok(Self {
            optimizers: Optimizers::new(&config),
            log_alpha: config.alpha.initial.ln(),
            alpha_adam: ScalarAdam::new(config.adam_epsilon as f64),
            updates: 0,
            replay: ReplaySet::new(
                config.obs_dim,
                config.action_dim,
                config.n_buffers,
                config.capacity_per_buffer(),
            ),
            batch: ReplayBatch::default(),
            eps: Vec::new(),
            acting,
            v_target,
            nets: Some(nets),
            device,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SacConfig {
        &self.config
    }

    /// The trained networks (autodiff device).
    pub fn networks(&self) -> &TrainedNetworks {
        self.nets.as_ref().expect(NETWORKS_PRESENT)
    }

    /// V̄ (plain device).
    pub fn target_value(&self) -> &ValueNetwork {
        &self.v_target
    }

    /// The four optimisers.
    pub fn optimizers(&self) -> &Optimizers {
        &self.optimizers
    }

    /// Host copy of all weights.
    pub fn weights(&self) -> AgentWeights {
        let n = self.networks();
        AgentWeights {
            policy: n.policy.mlp.to_weights(),
            q1: n.q1.mlp.to_weights(),
            q2: n.q2.mlp.to_weights(),
            v: n.v.mlp.to_weights(),
            v_target: self.v_target.mlp.to_weights(),
        }
    }

    /// Current entropy temperature α.
    pub fn alpha(&self) -> f32 {
        self.log_alpha.exp()
    }

    /// Gradient steps done.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// This agent's replay buffers.
    pub fn replay(&self) -> &ReplaySet {
        &self.replay
    }

    /// Mutable replay, for pushing transitions.
    pub fn replay_mut(&mut self) -> &mut ReplaySet {
        &mut self.replay
    }

    /// The policy on the plain device (no autodiff), for acting and export.
    pub fn policy_inference(&self) -> &PolicyInference {
        &self.acting
    }

    /// Action for one observation: tanh(mean) when `deterministic`, else tanh(mean + σ·ε) with ε
    /// from `rng`. Batch 1, no autodiff.
    pub fn act(&self, obs: &[f32], deterministic: bool, rng: &mut impl Rng) -> Vec<f32> {
        let mut action = vec![0.0; self.config.action_dim];
        self.acting
            .act_into(obs, 1, deterministic, rng, &mut action);
        action
    }

    /// Actions for `obs.len() / obs_dim` observations (row-major) into `actions`.
    pub fn act_batch_into(
        &self,
        obs: &[f32],
        deterministic: bool,
        rng: &mut impl Rng,
        actions: &mut [f32],
    ) {
        let n = obs.len() / self.config.obs_dim;
        self.acting.act_into(obs, n, deterministic, rng, actions);
    }

    /// One gradient step on a batch drawn (with `rng`) from the next replay buffer in turn, with
    /// noise ε from `rng`.
    pub fn update(&mut self, rng: &mut impl Rng) -> Result<UpdateStats, AgentError> {
        let mut batch = std::mem::take(&mut self.batch);
        let mut eps = std::mem::take(&mut self.eps);
        let result = self
            .replay
            .sample_into(rng, self.config.batch_size, &mut batch)
            .map_err(AgentError::from)
            .and_then(|buffer_index| {
                eps.resize(batch.len * self.config.action_dim, 0.0);
                fill_standard_normal(rng, &mut eps);
                self.update_on(&batch, &eps, buffer_index)
            });
        self.batch = batch;
        self.eps = eps;
        result
    }

    /// One gradient step on a given batch and noise `eps` (`[batch.len, action_dim]`), in the
    /// paper's order: losses V, Q1/Q2, π (all at the current parameters), the four Adam steps,
    /// α, then V̄ ← τV + (1 − τ)V̄.
    pub fn update_on(
        &mut self,
        batch: &ReplayBatch,
        eps: &[f32],
        buffer_index: usize,
    ) -> Result<UpdateStats, AgentError> {
        let alpha = self.alpha();
        let update = self.updates + 1;
        // Compute J_V (eq. 1), J_Q (eq. 3) and J_π (eq. 6) at the current parameters.
        let losses = self.losses(batch, eps, alpha);
        let scalars = LossScalars::read(&losses);
        // Checked before anything is stepped: a failed update leaves the agent as it was.
        scalars.check_finite(update)?;
        // Optimise V, Q1, Q2 and π (one Adam step each).
        self.step_networks(losses);
        // Optimise α toward the target entropy.
        let alpha_loss = self.step_alpha(scalars.mean_log_prob);
        // Polyak: V̄ ← τV + (1 − τ)V̄.
        self.update_target_value();
        self.updates = update;
        Ok(UpdateStats {
            v_loss: scalars.v_loss,
            q1_loss: scalars.q1_loss,
            q2_loss: scalars.q2_loss,
            policy_loss: scalars.policy_loss,
            alpha_loss,
            alpha,
            mean_q: scalars.mean_q,
            entropy: -scalars.mean_log_prob,
            buffer_index,
            updates: update,
        })
    }

    /// The SAC-v1 losses of one batch with noise `eps`, on the autodiff device.
    fn losses(&self, batch: &ReplayBatch, eps: &[f32], alpha: f32) -> SacLosses {
        let cfg = &self.config;
        let plain = cfg.backend.device();
        let tensors = BatchTensors::from_batch(batch, cfg.obs_dim, cfg.action_dim, &plain);
        let eps = Tensor::<2>::from_data(
            TensorData::new(eps.to_vec(), [batch.len, cfg.action_dim]),
            &plain,
        );
        let nets = self.networks();
        sac_v1_losses(
            LossNetworks {
                policy: &nets.policy,
                q1: &nets.q1,
                q2: &nets.q2,
                v: &nets.v,
                v_target: &self.v_target,
            },
            &tensors,
            eps,
            alpha,
            cfg.gamma,
        )
    }

    /// One Adam step of each trained network on the gradients of `losses`' total; the acting
    /// policy follows.
    fn step_networks(&mut self, losses: SacLosses) {
        let mut grads = losses.total().backward();
        // Release the graph's outputs so that the parameters are unshared for the in-place step.
        drop(losses);
        let TrainedNetworks { policy, q1, q2, v } = self.take_networks();
        let mut grads_policy = GradientsParams::from_module(&mut grads, &policy);
        let mut grads_q1 = GradientsParams::from_module(&mut grads, &q1);
        let mut grads_q2 = GradientsParams::from_module(&mut grads, &q2);
        let mut grads_v = GradientsParams::from_module(&mut grads, &v);
        drop(grads);
        let cfg = &self.config;
        let opt = &mut self.optimizers;
        let policy_mlp = opt
            .policy
            .step(cfg.lr_policy, policy.mlp, &mut grads_policy);
        let nets = TrainedNetworks {
            policy: PolicyNetwork {
                mlp: policy_mlp,
                ..policy
            },
            q1: SoftQNetwork {
                mlp: opt.q1.step(cfg.lr_q, q1.mlp, &mut grads_q1),
            },
            q2: SoftQNetwork {
                mlp: opt.q2.step(cfg.lr_q, q2.mlp, &mut grads_q2),
            },
            v: ValueNetwork {
                mlp: opt.v.step(cfg.lr_v, v.mlp, &mut grads_v),
            },
        };
        self.acting = PolicyInference::new(&nets.policy, cfg.backend.device());
        self.nets = Some(nets);
    }

    /// `alpha.mode = "tuned"`: one Adam step of log α on J(α) at the batch's mean log π;
    /// returns J(α) (0 when α is fixed).
    fn step_alpha(&mut self, mean_log_prob: f32) -> f32 {
        let cfg = &self.config.alpha;
        match cfg.mode {
            AlphaMode::Fixed => 0.0,
            AlphaMode::Tuned => {
                let (loss, grad) =
                    alpha_loss_and_grad(self.log_alpha, mean_log_prob, cfg.target_entropy);
                self.log_alpha = self.alpha_adam.step(self.log_alpha, grad, cfg.lr);
                loss
            }
        }
    }

    /// V̄ ← τV + (1 − τ)V̄.
    fn update_target_value(&mut self) {
        let v = &self.networks().v.mlp;
        let v_target = self.v_target.mlp.clone().polyak_toward(v, self.config.tau);
        self.v_target = ValueNetwork { mlp: v_target };
    }

    /// The trained networks, moved out (the Adam steps and checkpoint loads take them by value);
    /// the caller puts them back.
    pub(crate) fn take_networks(&mut self) -> TrainedNetworks {
        self.nets.take().expect(NETWORKS_PRESENT)
    }

    /// Device the trained networks live on (autodiff).
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Both critics as they are now, without autodiff: for probes that query them many times
    /// (a forward of the trained, tracked networks would keep a graph per call).
    pub fn critics(&self) -> CriticSnapshot {
        let nets = self.networks();
        CriticSnapshot {
            q1: nets.q1.valid(),
            q2: nets.q2.valid(),
            device: self.device.clone(),
            action_dim: self.config.action_dim,
        }
    }
}

/// An agent's twin soft Q networks, detached ([`Agent::critics`]).
#[derive(Clone, Debug)]
pub struct CriticSnapshot {
    q1: SoftQNetwork,
    q2: SoftQNetwork,
    device: Device,
    action_dim: usize,
}

impl CriticSnapshot {
    /// min(Q1, Q2) of the observation `obs` with each action of `actions` (`action_dim` values
    /// each, back to back).
    pub fn min_q(&self, obs: &[f32], actions: &[f32]) -> Vec<f32> {
        let n = actions.len() / self.action_dim.max(1);
        let o: Vec<f32> = (0..n).flat_map(|_| obs.iter().copied()).collect();
        let ot = Tensor::<2>::from_data(TensorData::new(o, [n, obs.len()]), &self.device);
        let at = Tensor::<2>::from_data(
            TensorData::new(
                actions[..n * self.action_dim].to_vec(),
                [n, self.action_dim],
            ),
            &self.device,
        );
        self.q1
            .forward(ot.clone(), at.clone())
            .min_pair(self.q2.forward(ot, at))
            .into_data()
            .try_to_vec::<f32>()
            .expect("f32 Q values")
    }
}
