//! Host-side standard-normal noise ε for the reparameterised policy (eq. 8), from a seeded RNG.

use rand::Rng;

/// Fills `out` with independent N(0, 1) samples (Box–Muller on two uniforms per pair).
///
/// Drawn on the host rather than with Burn's device RNG so that the stream is owned by the agent,
/// saved in its checkpoint, identical on every backend, and injectable by the loss tests.
pub fn fill_standard_normal(rng: &mut impl Rng, out: &mut [f32]) {
    let mut chunks = out.chunks_exact_mut(2);
    for pair in &mut chunks {
        let (z0, z1) = box_muller(rng);
        pair[0] = z0;
        pair[1] = z1;
    }
    if let [last] = chunks.into_remainder() {
        *last = box_muller(rng).0;
    }
}

fn box_muller(rng: &mut impl Rng) -> (f32, f32) {
    // u1 in (0, 1] keeps ln(u1) finite.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    let radius = (-2.0 * u1.ln()).sqrt();
    let angle = std::f64::consts::TAU * u2;
    ((radius * angle.cos()) as f32, (radius * angle.sin()) as f32)
}
