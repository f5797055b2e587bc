//! Criterion benches of one dual-arm env step with uniformly random actions: `env_step/dynamic`
//! (rapier multibody, motors tracking the IK targets) beside `env_step/kinematic` for scale, with
//! the env code defaults, and `env_step/kinematic-default-toml` with `configs/default.toml`'s env
//! (what ships). A round that ends is re-sampled inside the timed loop, as in training.

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use dual_arm_env::DualArmRobot;
use dual_arm_env::config::{EnvConfig, SimMode};
use dual_arm_env::config_file::ConfigFile;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn env_step(c: &mut Criterion) {
    let robot = Arc::new(
        DualArmRobot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml"))
            .expect("shipped robot loads"),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let actions: Vec<[[f32; 8]; 2]> = (0..1024)
        .map(|_| std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-1.0..=1.0))))
        .collect();
    let (shipped, _) =
        ConfigFile::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/default.toml"))
            .expect("default.toml loads");
    let mut group = c.benchmark_group("env_step");
    for (name, mode, base) in [
        ("dynamic", SimMode::Dynamic, EnvConfig::default()),
        ("kinematic", SimMode::Kinematic, EnvConfig::default()),
        ("kinematic-default-toml", SimMode::Kinematic, shipped.env),
    ] {
        let config = EnvConfig {
            mode,
            max_steps: 250,
            ..base
        };
        let curriculum = Curriculum::new(config.curriculum);
        let mut env = DualArmEnv::new(Arc::clone(&robot), &config, 8, 0.5).expect("env builds");
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) & 1023;
                let step = env
                    .step(black_box(&actions[i]), &curriculum)
                    .expect("step runs");
                if step.round_ended {
                    env.reset(0.5).expect("task samples");
                }
                black_box(step.right.reward)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, env_step);
criterion_main!(benches);
