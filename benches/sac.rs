//! Criterion benches of the learner: `sac_update/{paper,small}/{flex,ndarray}` (one agent's
//! gradient step, batch 256; throughput = updates/s), `sac_update_pair/...` (both arms' steps,
//! on two threads vs one after the other) and `policy_inference/batch1/...` (deterministic
//! tanh(mean) of one observation, plain device).
//!
//! Run: `cargo bench --bench sac` (filter e.g. `-- sac_update/paper`). Thread count: set
//! `RAYON_NUM_THREADS` (Burn's intra-op pool) to compare with `sac_v1_torch.py --threads N`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use dual_arm_sac::sac::{Agent, Backend, DualAgents, SacConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn sizes() -> [(&'static str, SacConfig); 2] {
    // small = 256 wide, 2 hidden layers everywhere (the torch bench's "small"); paper = Table 1.
    [
        ("paper", SacConfig::paper()),
        ("small", SacConfig::default()),
    ]
}

fn with_backend(config: &SacConfig, backend: Backend) -> SacConfig {
    SacConfig {
        backend,
        replay_capacity: 40_000,
        ..config.clone()
    }
}

/// Fills every buffer with random transitions (as the torch bench's `RandomBuffer`).
fn fill(agent: &mut Agent, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (o, a) = (agent.config().obs_dim, agent.config().action_dim);
    let n = agent.replay().buffers().len();
    for i in 0..20_000 {
        let obs: Vec<f32> = (0..o).map(|_| rng.random_range(-1.0..1.0)).collect();
        let next: Vec<f32> = (0..o).map(|_| rng.random_range(-1.0..1.0)).collect();
        let act: Vec<f32> = (0..a).map(|_| rng.random_range(-1.0..1.0)).collect();
        let r = rng.random_range(-1.0..1.0);
        agent
            .replay_mut()
            .push(i % n, &obs, &act, r, &next, rng.random_bool(0.01), false)
            .unwrap();
    }
}

fn backends() -> Vec<Backend> {
    match std::env::var("SAC_BENCH_BACKENDS").as_deref() {
        Ok("flex") => vec![Backend::Flex],
        Ok("ndarray") => vec![Backend::Ndarray],
        _ => vec![Backend::Flex, Backend::Ndarray],
    }
}

fn sac_update(c: &mut Criterion) {
    let mut group = c.benchmark_group("sac_update");
    group.throughput(Throughput::Elements(1));
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(2));
    for (size, config) in sizes() {
        group.measurement_time(Duration::from_secs(if size == "paper" { 12 } else { 6 }));
        for backend in backends() {
            let mut agent = Agent::new(with_backend(&config, backend), 1).unwrap();
            fill(&mut agent, 2);
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            group.bench_function(format!("{size}/{backend:?}").to_lowercase(), |b| {
                b.iter(|| black_box(agent.update(&mut rng).unwrap()))
            });
        }
    }
    group.finish();
}

fn sac_update_pair(c: &mut Criterion) {
    let mut group = c.benchmark_group("sac_update_pair");
    group.throughput(Throughput::Elements(1));
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(2));
    for (size, config) in sizes() {
        group.measurement_time(Duration::from_secs(if size == "paper" { 20 } else { 8 }));
        let config = with_backend(&config, Backend::Flex);
        let mut pair = DualAgents::new(&config, 1).unwrap();
        fill(&mut pair.right, 2);
        fill(&mut pair.left, 3);
        let (mut r1, mut r2) = (ChaCha8Rng::seed_from_u64(4), ChaCha8Rng::seed_from_u64(5));
        group.bench_function(format!("{size}/flex/threads"), |b| {
            b.iter(|| {
                let (x, y) = pair.update_both(&mut r1, &mut r2);
                black_box((x.unwrap(), y.unwrap()))
            })
        });
        group.bench_function(format!("{size}/flex/sequential"), |b| {
            b.iter(|| {
                let (x, y) = pair.update_both_sequential(&mut r1, &mut r2);
                black_box((x.unwrap(), y.unwrap()))
            })
        });
    }
    group.finish();
}

fn policy_inference(c: &mut Criterion) {
    let mut group = c.benchmark_group("policy_inference/batch1");
    group.sample_size(30);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    for (size, config) in sizes() {
        for backend in backends() {
            let agent = Agent::new(with_backend(&config, backend), 1).unwrap();
            let policy = agent.policy_inference().clone();
            let mut rng = ChaCha8Rng::seed_from_u64(6);
            let obs: Vec<f32> = (0..config.obs_dim)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            let mut action = vec![0.0f32; config.action_dim];
            group.bench_function(format!("{size}/{backend:?}").to_lowercase(), |b| {
                b.iter(|| {
                    policy.mean_action_into(black_box(&obs), 1, &mut action);
                    black_box(action[0])
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, sac_update, sac_update_pair, policy_inference);
criterion_main!(benches);
