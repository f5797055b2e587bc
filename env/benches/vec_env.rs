//! Criterion bench `vec_env/4`: four environments stepped together with random actions, on a
//! rayon pool of 1 and of 2 threads (the ratio is the parallel speed-up).

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use dual_arm_env::DualArmRobot;
use dual_arm_env::config::EnvConfig;
use dual_arm_env::vec_env::VecEnv;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn vec_env(c: &mut Criterion) {
    let robot = Arc::new(
        DualArmRobot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml"))
            .expect("shipped robot loads"),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let actions: Vec<Vec<[[f32; 8]; 2]>> = (0..256)
        .map(|_| {
            (0..4)
                .map(|_| {
                    std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..=1.0)))
                })
                .collect()
        })
        .collect();
    let mut group = c.benchmark_group("vec_env");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let config = EnvConfig {
            num_envs: 4,
            max_steps: 250,
            ..EnvConfig::default()
        };
        let mut venv = pool
            .install(|| VecEnv::new(Arc::clone(&robot), &config, 4))
            .expect("envs build");
        let mut i = 0;
        group.bench_function(format!("4/{threads}-thread"), |b| {
            b.iter(|| {
                i = (i + 1) & 255;
                pool.install(|| {
                    let results = venv.step(black_box(&actions[i])).expect("step runs");
                    black_box(results.len())
                })
            })
        });
    }
    group.finish();
}

criterion_group!(benches, vec_env);
criterion_main!(benches);
