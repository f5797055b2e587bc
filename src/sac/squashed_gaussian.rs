//! The tanh-squashed Gaussian policy distribution: reparameterised sample (eq. 8) and log π.

use burn::prelude::*;
use burn::tensor::activation::softplus;

/// ln(2π)/2, the Gaussian normaliser per action dimension.
const HALF_LN_TAU: f64 = 0.918_938_533_204_672_8;

/// `a = tanh(mean + std·ε)` and `log π(a|s)` with the change-of-variables correction.
///
/// log π = Σ_j [−ε_j²/2 − log σ_j − ln(2π)/2] − Σ_j log(1 − tanh²(u_j)), where the correction uses
/// the numerically stable identity log(1 − tanh²(u)) = 2·(ln 2 − u − softplus(−2u)) (as in
/// Spinning Up / CleanRL; `softplus` is Burn's, which like PyTorch's returns its input above 20),
/// instead of log(1 − a² + 1e-6), which saturates for |u| ≳ 4.
///
/// # Shapes
/// `mean`, `log_std`, `eps`: `[batch, action_dim]` → (`action` `[batch, action_dim]`,
/// `log_prob` `[batch, 1]`).
pub fn sample_with_log_prob(
    mean: Tensor<2>,
    log_std: Tensor<2>,
    eps: Tensor<2>,
) -> (Tensor<2>, Tensor<2>) {
    let u = mean + log_std.clone().exp() * eps.clone();
    // (u − mean)/σ is ε exactly; using ε avoids a division and its rounding.
    let gaussian = (eps.powi_scalar(2).mul_scalar(-0.5) - log_std)
        .sub_scalar(HALF_LN_TAU)
        .sum_dim(1);
    let log_one_minus_tanh_sq = (u.clone().neg().add_scalar(std::f64::consts::LN_2)
        - softplus(u.clone().mul_scalar(-2.0), 1.0))
    .mul_scalar(2.0);
    let log_prob = gaussian - log_one_minus_tanh_sq.sum_dim(1);
    (u.tanh(), log_prob)
}
