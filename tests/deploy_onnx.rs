//! The exported ONNX graphs run in an independent runtime (tract, pure Rust) and give the Burn
//! policy's deterministic actions tanh(mean) on 1000 random observations: within 1e-4 for the
//! shipped (trained) policies, within 1e-5 for a freshly initialised paper-size policy. The two
//! bounds differ because f32 rounding in another summation order grows with the weights, which
//! training enlarges (`tests/deploy_planner.rs`, `TOLERANCE`).

mod deploy_common;

use std::path::Path;

use deploy_common::{random_observations, scratch, shipped_bundle, shipped_policies};
use dual_arm_sac::deploy::onnx::policy_model;
use dual_arm_sac::sac::{PolicyInference, PolicyNetwork, SacConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tract_onnx::prelude::*;

/// Runs the ONNX file on `[n, obs_dim]` observations with the shapes the file declares
/// (symbolic batch).
fn run_onnx(path: &Path, obs: &[f32], n: usize, obs_dim: usize) -> Vec<f32> {
    let model = tract_onnx::onnx()
        .model_for_path(path)
        .expect("tract parses the ONNX file")
        .into_optimized()
        .expect("tract types the graph")
        .into_runnable()
        .expect("runnable");
    let input = Tensor::from_shape(&[n, obs_dim], obs).unwrap();
    let out = model
        .run(tvec!(input.into()))
        .expect("tract runs the graph");
    assert_eq!(out[0].shape(), [n, 8]);
    let view = out[0].to_plain_array_view::<f32>().unwrap();
    view.iter().copied().collect()
}

fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

fn burn_actions(policy: &PolicyInference, obs: &[f32], n: usize) -> Vec<f32> {
    let mut actions = vec![0.0f32; n * policy.action_dim()];
    policy.mean_action_into(obs, n, &mut actions);
    actions
}

#[test]
fn the_exported_onnx_files_match_the_burn_policies_in_tract() {
    let dir = scratch("onnx");
    let bundle = shipped_bundle(&dir, true);
    let (_, policies) = shipped_policies();
    let n = 1000;
    for (side, policy) in ["right", "left"].into_iter().zip(&policies) {
        let d = policy.obs_dim();
        let obs = random_observations(&mut ChaCha8Rng::seed_from_u64(side.len() as u64), n, d);
        let ours = run_onnx(&bundle.join(format!("{side}.onnx")), &obs, n, d);
        let diff = max_abs_diff(&ours, &burn_actions(policy, &obs, n));
        eprintln!(
            "{side}.onnx (default nets): max |tract − burn| = {diff:e} over {n} observations"
        );
        // f32 rounding in another summation order, the native-policy test's bound (measured
        // 1.3e-5 on an earlier shipped policy, 9.1e-6 on this one, so 1e-5 would be too tight).
        assert!(diff <= 1e-4, "{side}: {diff}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_paper_size_policy_exports_to_onnx_that_matches_burn() {
    let dir = scratch("onnx-paper");
    let paper = SacConfig::paper();
    let device = paper.backend.device();
    let net = PolicyNetwork::init(&paper, &device, &mut ChaCha8Rng::seed_from_u64(9));
    let policy = PolicyInference::new(&net, device);
    let layers = policy.policy().mlp.to_weights();
    let path = dir.join("paper.onnx");
    std::fs::write(
        &path,
        policy_model(&layers, paper.leaky_relu_slope, 8, "paper"),
    )
    .unwrap();
    let n = 1000;
    let obs = random_observations(&mut ChaCha8Rng::seed_from_u64(10), n, paper.obs_dim);
    let ours = run_onnx(&path, &obs, n, paper.obs_dim);
    let diff = max_abs_diff(&ours, &burn_actions(&policy, &obs, n));
    eprintln!("paper.onnx (5 × 512): max |tract − burn| = {diff:e} over {n} observations");
    assert!(diff <= 1e-5, "{diff}");
    std::fs::remove_dir_all(&dir).unwrap();
}
