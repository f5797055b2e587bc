//! `Planner::step` allocates nothing on the heap after construction (counted by a global
//! allocator), including cycles where a target changes (θ_tar recomputed by IK).

mod deploy_common;

use deploy_common::{scratch, shipped_bundle};
use dual_arm_env::alloc_count::{CountingAllocator, allocations_on_this_thread};
use dual_arm_sac::deploy::{Planner, ToolTarget};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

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
    let before = allocations_on_this_thread();
    for cycle in 0..1_000 {
        // A new target pair every 100 cycles.
        let t = &targets[(cycle / 100) % 2];
        let out = planner.step(&joints[0], &joints[1], &t[0], &t[1]).unwrap();
        joints = [out.right.joint_targets_rad, out.left.joint_targets_rad];
    }
    let allocated = allocations_on_this_thread() - before;
    assert_eq!(
        allocated, 0,
        "{allocated} heap allocations in 1000 planner cycles"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
