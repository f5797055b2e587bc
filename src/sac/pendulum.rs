//! Gymnasium's Pendulum-v1 (same dynamics, reward and 200-step episodes), written out here as
//! the learner's standing check: an easy task with published SAC numbers (RL Baselines3 Zoo:
//! about −200 after 20 000 steps) that `Agent` must solve, so that the learner cannot silently
//! regress (`tests/sac_pendulum.rs`, `cargo run --release --example pendulum`).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{Agent, AgentError, AlphaConfig, AlphaMode, ConfigError, NetworkShape, SacConfig};

/// Steps per episode (Gymnasium's time limit).
pub const EPISODE_STEPS: usize = 200;

/// The pendulum's state: angle from upright (rad) and angular velocity (rad/s).
#[derive(Clone, Copy, Debug)]
pub struct Pendulum {
    theta_rad: f64,
    theta_dot: f64,
    steps: usize,
}

impl Pendulum {
    /// Gymnasium's reset: angle uniform in [−π, π), velocity uniform in [−1, 1).
    pub fn reset(rng: &mut impl Rng) -> Self {
        Self {
            theta_rad: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            theta_dot: rng.random_range(-1.0..1.0),
            steps: 0,
        }
    }

    /// [cos θ, sin θ, θ̇].
    pub fn observation(&self) -> [f32; 3] {
        [
            self.theta_rad.cos() as f32,
            self.theta_rad.sin() as f32,
            self.theta_dot as f32,
        ]
    }

    /// One 0.05 s step with torque 2·a (a ∈ [−1, 1]); returns the reward and whether the
    /// episode is over (truncated after 200 steps, never terminated).
    pub fn step(&mut self, action: f32) -> (f32, bool) {
        let (g, m, l, dt) = (10.0, 1.0, 1.0, 0.05);
        let u = (2.0 * f64::from(action)).clamp(-2.0, 2.0);
        let angle = (self.theta_rad + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let cost = angle * angle + 0.1 * self.theta_dot * self.theta_dot + 0.001 * u * u;
        self.theta_dot = (self.theta_dot
            + (3.0 * g / (2.0 * l) * self.theta_rad.sin() + 3.0 / (m * l * l) * u) * dt)
            .clamp(-8.0, 8.0);
        self.theta_rad += self.theta_dot * dt;
        self.steps += 1;
        (-cost as f32, self.steps >= EPISODE_STEPS)
    }
}

/// The learner settings of the check: one buffer, α tuned toward −1, learning rate 1e-3.
pub fn pendulum_config(hidden: NetworkShape) -> SacConfig {
    SacConfig {
        obs_dim: 3,
        action_dim: 1,
        policy: hidden,
        q: hidden,
        v: hidden,
        lr_policy: 1e-3,
        lr_q: 1e-3,
        lr_v: 1e-3,
        alpha: AlphaConfig {
            mode: AlphaMode::Tuned,
            initial: 1.0,
            target_entropy: -1.0,
            lr: 1e-3,
        },
        replay_capacity: 100_000,
        n_buffers: 1,
        ..SacConfig::default()
    }
}

/// Mean return of the deterministic policy over `episodes` episodes from seed `seed`.
pub fn evaluate(agent: &Agent, episodes: usize, seed: u64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut total = 0.0;
    for _ in 0..episodes {
        let mut env = Pendulum::reset(&mut rng);
        loop {
            let a = agent.act(&env.observation(), true, &mut rng)[0];
            let (r, done) = env.step(a);
            total += f64::from(r);
            if done {
                break;
            }
        }
    }
    total / episodes as f64
}

/// Trains an agent with `config` for `steps` environment steps (the first 1 000 uniformly
/// random, one gradient step per step after them), calling `report(step, agent)` every
/// `report_every` steps; returns the agent.
pub fn train_pendulum(
    config: SacConfig,
    steps: usize,
    seed: u64,
    report_every: usize,
    mut report: impl FnMut(usize, &Agent),
) -> Result<Agent, PendulumError> {
    const WARMUP: usize = 1_000;
    let mut agent = Agent::new(config, seed)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(1));
    let mut update_rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(2));
    let mut env = Pendulum::reset(&mut rng);
    for t in 0..steps {
        let obs = env.observation();
        let a = if t < WARMUP {
            rng.random_range(-1.0f32..1.0)
        } else {
            agent.act(&obs, false, &mut rng)[0]
        };
        let (r, truncated) = env.step(a);
        agent
            .replay_mut()
            .push(0, &obs, &[a], r, &env.observation(), false, truncated)
            .map_err(|e| PendulumError::Replay(e.to_string()))?;
        if truncated {
            env = Pendulum::reset(&mut rng);
        }
        if t >= WARMUP {
            agent.update(&mut update_rng)?;
        }
        if (t + 1) % report_every == 0 {
            report(t + 1, &agent);
        }
    }
    Ok(agent)
}

/// Why the check could not run.
#[derive(Debug, thiserror::Error)]
pub enum PendulumError {
    /// The learner settings are invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A gradient step failed.
    #[error(transparent)]
    Update(#[from] AgentError),
    /// A transition was refused.
    #[error("replay: {0}")]
    Replay(String),
}
