//! The kinematic env step allocates nothing on the heap (counted by a global allocator).

use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::DualArmRobot;
use dual_arm_env::alloc_count::{CountingAllocator, allocations_on_this_thread};
use dual_arm_env::config::EnvConfig;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn kinematic_steps_and_resets_allocate_nothing() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml");
    let robot = Arc::new(DualArmRobot::load(&path).unwrap());
    let config = EnvConfig {
        max_steps: 50,
        ..EnvConfig::default()
    };
    let mut env = DualArmEnv::new(robot, &config, 3, 0.5).unwrap();
    let curriculum = Curriculum::new(config.curriculum);
    let actions = [
        [0.7, -0.2, 0.4, 0.1, -0.3, 0.2, 0.5, -0.6f32],
        [-0.5, 0.3, 0.2, -0.1, 0.4, 0.0, -0.2, 0.9],
    ];
    let before = allocations_on_this_thread();
    let mut rounds = 0;
    for _ in 0..2_000 {
        let r = env.step(&actions, &curriculum).unwrap();
        if r.round_ended {
            env.reset(0.5).unwrap();
            rounds += 1;
        }
    }
    let allocated = allocations_on_this_thread() - before;
    assert!(rounds >= 30, "{rounds} rounds");
    assert_eq!(allocated, 0, "{allocated} heap allocations in 2000 steps");
}
