//! Adam for one scalar parameter (log α), with PyTorch's update rule, kept on the host.

use serde::{Deserialize, Serialize};

/// Adam state of one scalar: first and second moments and the step count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScalarAdam {
    /// β1 (default: 0.9).
    pub beta_1: f64,
    /// β2 (default: 0.999).
    pub beta_2: f64,
    /// ε added to √v̂ (default: 1e-8).
    pub epsilon: f64,
    /// First moment.
    pub moment_1: f64,
    /// Second moment.
    pub moment_2: f64,
    /// Steps taken.
    pub steps: u64,
}

impl ScalarAdam {
    /// Fresh state with PyTorch's β and the given ε.
    pub fn new(epsilon: f64) -> Self {
        Self {
            beta_1: 0.9,
            beta_2: 0.999,
            epsilon,
            moment_1: 0.0,
            moment_2: 0.0,
            steps: 0,
        }
    }

    /// One step: returns `param − lr · m̂ / (√v̂ + ε)` (bias-corrected moments, as `torch.optim.Adam`).
    pub fn step(&mut self, param: f32, grad: f32, lr: f64) -> f32 {
        let g = grad as f64;
        self.steps += 1;
        self.moment_1 = self.beta_1 * self.moment_1 + (1.0 - self.beta_1) * g;
        self.moment_2 = self.beta_2 * self.moment_2 + (1.0 - self.beta_2) * g * g;
        let t = self.steps as i32;
        let m_hat = self.moment_1 / (1.0 - self.beta_1.powi(t));
        let v_hat = self.moment_2 / (1.0 - self.beta_2.powi(t));
        (param as f64 - lr * m_hat / (v_hat.sqrt() + self.epsilon)) as f32
    }
}
