//! The kinematic env step allocates nothing on the heap (counted by a global allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::PathBuf;
use std::sync::Arc;

use dual_arm_env::DualArmRobot;
use dual_arm_env::config::EnvConfig;
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;

struct Counting;

thread_local! {
    // Counted per thread: the code under test runs on the test's thread, while the harness's own
    // thread may allocate at any time (it did, 4 times, on a loaded machine).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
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
    let before = ALLOCATIONS.with(Cell::get);
    let mut rounds = 0;
    for _ in 0..2_000 {
        let r = env.step(&actions, &curriculum).unwrap();
        if r.round_ended {
            env.reset(0.5).unwrap();
            rounds += 1;
        }
    }
    let allocated = ALLOCATIONS.with(Cell::get) - before;
    assert!(rounds >= 30, "{rounds} rounds");
    assert_eq!(allocated, 0, "{allocated} heap allocations in 2000 steps");
}
