//! The kinematic env step allocates nothing on the heap (counted by a global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use dual_arm_env::DualArmRobot;
use dual_arm_env::config::EnvConfig;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let mut rounds = 0;
    for _ in 0..2_000 {
        let r = env.step(&actions, &curriculum).unwrap();
        if r.round_ended {
            env.reset(0.5).unwrap();
            rounds += 1;
        }
    }
    let allocated = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert!(rounds >= 30, "{rounds} rounds");
    assert_eq!(allocated, 0, "{allocated} heap allocations in 2000 steps");
}
