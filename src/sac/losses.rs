//! SAC-v1 losses of one gradient step, eqs. (1), (3)–(4), (6) and (8) of the paper, and the α loss.

use burn::prelude::*;

use super::networks::{PolicyNetwork, SoftQNetwork, ValueNetwork};
use super::replay::ReplayBatch;
use super::squashed_gaussian::sample_with_log_prob;

/// A minibatch as tensors on the plain (non-autodiff) device: constants of the graph.
#[derive(Debug, Clone)]
pub struct BatchTensors {
    /// `[batch, obs_dim]`.
    pub obs: Tensor<2>,
    /// `[batch, action_dim]`, the stored actions.
    pub actions: Tensor<2>,
    /// `[batch, 1]`.
    pub rewards: Tensor<2>,
    /// `[batch, obs_dim]`.
    pub next_obs: Tensor<2>,
    /// `[batch, 1]`: 1 where terminated. Truncated transitions are 0 here and bootstrap.
    pub terminated: Tensor<2>,
}

impl BatchTensors {
    /// Uploads `batch` to `device`.
    pub fn from_batch(
        batch: &ReplayBatch,
        obs_dim: usize,
        action_dim: usize,
        device: &Device,
    ) -> Self {
        let n = batch.len;
        let upload = |v: &Vec<f32>, cols: usize| {
            Tensor::<2>::from_data(TensorData::new(v.clone(), [n, cols]), device)
        };
        Self {
            obs: upload(&batch.obs, obs_dim),
            actions: upload(&batch.actions, action_dim),
            rewards: upload(&batch.rewards, 1),
            next_obs: upload(&batch.next_obs, obs_dim),
            terminated: upload(&batch.terminated, 1),
        }
    }
}

/// The networks one gradient step reads. `policy`, `q1`, `q2`, `v` are the trained modules (on
/// the autodiff device); `v_target` is V̄, a plain module.
#[derive(Debug, Clone, Copy)]
pub struct LossNetworks<'a> {
    /// π_φ.
    pub policy: &'a PolicyNetwork,
    /// Q_ϑ1.
    pub q1: &'a SoftQNetwork,
    /// Q_ϑ2.
    pub q2: &'a SoftQNetwork,
    /// V_ψ.
    pub v: &'a ValueNetwork,
    /// V_ψ̄.
    pub v_target: &'a ValueNetwork,
}

/// The four losses (tracked, `[1]`) and the detached quantities the statistics report.
#[derive(Debug, Clone)]
pub struct SacLosses {
    /// J_V, eq. (1).
    pub v_loss: Tensor<1>,
    /// J_Q of Q1, eq. (3).
    pub q1_loss: Tensor<1>,
    /// J_Q of Q2, eq. (3).
    pub q2_loss: Tensor<1>,
    /// J_π, eq. (6).
    pub policy_loss: Tensor<1>,
    /// log π(ã|s) of the fresh actions, `[batch, 1]`, detached.
    pub log_prob: Tensor<2>,
    /// min(Q1, Q2)(s, ã), `[batch, 1]`, detached.
    pub min_q_new: Tensor<2>,
}

impl SacLosses {
    /// J_V + J_Q1 + J_Q2 + J_π. Each term depends on its own network's parameters only (targets
    /// are detached and J_π sees Q through `valid()` copies), so one backward pass of the sum
    /// gives every network exactly the gradient of its own loss.
    pub fn total(&self) -> Tensor<1> {
        self.v_loss.clone() + self.q1_loss.clone() + self.q2_loss.clone() + self.policy_loss.clone()
    }
}

fn half_mse(pred: Tensor<2>, target: Tensor<2>) -> Tensor<1> {
    (pred - target).powi_scalar(2).mean().mul_scalar(0.5)
}

/// The SAC-v1 losses on one batch with noise `eps` (`[batch, action_dim]`, N(0, 1)).
///
/// All gradients are taken at the same parameters, as in the original SAC code's grouped train
/// ops (the Q networks are not stepped before J_π is formed).
pub fn sac_v1_losses(
    nets: LossNetworks<'_>,
    batch: &BatchTensors,
    eps: Tensor<2>,
    alpha: f32,
    gamma: f32,
) -> SacLosses {
    let alpha = alpha as f64;
    // eq. (8): ã = f_φ(ε; s), sampled once; the V target uses a detached copy.
    let (mean, log_std) = nets.policy.forward(batch.obs.clone());
    let (action_new, log_prob) = sample_with_log_prob(mean, log_std, eps);
    // Q through inference copies: J_π's gradient reaches ã (and so φ) but makes no Q weight grads.
    let (q1_frozen, q2_frozen) = (nets.q1.valid(), nets.q2.valid());
    let min_q_new = q1_frozen
        .forward(batch.obs.clone(), action_new.clone())
        .min_pair(q2_frozen.forward(batch.obs.clone(), action_new));

    // eq. (1): V(s) against min Q(s, ã) − α log π(ã|s).
    let v_target = (min_q_new.clone() - log_prob.clone().mul_scalar(alpha)).detach();
    let v_loss = half_mse(nets.v.forward(batch.obs.clone()), v_target);

    // eqs. (3)–(4): Q(s, a) against r + γ (1 − terminated) V̄(s'); truncated rows bootstrap.
    let not_terminated = batch.terminated.clone().neg().add_scalar(1.0);
    let q_target = batch.rewards.clone()
        + not_terminated.mul_scalar(gamma as f64) * nets.v_target.forward(batch.next_obs.clone());
    let q1_loss = half_mse(
        nets.q1.forward(batch.obs.clone(), batch.actions.clone()),
        q_target.clone(),
    );
    let q2_loss = half_mse(
        nets.q2.forward(batch.obs.clone(), batch.actions.clone()),
        q_target,
    );

    // eq. (6): J_π = E[α log π(ã|s) − min Q(s, ã)] by reparameterisation.
    let policy_loss = (log_prob.clone().mul_scalar(alpha) - min_q_new.clone()).mean();

    SacLosses {
        v_loss,
        q1_loss,
        q2_loss,
        policy_loss,
        log_prob: log_prob.detach(),
        min_q_new: min_q_new.detach(),
    }
}

/// Temperature loss J(α) = −log α · (mean log π + target_entropy), with log π detached, and its
/// derivative with respect to log α. Returns `(loss, d loss / d log α)`.
pub fn alpha_loss_and_grad(log_alpha: f32, mean_log_prob: f32, target_entropy: f32) -> (f32, f32) {
    let grad = -(mean_log_prob + target_entropy);
    (log_alpha * grad, grad)
}
