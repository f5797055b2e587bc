//! Invariants of one SAC update: exact Polyak step, each optimiser owns only its network,
//! determinism, frozen networks, terminated vs truncated in the targets.

use burn::module::Module;
use burn::prelude::*;
use dual_arm_sac::sac::{Agent, AgentWeights, Backend, NetworkShape, SacConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn tiny(backend: Backend) -> SacConfig {
    let shape = NetworkShape {
        hidden_width: 32,
        hidden_layers: 2,
    };
    SacConfig {
        obs_dim: 6,
        action_dim: 3,
        policy: shape,
        q: shape,
        v: shape,
        batch_size: 16,
        replay_capacity: 400,
        n_buffers: 2,
        backend,
        ..SacConfig::default()
    }
}

fn filled(config: SacConfig, seed: u64) -> Agent {
    let mut agent = Agent::new(config.clone(), seed).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xABCD);
    for i in 0..200 {
        let obs: Vec<f32> = (0..config.obs_dim)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let next: Vec<f32> = (0..config.obs_dim)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let act: Vec<f32> = (0..config.action_dim)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let r = rng.random_range(-1.0..0.0);
        agent
            .replay_mut()
            .push(
                i % 2,
                &obs,
                &act,
                r,
                &next,
                i.is_multiple_of(17),
                i.is_multiple_of(23),
            )
            .unwrap();
    }
    agent
}

fn flat(weights: &[dual_arm_sac::sac::LayerWeights]) -> Vec<f32> {
    weights
        .iter()
        .flat_map(|l| l.weight.iter().chain(&l.bias).copied())
        .collect()
}

#[test]
fn target_value_moves_by_exactly_tau_toward_v() {
    for backend in [Backend::Flex, Backend::Ndarray] {
        let mut agent = filled(tiny(backend), 3);
        let before = agent.weights();
        agent.update(&mut ChaCha8Rng::seed_from_u64(9)).unwrap();
        let after = agent.weights();
        let tau = agent.config().tau;
        let (old_target, new_v, new_target) = (
            flat(&before.v_target),
            flat(&after.v),
            flat(&after.v_target),
        );
        for ((t0, v1), t1) in old_target.iter().zip(&new_v).zip(&new_target) {
            let expected = t0 * (1.0 - tau) + v1 * tau;
            assert!(
                (t1 - expected).abs() <= 1e-7 * (1.0 + expected.abs()),
                "{t1} vs {expected}"
            );
        }
        // V itself moved, so the check above is not vacuous.
        assert_ne!(flat(&before.v), new_v);
    }
}

#[test]
fn each_optimiser_moves_only_its_own_network() {
    // With every other learning rate at 0, whatever changes was moved by the one optimiser left.
    type Pick = fn(&AgentWeights) -> Vec<f32>;
    let policy: Pick = |w| flat(&w.policy);
    let q1: Pick = |w| flat(&w.q1);
    let q2: Pick = |w| flat(&w.q2);
    let v: Pick = |w| flat(&w.v);
    let base = SacConfig {
        lr_policy: 0.0,
        lr_q: 0.0,
        lr_v: 0.0,
        ..tiny(Backend::Flex)
    };
    let cases: [(&str, SacConfig, [bool; 4]); 3] = [
        (
            "policy",
            SacConfig {
                lr_policy: 3e-4,
                ..base.clone()
            },
            [true, false, false, false],
        ),
        (
            "q",
            SacConfig {
                lr_q: 3e-4,
                ..base.clone()
            },
            [false, true, true, false],
        ),
        (
            "v",
            SacConfig {
                lr_v: 3e-4,
                ..base.clone()
            },
            [false, false, false, true],
        ),
    ];
    for (name, config, moved) in cases {
        let mut agent = filled(config, 5);
        let before = agent.weights();
        agent.update(&mut ChaCha8Rng::seed_from_u64(2)).unwrap();
        let after = agent.weights();
        for (k, pick) in [policy, q1, q2, v].into_iter().enumerate() {
            assert_eq!(
                pick(&before) != pick(&after),
                moved[k],
                "{name} optimiser: network {k}"
            );
        }
    }
}

#[test]
fn same_seed_gives_same_losses_on_both_backends_and_another_seed_differs() {
    let run = |backend, seed| {
        let mut agent = filled(tiny(backend), 11);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let stats: Vec<_> = (0..5).map(|_| agent.update(&mut rng).unwrap()).collect();
        let acts = agent.act(&[0.1, -0.2, 0.3, 0.0, 0.5, -0.5], false, &mut rng);
        (stats, acts)
    };
    let (a, acts_a) = run(Backend::Flex, 1);
    let (b, acts_b) = run(Backend::Flex, 1);
    assert_eq!(a, b);
    assert_eq!(acts_a, acts_b);
    let (c, _) = run(Backend::Flex, 2);
    assert_ne!(a, c);
    // The two backends agree to f32 rounding on the same seed.
    let (n, _) = run(Backend::Ndarray, 1);
    for (x, y) in a.iter().zip(&n) {
        assert!((x.q1_loss - y.q1_loss).abs() <= 1e-4 * (1.0 + x.q1_loss.abs()));
        assert!((x.policy_loss - y.policy_loss).abs() <= 1e-4 * (1.0 + x.policy_loss.abs()));
        assert_eq!(x.buffer_index, y.buffer_index);
    }
    // Batches alternate between the two buffers.
    assert_eq!(
        a.iter().map(|s| s.buffer_index).collect::<Vec<_>>(),
        vec![0, 1, 0, 1, 0]
    );
}

#[test]
fn terminated_rows_do_not_bootstrap_and_truncated_rows_do() {
    // gamma·V̄(s') is the only difference between the two targets; with identical Q weights the
    // Q loss of a batch tells which rows bootstrapped.
    let config = SacConfig {
        batch_size: 1,
        n_buffers: 1,
        ..tiny(Backend::Flex)
    };
    let agent = Agent::new(config.clone(), 8).unwrap();
    let weights: AgentWeights = agent.weights();
    let obs = [0.3f32, -0.1, 0.2, 0.4, -0.6, 0.1];
    let act = [0.5f32, -0.5, 0.2];
    let q_loss = |terminated: bool, truncated: bool| {
        let mut a = Agent::from_weights(config.clone(), &weights).unwrap();
        a.replay_mut()
            .push(0, &obs, &act, -1.0, &obs, terminated, truncated)
            .unwrap();
        a.update(&mut ChaCha8Rng::seed_from_u64(0)).unwrap().q1_loss
    };
    let plain = config.backend.device();
    let x = Tensor::<2>::from_data(TensorData::new(obs.to_vec(), [1, 6]), &plain);
    let xa = Tensor::<2>::from_data(TensorData::new(act.to_vec(), [1, 3]), &plain);
    let v_bar: f32 = agent.target_value().forward(x.clone()).into_scalar();
    let q1: f32 = agent.networks().q1.valid().forward(x, xa).into_scalar();
    let expect = |target: f32| 0.5 * (q1 - target).powi(2);
    let close = |a: f32, b: f32| (a - b).abs() <= 1e-5 * (1.0 + b.abs());
    assert!(close(q_loss(true, false), expect(-1.0)));
    assert!(close(q_loss(false, true), expect(-1.0 + 0.99 * v_bar)));
    assert!(close(q_loss(false, false), expect(-1.0 + 0.99 * v_bar)));
}

#[test]
fn two_agents_are_independent_and_the_parallel_step_equals_the_sequential_one() {
    let config = tiny(Backend::Flex);
    let make = || {
        let mut pair = dual_arm_sac::sac::DualAgents::new(&config, 21).unwrap();
        for (k, agent) in [&mut pair.right, &mut pair.left].into_iter().enumerate() {
            let filled_agent = filled(config.clone(), 30 + k as u64);
            for i in 0..2 {
                for age in 0..filled_agent.replay().buffers()[i].len() {
                    let t = filled_agent.replay().buffers()[i].get(age).unwrap();
                    let (o, a, n) = (t.obs, t.action, t.next_obs);
                    agent
                        .replay_mut()
                        .push(i, o, a, t.reward, n, t.terminated, t.truncated)
                        .unwrap();
                }
            }
        }
        pair
    };
    let (mut parallel, mut sequential) = (make(), make());
    assert_ne!(parallel.right.weights(), parallel.left.weights());
    let left_before = parallel.left.weights();
    parallel
        .right
        .update(&mut ChaCha8Rng::seed_from_u64(0))
        .unwrap();
    assert_eq!(
        parallel.left.weights(),
        left_before,
        "one arm's step leaves the other arm alone"
    );
    sequential
        .right
        .update(&mut ChaCha8Rng::seed_from_u64(0))
        .unwrap();
    let (mut r1, mut l1) = (ChaCha8Rng::seed_from_u64(1), ChaCha8Rng::seed_from_u64(2));
    let (mut r2, mut l2) = (r1.clone(), l1.clone());
    for _ in 0..3 {
        let (a, b) = parallel.update_both(&mut r1, &mut l1);
        let (c, d) = sequential.update_both_sequential(&mut r2, &mut l2);
        assert_eq!((a.unwrap(), b.unwrap()), (c.unwrap(), d.unwrap()));
    }
    assert_eq!(parallel.right.weights(), sequential.right.weights());
    assert_eq!(parallel.left.weights(), sequential.left.weights());
}

/// The detached critics of `Agent::critics` give min(Q1, Q2) of the tracked networks, row by
/// row, and stay as they were when the agent trains on.
#[test]
fn critic_snapshot_is_the_min_of_both_critics() {
    let config = tiny(Backend::Flex);
    let mut agent = filled(config.clone(), 3);
    let critics = agent.critics();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let obs: Vec<f32> = (0..config.obs_dim)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let actions: Vec<f32> = (0..5 * config.action_dim)
        .map(|_| rng.random_range(-1.0..1.0))
        .collect();
    let got = critics.min_q(&obs, &actions);
    let q = |net: &dual_arm_sac::sac::SoftQNetwork, a: &[f32]| -> f32 {
        let dev = agent.device();
        let o = Tensor::<2>::from_data(TensorData::new(obs.clone(), [1, obs.len()]), dev);
        let a = Tensor::<2>::from_data(TensorData::new(a.to_vec(), [1, a.len()]), dev);
        net.forward(o, a).into_data().try_to_vec::<f32>().unwrap()[0]
    };
    assert_eq!(got.len(), 5);
    for (i, a) in actions.chunks(config.action_dim).enumerate() {
        let nets = agent.networks();
        let expected = q(&nets.q1, a).min(q(&nets.q2, a));
        assert!(
            (got[i] - expected).abs() <= 1e-6,
            "row {i}: {} vs {expected}",
            got[i]
        );
    }
    agent.update(&mut rng).unwrap();
    assert_ne!(
        agent.critics().min_q(&obs, &actions),
        got,
        "the update moved the critics"
    );
    assert_eq!(critics.min_q(&obs, &actions), got, "a snapshot, not a view");
}
