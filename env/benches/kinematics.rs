//! Criterion benches of one arm's kinematics: `fk/arm` (ArmModel::fk), `ik/solve` (ArmModel::ik
//! with the arm angle) and `ik/arm-angle-sweep` (one pose at all 628 arm angles of the safety
//! layer's search, its arm-angle-free part once: ArmModel::ik_pose + PoseIk::solve), on the
//! shipped robot over a fixed set of in-limit poses.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use dual_arm_env::DualArmRobot;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn kinematics(c: &mut Criterion) {
    let robot =
        DualArmRobot::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/dual_arm.toml"))
            .expect("shipped robot loads");
    let arm = &robot.right;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let limits = *arm.limits();
    let configurations: Vec<[f64; 7]> = (0..256)
        .map(|_| {
            std::array::from_fn(|i| rng.random_range(limits.lower_rad[i]..=limits.upper_rad[i]))
        })
        .collect();
    let targets: Vec<_> = configurations
        .iter()
        .map(|q| (arm.fk(q).tool, arm.arm_angle(q)))
        .collect();

    let mut i = 0;
    c.bench_function("fk/arm", |b| {
        b.iter(|| {
            i = (i + 1) & 255;
            black_box(arm.fk(black_box(&configurations[i])))
        })
    });
    let mut i = 0;
    c.bench_function("ik/solve", |b| {
        b.iter(|| {
            i = (i + 1) & 255;
            let (tool, phi) = &targets[i];
            // near = a neighbouring configuration, as in a control loop.
            black_box(arm.ik(
                black_box(tool),
                black_box(*phi),
                &configurations[(i + 1) & 255],
            ))
        })
    });
    let mut i = 0;
    c.bench_function("ik/arm-angle-sweep", |b| {
        b.iter(|| {
            i = (i + 1) & 255;
            let near = &configurations[(i + 1) & 255];
            let Ok(pose) = arm.ik_pose(black_box(&targets[i].0)) else {
                return 0;
            };
            (-314..314)
                .filter(|k: &i32| pose.solve(f64::from(*k) * 0.01, near).is_ok())
                .count()
        })
    });
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
