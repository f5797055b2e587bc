//! Criterion bench `vec_env/4`: four environments stepped together with random actions, on a
//! rayon pool of 1 and of 2 threads (the ratio is the parallel speed-up), in kinematic mode with
//! rayon forced on (`parallel = "always"`) and with the default (`auto`: a plain loop there), and
//! in dynamic mode (rayon); beside `sequential/4`: four kinematic envs stepped by hand. The
//! kinematic `auto` and `sequential` runs are made twice: with the code's defaults and with
//! `configs/default.toml`'s env (what ships: sliding, the arm-angle search, the feasible arc),
//! both with 250-cycle rounds.

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use dual_arm_env::DualArmRobot;
use dual_arm_env::config::{EnvConfig, Parallelism, SimMode};
use dual_arm_env::config_file::ConfigFile;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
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
    for (mode, parallel, threads) in [
        (SimMode::Kinematic, Parallelism::Always, 1),
        (SimMode::Kinematic, Parallelism::Always, 2),
        (SimMode::Kinematic, Parallelism::Auto, 2),
        (SimMode::Dynamic, Parallelism::Auto, 1),
        (SimMode::Dynamic, Parallelism::Auto, 2),
    ] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let config = EnvConfig {
            num_envs: 4,
            max_steps: 250,
            mode,
            parallel,
            ..EnvConfig::default()
        };
        let mut venv = pool
            .install(|| VecEnv::new(Arc::clone(&robot), &config, 4))
            .expect("envs build");
        let mut i = 0;
        let name = match (mode, parallel) {
            (SimMode::Kinematic, Parallelism::Auto) => "4/auto".to_string(),
            (SimMode::Kinematic, _) => format!("4/{threads}-thread"),
            (SimMode::Dynamic, _) => format!("4-dynamic/{threads}-thread"),
        };
        if !venv.is_parallel() {
            // The plain loop runs on the caller's thread, as in the trainer: no pool hand-off.
            group.bench_function(name, |b| {
                b.iter(|| {
                    i = (i + 1) & 255;
                    let results = venv.step(black_box(&actions[i])).expect("step runs");
                    black_box(results.len())
                })
            });
            continue;
        }
        // From outside the pool, as the trainer calls it: each step hands work to the pool.
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) & 255;
                pool.install(|| {
                    let results = venv.step(black_box(&actions[i])).expect("step runs");
                    black_box(results.len())
                })
            })
        });
    }
    let (shipped, _) =
        ConfigFile::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/default.toml"))
            .expect("default.toml loads");
    for (suffix, env) in [("", EnvConfig::default()), ("-default-toml", shipped.env)] {
        let config = EnvConfig {
            max_steps: 250,
            num_envs: 4,
            ..env
        };
        if !suffix.is_empty() {
            let mut venv = VecEnv::new(Arc::clone(&robot), &config, 4).expect("envs build");
            assert!(
                !venv.is_parallel(),
                "kinematic `auto` steps in a plain loop"
            );
            let mut i = 0;
            group.bench_function(format!("4/auto{suffix}"), |b| {
                b.iter(|| {
                    i = (i + 1) & 255;
                    let results = venv.step(black_box(&actions[i])).expect("step runs");
                    black_box(results.len())
                })
            });
        }
        let curriculum = Curriculum::new(config.curriculum);
        let mut envs: Vec<DualArmEnv> = (0..4)
            .map(|i| DualArmEnv::new(Arc::clone(&robot), &config, i, 0.5).expect("env builds"))
            .collect();
        let mut i = 0;
        group.bench_function(format!("sequential/4{suffix}"), |b| {
            b.iter(|| {
                i = (i + 1) & 255;
                for (env, a) in envs.iter_mut().zip(&actions[i]) {
                    let r = env.step(black_box(a), &curriculum).expect("step runs");
                    if r.round_ended {
                        env.reset(0.5).expect("task samples");
                    }
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, vec_env);
criterion_main!(benches);
