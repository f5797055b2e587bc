//! An easy continuous task SAC must solve: the observation is a target point t ∈ [−0.7, 0.7]^8,
//! the reward of action a is −‖a − t‖, and every episode ends after one step (terminated).
//! The zero action scores ‖t‖ ≈ 1.14 on average; after 3000 updates the deterministic policy
//! tanh(mean) must be within 0.15 of the target on average over 200 unseen targets.

use dual_arm_sac::sac::{Agent, AlphaMode, Backend, NetworkShape, SacConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const DIM: usize = 8;

fn target(rng: &mut impl Rng) -> Vec<f32> {
    (0..DIM).map(|_| rng.random_range(-0.7..0.7)).collect()
}

fn distance(a: &[f32], t: &[f32]) -> f32 {
    a.iter()
        .zip(t)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f32>()
        .sqrt()
}

fn mean_error(agent: &Agent, rng: &mut ChaCha8Rng) -> f32 {
    (0..200)
        .map(|_| {
            let t = target(rng);
            distance(&agent.act(&t, true, rng), &t)
        })
        .sum::<f32>()
        / 200.0
}

#[test]
fn sac_learns_to_output_the_target_in_the_observation() {
    let shape = NetworkShape {
        hidden_width: 64,
        hidden_layers: 2,
    };
    let mut config = SacConfig {
        obs_dim: DIM,
        action_dim: DIM,
        policy: shape,
        q: shape,
        v: shape,
        lr_policy: 1e-3,
        lr_q: 1e-3,
        lr_v: 1e-3,
        batch_size: 64,
        replay_capacity: 10_000,
        n_buffers: 1,
        backend: Backend::Flex,
        ..SacConfig::default()
    };
    config.alpha.mode = AlphaMode::Tuned;
    config.alpha.lr = 1e-3;
    let mut agent = Agent::new(config, 2021).unwrap();
    let mut env_rng = ChaCha8Rng::seed_from_u64(1);
    let mut act_rng = ChaCha8Rng::seed_from_u64(2);
    let mut update_rng = ChaCha8Rng::seed_from_u64(3);
    let before = mean_error(&agent, &mut ChaCha8Rng::seed_from_u64(99));
    for step in 0..3256 {
        let t = target(&mut env_rng);
        let a = if step < 256 {
            (0..DIM).map(|_| act_rng.random_range(-1.0..1.0)).collect()
        } else {
            agent.act(&t, false, &mut act_rng)
        };
        let reward = -distance(&a, &t);
        agent
            .replay_mut()
            .push(0, &t, &a, reward, &t, true, false)
            .unwrap();
        if step >= 256 {
            let stats = agent.update(&mut update_rng).unwrap();
            assert!(stats.q1_loss.is_finite() && stats.policy_loss.is_finite());
        }
    }
    let after = mean_error(&agent, &mut ChaCha8Rng::seed_from_u64(99));
    assert!(
        before > 0.8,
        "an untrained policy should be far off: {before}"
    );
    assert!(
        after < 0.15,
        "mean distance to target after training: {after} (before: {before})"
    );
}
