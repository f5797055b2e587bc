//! The one random-action draw behind `evaluate --held-escape` and `Planner::set_held_escape`,
//! so that both consume their RNG streams the same way.

use rand::Rng;

/// With probability `p`, overwrites `action` with uniform values in [−1, 1]: one f64 is drawn,
/// then (only if it is below `p`) one f32 per value.
pub fn random_action_with_probability(p: f64, rng: &mut impl Rng, action: &mut [f32]) {
    if rng.random::<f64>() < p {
        action
            .iter_mut()
            .for_each(|v| *v = rng.random_range(-1.0..=1.0));
    }
}
