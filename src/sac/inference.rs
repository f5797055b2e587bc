//! Policy-only inference without autodiff: acting in the environment loop and export.

use burn::prelude::*;
use rand::Rng;

use super::networks::PolicyNetwork;
use super::noise::fill_standard_normal;

/// The policy as an inference snapshot on a plain device.
#[derive(Debug, Clone)]
pub struct PolicyInference {
    policy: PolicyNetwork,
    device: Device,
    obs_dim: usize,
}

impl PolicyInference {
    /// Snapshot of `policy` (any device) on the plain `device`.
    pub fn new(policy: &PolicyNetwork, device: Device) -> Self {
        let policy = policy.valid();
        let obs_dim = policy
            .mlp
            .hidden
            .first()
            .unwrap_or(&policy.mlp.output)
            .weight
            .dims()[0];
        Self {
            policy,
            device,
            obs_dim,
        }
    }

    /// The snapshot module (plain device).
    pub fn policy(&self) -> &PolicyNetwork {
        &self.policy
    }

    /// Observation size.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action size.
    pub fn action_dim(&self) -> usize {
        self.policy.action_dim
    }

    /// Network output for `n` observations: `[n, 2·action_dim]` row-major, each row the means
    /// then the clamped log-stds.
    ///
    /// # Panics
    /// If `obs.len() != n · obs_dim` (a programming error of the caller).
    pub fn mean_and_log_std(&self, obs: &[f32], n: usize) -> Vec<f32> {
        assert_eq!(obs.len(), n * self.obs_dim, "observation batch length");
        let x = Tensor::<2>::from_data(
            TensorData::new(obs.to_vec(), [n, self.obs_dim]),
            &self.device,
        );
        let (mean, log_std) = self.policy.forward(x);
        Tensor::cat(vec![mean, log_std], 1)
            .into_data()
            .try_to_vec::<f32>()
            .expect("policy outputs are f32")
    }

    /// Deterministic actions tanh(mean) for `n` observations into `actions` (`[n, action_dim]`):
    /// what the deployed planner outputs.
    pub fn mean_action_into(&self, obs: &[f32], n: usize, actions: &mut [f32]) {
        let a = self.action_dim();
        assert_eq!(actions.len(), n * a, "action batch length");
        let out = self.mean_and_log_std(obs, n);
        for (row, act) in out.chunks_exact(2 * a).zip(actions.chunks_exact_mut(a)) {
            for (y, m) in act.iter_mut().zip(&row[..a]) {
                *y = m.tanh();
            }
        }
    }

    /// Actions for `n` observations: tanh(mean) if `deterministic`, else tanh(mean + σ·ε) with
    /// ε ~ N(0, 1) from `rng` (the squashing and noise are done on the host: 8 values per row).
    pub fn act_into(
        &self,
        obs: &[f32],
        n: usize,
        deterministic: bool,
        rng: &mut impl Rng,
        actions: &mut [f32],
    ) {
        let a = self.action_dim();
        assert_eq!(actions.len(), n * a, "action batch length");
        let out = self.mean_and_log_std(obs, n);
        if deterministic {
            for (row, act) in out.chunks_exact(2 * a).zip(actions.chunks_exact_mut(a)) {
                for (y, m) in act.iter_mut().zip(&row[..a]) {
                    *y = m.tanh();
                }
            }
            return;
        }
        fill_standard_normal(rng, actions);
        for (row, act) in out.chunks_exact(2 * a).zip(actions.chunks_exact_mut(a)) {
            let (mean, log_std) = row.split_at(a);
            for ((y, m), s) in act.iter_mut().zip(mean).zip(log_std) {
                *y = (m + s.exp() * *y).tanh();
            }
        }
    }
}
