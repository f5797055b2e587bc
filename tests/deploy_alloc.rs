//! `Planner::step` allocates nothing on the heap after construction (counted by a global
//! allocator), including cycles where a target changes (θ_tar recomputed by IK).

mod deploy_common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use deploy_common::{scratch, shipped_bundle};
use dual_arm_sac::deploy::{Planner, ToolTarget};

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
fn planner_steps_allocate_nothing() {
    let dir = scratch("alloc");
    let bundle = shipped_bundle(&dir, false);
    let mut planner = Planner::load(&bundle).unwrap();
    let robot = planner.robot().clone();
    let mut joints = [
        robot.right.limits().middle_rad(),
        robot.left.limits().middle_rad(),
    ];
    let goals = [
        [0.3, 0.5, 0.2, 1.1, -0.2, 0.4, 0.1],
        [-0.2, 0.2, 0.0, 0.9, 0.3, -0.2, 0.0],
    ];
    let targets = goals.map(|q| {
        [
            ToolTarget::from_isometry(&robot.right.fk(&q).tool),
            ToolTarget::from_isometry(&robot.left.fk(&q).tool),
        ]
    });
    // Warm-up.
    let out = planner
        .step(&joints[0], &joints[1], &targets[0][0], &targets[0][1])
        .unwrap();
    joints = [out.right.joint_targets_rad, out.left.joint_targets_rad];
    let before = ALLOCATIONS.with(Cell::get);
    for cycle in 0..1_000 {
        // A new target pair every 100 cycles.
        let t = &targets[(cycle / 100) % 2];
        let out = planner.step(&joints[0], &joints[1], &t[0], &t[1]).unwrap();
        joints = [out.right.joint_targets_rad, out.left.joint_targets_rad];
    }
    let allocated = ALLOCATIONS.with(Cell::get) - before;
    assert_eq!(
        allocated, 0,
        "{allocated} heap allocations in 1000 planner cycles"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
