//! Criterion bench of the deployed planner: `planner/step/{default,paper}` — one 8 ms control
//! cycle of `Planner::step` for both arms (observations by FK and capsule distances, two
//! policies tanh(mean), IK and the safety layer), in a closed loop where the measured joints are
//! the previous cycle's joint targets. `default` is the shipped default-config bundle (2 × 256
//! policies); `paper` a bundle of randomly initialised policies with `configs/paper.toml`'s
//! shapes (5 × 512; no training needed for timing).
//!
//! Before criterion's runs, each size is also timed call by call (20 000 cycles) and its
//! percentiles printed, since criterion reports means, not tails.
//!
//! Run: `cargo bench --bench planner`.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use dual_arm_env::ArmSide;
use dual_arm_sac::deploy::{
    ExportOptions, Planner, ToolTarget, export_checkpoint, export_policies,
};
use dual_arm_sac::sac::{PolicyInference, PolicyNetwork};
use dual_arm_sac::train::TrainConfig;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bundles(dir: &Path) -> [(&'static str, PathBuf); 2] {
    let default = dir.join("default");
    export_checkpoint(
        &root().join("checkpoints/default-cpu"),
        &default,
        &ExportOptions::default(),
    )
    .expect("export the shipped checkpoint");
    let config = TrainConfig::load(&root().join("configs/paper.toml")).expect("paper config");
    let device = config.sac.backend.device();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let policies = [0, 1].map(|_| {
        PolicyInference::new(
            &PolicyNetwork::init(&config.sac, &device, &mut rng),
            device.clone(),
        )
    });
    let paper = dir.join("paper");
    export_policies(
        [&policies[0], &policies[1]],
        &config,
        "random init",
        &paper,
        &ExportOptions::default(),
    )
    .expect("export paper-size policies");
    [("default", default), ("paper", paper)]
}

/// A closed loop: joints ← joint targets; a new random reachable target pair every 250 cycles.
struct Loop {
    planner: Planner,
    joints: [[f64; 7]; 2],
    targets: [ToolTarget; 2],
    rng: ChaCha8Rng,
    cycle: usize,
}

impl Loop {
    fn new(bundle: &Path) -> Self {
        let planner = Planner::load(bundle).expect("bundle loads");
        let robot = planner.robot();
        let joints = [
            robot.right.limits().middle_rad(),
            robot.left.limits().middle_rad(),
        ];
        let mut l = Self {
            targets: [ToolTarget::new([0.0; 3], [1.0, 0.0, 0.0, 0.0]); 2],
            planner,
            joints,
            rng: ChaCha8Rng::seed_from_u64(1),
            cycle: 0,
        };
        l.new_targets();
        l
    }

    fn new_targets(&mut self) {
        for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
            let arm = self.planner.robot().arm(side);
            let lim = arm.limits();
            let q: [f64; 7] = std::array::from_fn(|j| {
                let (lo, hi) = (lim.lower_rad[j], lim.upper_rad[j]);
                let mid = 0.5 * (lo + hi);
                mid + self.rng.random_range(-0.25..0.25) * (hi - lo)
            });
            self.targets[i] = ToolTarget::from_isometry(&arm.fk(&q).tool);
        }
    }

    fn step(&mut self) {
        let out = self
            .planner
            .step(
                &self.joints[0],
                &self.joints[1],
                &self.targets[0],
                &self.targets[1],
            )
            .expect("planner step");
        self.joints = [out.right.joint_targets_rad, out.left.joint_targets_rad];
        black_box(&out);
        self.cycle += 1;
        if self.cycle.is_multiple_of(250) {
            self.new_targets();
        }
    }
}

fn percentiles(name: &str, bundle: &Path) {
    let mut l = Loop::new(bundle);
    for _ in 0..1_000 {
        l.step();
    }
    let n = 20_000;
    let mut us = Vec::with_capacity(n);
    for _ in 0..n {
        let t = Instant::now();
        l.step();
        us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let mean = us.iter().sum::<f64>() / n as f64;
    us.sort_by(f64::total_cmp);
    let p = |q: f64| us[((n - 1) as f64 * q).round() as usize];
    eprintln!(
        "planner/step/{name}: {n} calls: mean {mean:.1} µs, p50 {:.1}, p99 {:.1}, p99.9 {:.1}, max {:.1} µs",
        p(0.5),
        p(0.99),
        p(0.999),
        us[n - 1]
    );
}

fn planner_step(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("dual-arm-planner-bench-{}", std::process::id()));
    let sizes = bundles(&dir);
    for (name, bundle) in &sizes {
        percentiles(name, bundle);
    }
    let mut group = c.benchmark_group("planner/step");
    for (name, bundle) in &sizes {
        let mut l = Loop::new(bundle);
        group.bench_function(*name, |b| b.iter(|| l.step()));
    }
    group.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, planner_step);
criterion_main!(benches);
