//! `NativePolicy`: the deterministic policy tanh(mean(s)) as a plain f32 MLP forward pass with
//! preallocated buffers, so that a planner cycle allocates nothing (Burn tensors allocate).
//!
//! Same arithmetic as `sac::networks::Mlp::forward`: y = x·W + b per layer (W row-major
//! `[d_input, d_output]`, Burn's layout), Leaky-ReLU computed as s·x + (1 − s)·relu(x) as the Burn
//! module does; only the `action_dim` mean columns of the output layer are computed, since the
//! log-stds do not enter the deterministic action. Sums run in another order than Burn's matrix
//! kernels, so results agree to float rounding (tested ≤ 1e-6 against `PolicyInference`).

use crate::sac::{LayerWeights, PolicyInference};

/// One dense layer, `weight` row-major `[d_input, d_output]`.
#[derive(Clone, Debug)]
struct Dense {
    d_input: usize,
    d_output: usize,
    weight: Vec<f32>,
    bias: Vec<f32>,
}

impl Dense {
    /// `out = x·W + b`, as axpy over the rows of W (contiguous, vectorised by the compiler).
    fn forward(&self, x: &[f32], out: &mut [f32]) {
        out.copy_from_slice(&self.bias);
        for (xi, row) in x.iter().zip(self.weight.chunks_exact(self.d_output)) {
            for (o, w) in out.iter_mut().zip(row) {
                *o += xi * w;
            }
        }
    }
}

/// The deterministic policy of one arm on the host.
#[derive(Clone, Debug)]
pub struct NativePolicy {
    hidden: Vec<Dense>,
    /// The output layer restricted to its mean columns.
    mean: Dense,
    negative_slope: f32,
    /// 1 − slope, rounded from f64 as Burn's `mul_scalar(1.0 - s)` is.
    positive_scale: f32,
    /// Two activation buffers of the hidden width.
    buffers: [Vec<f32>; 2],
}

impl NativePolicy {
    /// From host weights (input layer first; the last layer outputs `2·action_dim`: means, then
    /// log-stds). The caller has checked the shapes (`LayerWeights` lengths are consistent).
    ///
    /// # Panics
    /// If `layers` is empty or an output width is odd (a programming error: bundle loading checks
    /// the shapes against the manifest first).
    pub fn from_weights(layers: &[LayerWeights], negative_slope: f64) -> Self {
        let (last, hidden) = layers.split_last().expect("a policy has an output layer");
        assert!(last.d_output % 2 == 0, "policy output is [mean | log_std]");
        let action_dim = last.d_output / 2;
        let mean_weight = last
            .weight
            .chunks_exact(last.d_output)
            .flat_map(|row| &row[..action_dim])
            .copied()
            .collect();
        let dense = |l: &LayerWeights| Dense {
            d_input: l.d_input,
            d_output: l.d_output,
            weight: l.weight.clone(),
            bias: l.bias.clone(),
        };
        let width = hidden.iter().map(|l| l.d_output).max().unwrap_or(0);
        Self {
            hidden: hidden.iter().map(dense).collect(),
            mean: Dense {
                d_input: last.d_input,
                d_output: action_dim,
                weight: mean_weight,
                bias: last.bias[..action_dim].to_vec(),
            },
            negative_slope: negative_slope as f32,
            positive_scale: (1.0 - negative_slope) as f32,
            buffers: [vec![0.0; width], vec![0.0; width]],
        }
    }

    /// The weights of a Burn policy snapshot.
    pub fn from_inference(policy: &PolicyInference, negative_slope: f64) -> Self {
        Self::from_weights(&policy.policy().mlp.to_weights(), negative_slope)
    }

    /// Observation size.
    pub fn obs_dim(&self) -> usize {
        self.hidden.first().unwrap_or(&self.mean).d_input
    }

    /// Action size.
    pub fn action_dim(&self) -> usize {
        self.mean.d_output
    }

    /// tanh(mean(obs)) into `action`; allocates nothing.
    ///
    /// # Panics
    /// If `obs.len() != obs_dim()` or `action.len() != action_dim()` (programming errors).
    pub fn mean_action_into(&mut self, obs: &[f32], action: &mut [f32]) {
        assert_eq!(obs.len(), self.obs_dim(), "observation length");
        assert_eq!(action.len(), self.action_dim(), "action length");
        let (s, p) = (self.negative_slope, self.positive_scale);
        let [a, b] = &mut self.buffers;
        let (mut input, mut output) = (a, b);
        let mut x: &[f32] = obs;
        for layer in &self.hidden {
            let out = &mut output[..layer.d_output];
            layer.forward(x, out);
            for v in out.iter_mut() {
                // Burn's form (see `sac::networks::leaky_relu`), not max(v, s·v).
                *v = *v * s + v.max(0.0) * p;
            }
            std::mem::swap(&mut input, &mut output);
            x = &input[..layer.d_output];
        }
        self.mean.forward(x, action);
        for v in action.iter_mut() {
            *v = v.tanh();
        }
    }
}
