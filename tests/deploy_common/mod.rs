//! Helpers shared by the `deploy_*` tests: scratch folders, the shipped checkpoint, bundles.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use dual_arm_sac::deploy::{ExportOptions, export_checkpoint};
use dual_arm_sac::evaluate::resolve_checkpoint;
use dual_arm_sac::sac::PolicyInference;
use dual_arm_sac::train::TrainConfig;
use rand::Rng;

/// The shipped default-config run.
pub fn shipped_checkpoint() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("checkpoints/default-cpu")
}

/// A fresh, empty scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dual-arm-deploy-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Exports the shipped checkpoint to `dir/bundle`.
pub fn shipped_bundle(dir: &Path, onnx: bool) -> PathBuf {
    let out = dir.join("bundle");
    export_checkpoint(&shipped_checkpoint(), &out, &ExportOptions { onnx }).expect("export");
    out
}

/// The shipped run's config and both policies (right, left) as the training side loads them.
pub fn shipped_policies() -> (TrainConfig, [PolicyInference; 2]) {
    let dir = resolve_checkpoint(&shipped_checkpoint()).unwrap();
    let config = TrainConfig::load(&dir.join("config.toml")).unwrap();
    let load = |side: &str| PolicyInference::load(dir.join(side), &config.sac).unwrap();
    let policies = [load("right"), load("left")];
    (config, policies)
}

/// `n` observations of `dim` values, uniform in [−2, 2] (beyond every slot's documented bounds).
pub fn random_observations(rng: &mut impl Rng, n: usize, dim: usize) -> Vec<f32> {
    (0..n * dim).map(|_| rng.random_range(-2.0..2.0)).collect()
}
