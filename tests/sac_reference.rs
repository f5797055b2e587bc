//! SAC-v1 losses, gradients and three consecutive full updates (every parameter and both Adam
//! moments after each) against the independent PyTorch reference
//! (`tests/reference/sac_reference.py`, float64), on both backends.
//!
//! Tolerance: |rust − reference| ≤ 1e-5 · |reference| + 1e-6 (the 1e-6 absolute floor covers
//! values near zero, where f32 rounding of the Rust side dominates any relative measure). Adam's
//! second moment v is compared as √v, which has the gradient's units like m, so that the same
//! floor means the same for both moments (v itself is ~1e-3·g², far below any floor).

use burn::module::Param;
use burn::nn::Linear;
use burn::prelude::*;
use dual_arm_sac::sac::losses::{BatchTensors, LossNetworks, alpha_loss_and_grad, sac_v1_losses};
use dual_arm_sac::sac::scalar_adam::ScalarAdam;
use dual_arm_sac::sac::{
    Agent, AgentWeights, AlphaConfig, AlphaMode, Backend, LayerWeights, Mlp, MlpAdam, Moments,
    NetworkShape, PolicyNetwork, ReplayBatch, SacConfig, SoftQNetwork, UpdateStats, ValueNetwork,
};
use serde::Deserialize;

const REL: f64 = 1e-5;
const ABS: f64 = 1e-6;

#[derive(Deserialize)]
struct FixtureConfig {
    obs_dim: usize,
    action_dim: usize,
    width: usize,
    policy_layers: usize,
    qv_layers: usize,
    leaky_relu_slope: f64,
    log_std_min: f32,
    log_std_max: f32,
    gamma: f32,
    tau: f32,
    lr: f64,
    adam_epsilon: f32,
}

#[derive(Deserialize, Clone)]
struct Layer {
    d_input: usize,
    d_output: usize,
    weight: Vec<f64>,
    bias: Vec<f64>,
}

#[derive(Deserialize)]
struct Grad {
    weight: Vec<f64>,
    bias: Vec<f64>,
}

#[derive(Deserialize)]
struct Nets<T> {
    policy: Vec<T>,
    q1: Vec<T>,
    q2: Vec<T>,
    v: Vec<T>,
}

#[derive(Deserialize)]
struct AllNets {
    policy: Vec<Layer>,
    q1: Vec<Layer>,
    q2: Vec<Layer>,
    v: Vec<Layer>,
    v_target: Vec<Layer>,
}

/// Adam's moments of one parameter tensor (PyTorch's `exp_avg`, `exp_avg_sq`).
#[derive(Deserialize)]
struct MomentsRef {
    m: Vec<f64>,
    v: Vec<f64>,
}

#[derive(Deserialize)]
struct LayerMoments {
    weight: MomentsRef,
    bias: MomentsRef,
}

#[derive(Deserialize)]
struct ScalarMoments {
    m: f64,
    v: f64,
}

/// What one update measured (losses before its step).
#[derive(Deserialize)]
struct Stats {
    v_loss: f64,
    q1_loss: f64,
    q2_loss: f64,
    policy_loss: f64,
    mean_q: f64,
    entropy: f64,
    alpha_loss: f64,
    alpha: f64,
}

/// The state after one update.
#[derive(Deserialize)]
struct After {
    stats: Stats,
    nets: AllNets,
    adam: Nets<LayerMoments>,
    log_alpha: f64,
    /// Present when α is tuned.
    alpha_adam: Option<ScalarMoments>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    alpha_mode: String,
    alpha_initial: f32,
    target_entropy: f32,
    v_loss: f64,
    q1_loss: f64,
    q2_loss: f64,
    policy_loss: f64,
    log_prob: Vec<f64>,
    alpha_loss: f64,
    alpha_grad: f64,
    grads: Nets<Grad>,
    /// After each consecutive update from `weights`, update t on `steps[t]`.
    updates: Vec<After>,
}

/// One update's batch and noise ε.
#[derive(Deserialize)]
struct Step {
    batch: ReplayBatch,
    eps: Vec<f32>,
}

#[derive(Deserialize)]
struct Fixture {
    config: FixtureConfig,
    weights: AllNets,
    steps: Vec<Step>,
    cases: Vec<Case>,
}

fn fixture() -> Fixture {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/reference/sac_v1_fixture.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect("fixture exists"))
        .expect("fixture parses")
}

fn config(f: &FixtureConfig, case: &Case, backend: Backend) -> SacConfig {
    let shape = |hidden_layers| NetworkShape {
        hidden_width: f.width,
        hidden_layers,
    };
    SacConfig {
        obs_dim: f.obs_dim,
        action_dim: f.action_dim,
        policy: shape(f.policy_layers),
        q: shape(f.qv_layers),
        v: shape(f.qv_layers),
        leaky_relu_slope: f.leaky_relu_slope,
        log_std_min: f.log_std_min,
        log_std_max: f.log_std_max,
        gamma: f.gamma,
        tau: f.tau,
        lr_policy: f.lr,
        lr_q: f.lr,
        lr_v: f.lr,
        adam_epsilon: f.adam_epsilon,
        batch_size: 7,
        alpha: AlphaConfig {
            mode: if case.alpha_mode == "tuned" {
                AlphaMode::Tuned
            } else {
                AlphaMode::Fixed
            },
            initial: case.alpha_initial,
            target_entropy: case.target_entropy,
            lr: f.lr,
        },
        replay_capacity: 16,
        n_buffers: 1,
        backend,
    }
}

fn layers(ls: &[Layer]) -> Vec<LayerWeights> {
    ls.iter()
        .map(|l| LayerWeights {
            d_input: l.d_input,
            d_output: l.d_output,
            // The fixture's inputs are f32 values, so this cast is exact.
            weight: l.weight.iter().map(|&x| x as f32).collect(),
            bias: l.bias.iter().map(|&x| x as f32).collect(),
        })
        .collect()
}

fn assert_close(what: &str, rust: f64, reference: f64) {
    let err = (rust - reference).abs();
    assert!(
        err <= REL * reference.abs() + ABS,
        "{what}: rust {rust} vs reference {reference} (error {err:e})"
    );
}

fn assert_all_close(what: &str, rust: &[f32], reference: &[f64]) {
    assert_eq!(rust.len(), reference.len(), "{what}: length");
    for (i, (r, e)) in rust.iter().zip(reference).enumerate() {
        assert_close(&format!("{what}[{i}]"), *r as f64, *e);
    }
}

fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().unwrap()
}

fn check_grads(what: &str, mlp: &Mlp, grads: &burn::tensor::Gradients, expected: &[Grad]) {
    let linears: Vec<&Linear> = mlp.layers().collect();
    assert_eq!(linears.len(), expected.len(), "{what}: layer count");
    for (k, (l, e)) in linears.iter().zip(expected).enumerate() {
        let gw = param_grad(&l.weight, grads, what);
        let gb = param_grad(l.bias.as_ref().unwrap(), grads, what);
        assert_all_close(&format!("{what} layer {k} weight grad"), &gw, &e.weight);
        assert_all_close(&format!("{what} layer {k} bias grad"), &gb, &e.bias);
    }
}

fn param_grad<const D: usize>(
    p: &Param<Tensor<D>>,
    grads: &burn::tensor::Gradients,
    what: &str,
) -> Vec<f32> {
    host(
        p.val()
            .grad(grads)
            .unwrap_or_else(|| panic!("{what}: missing gradient")),
    )
}

fn losses_and_gradients_match(backend: Backend) {
    let f = fixture();
    for case in &f.cases {
        let cfg = config(&f.config, case, backend);
        let plain = backend.device();
        let ad = plain.clone().autodiff();
        let slope = cfg.leaky_relu_slope;
        let policy = PolicyNetwork::new(
            Mlp::from_weights(&layers(&f.weights.policy), slope, &ad),
            &cfg,
        );
        let q1 = SoftQNetwork {
            mlp: Mlp::from_weights(&layers(&f.weights.q1), slope, &ad),
        };
        let q2 = SoftQNetwork {
            mlp: Mlp::from_weights(&layers(&f.weights.q2), slope, &ad),
        };
        let v = ValueNetwork {
            mlp: Mlp::from_weights(&layers(&f.weights.v), slope, &ad),
        };
        let v_target = ValueNetwork {
            mlp: Mlp::from_weights(&layers(&f.weights.v_target), slope, &plain),
        };
        let first = &f.steps[0];
        let batch = BatchTensors::from_batch(&first.batch, cfg.obs_dim, cfg.action_dim, &plain);
        let eps = Tensor::<2>::from_data(
            TensorData::new(first.eps.clone(), [first.batch.len, cfg.action_dim]),
            &plain,
        );
        let nets = LossNetworks {
            policy: &policy,
            q1: &q1,
            q2: &q2,
            v: &v,
            v_target: &v_target,
        };
        let losses = sac_v1_losses(nets, &batch, eps, cfg.alpha.initial, cfg.gamma);
        let name = format!("{backend:?}/{}", case.name);
        let scalar = |t: &Tensor<1>| host(t.clone().detach().inner())[0] as f64;
        assert_close(&format!("{name} J_V"), scalar(&losses.v_loss), case.v_loss);
        assert_close(
            &format!("{name} J_Q1"),
            scalar(&losses.q1_loss),
            case.q1_loss,
        );
        assert_close(
            &format!("{name} J_Q2"),
            scalar(&losses.q2_loss),
            case.q2_loss,
        );
        assert_close(
            &format!("{name} J_pi"),
            scalar(&losses.policy_loss),
            case.policy_loss,
        );
        let log_prob = host(losses.log_prob.clone().inner());
        assert_all_close(&format!("{name} log_pi"), &log_prob, &case.log_prob);
        let mean_log_prob = log_prob.iter().sum::<f32>() / log_prob.len() as f32;
        let (alpha_loss, alpha_grad) = alpha_loss_and_grad(
            cfg.alpha.initial.ln(),
            mean_log_prob,
            cfg.alpha.target_entropy,
        );
        assert_close(
            &format!("{name} dJ_alpha/dlog_alpha"),
            alpha_grad as f64,
            case.alpha_grad,
        );
        if case.alpha_mode == "tuned" {
            assert_close(
                &format!("{name} J_alpha"),
                alpha_loss as f64,
                case.alpha_loss,
            );
        }

        let grads = losses.total().backward();
        check_grads(
            &format!("{name} policy"),
            &policy.mlp,
            &grads,
            &case.grads.policy,
        );
        check_grads(&format!("{name} q1"), &q1.mlp, &grads, &case.grads.q1);
        check_grads(&format!("{name} q2"), &q2.mlp, &grads, &case.grads.q2);
        check_grads(&format!("{name} v"), &v.mlp, &grads, &case.grads.v);
    }
}

#[test]
fn losses_log_prob_and_gradients_match_reference_on_flex() {
    losses_and_gradients_match(Backend::Flex);
}

#[test]
fn losses_log_prob_and_gradients_match_reference_on_ndarray() {
    losses_and_gradients_match(Backend::Ndarray);
}

fn assert_moments_close(what: &str, rust: &Moments, reference: &MomentsRef) {
    assert_all_close(&format!("{what} m"), &rust.m, &reference.m);
    let sqrt = |v: &[f64]| v.iter().map(|x| x.sqrt()).collect::<Vec<_>>();
    let rust_v: Vec<f64> = rust.v.iter().map(|&x| f64::from(x)).collect();
    assert_eq!(rust_v.len(), reference.v.len(), "{what} v: length");
    for (i, (r, e)) in sqrt(&rust_v).iter().zip(sqrt(&reference.v)).enumerate() {
        assert_close(&format!("{what} √v[{i}]"), *r, e);
    }
}

fn check_adam(what: &str, adam: &MlpAdam, steps: u64, expected: &[LayerMoments]) {
    assert_eq!(adam.steps, steps, "{what}: Adam steps");
    assert_eq!(adam.layers.len(), expected.len(), "{what}: layer count");
    for (k, ([w, b], e)) in adam.layers.iter().zip(expected).enumerate() {
        assert_moments_close(&format!("{what} layer {k} weight"), w, &e.weight);
        assert_moments_close(&format!("{what} layer {k} bias"), b, &e.bias);
    }
}

fn check_stats(what: &str, stats: &UpdateStats, expected: &Stats) {
    for (name, rust, reference) in [
        ("v_loss", stats.v_loss, expected.v_loss),
        ("q1_loss", stats.q1_loss, expected.q1_loss),
        ("q2_loss", stats.q2_loss, expected.q2_loss),
        ("policy_loss", stats.policy_loss, expected.policy_loss),
        ("mean_q", stats.mean_q, expected.mean_q),
        ("entropy", stats.entropy, expected.entropy),
        ("alpha_loss", stats.alpha_loss, expected.alpha_loss),
        ("alpha", stats.alpha, expected.alpha),
    ] {
        assert_close(&format!("{what} {name}"), rust as f64, reference);
    }
}

/// log α's Adam state, read back from a saved checkpoint (the agent keeps it private).
fn alpha_adam(agent: &Agent, what: &str) -> ScalarAdam {
    #[derive(Deserialize)]
    struct Manifest {
        alpha_adam: ScalarAdam,
    }
    let dir = std::env::temp_dir().join(format!(
        "dual-arm-sac-reference-{}-{}",
        std::process::id(),
        what.replace(['/', ' '], "-")
    ));
    agent.save(&dir).unwrap();
    let text = std::fs::read_to_string(dir.join("agent.json")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    serde_json::from_str::<Manifest>(&text).unwrap().alpha_adam
}

fn consecutive_updates_match(backend: Backend) {
    let f = fixture();
    let mut tuned_updates = 0;
    for case in &f.cases {
        let cfg = config(&f.config, case, backend);
        let weights = AgentWeights {
            policy: layers(&f.weights.policy),
            q1: layers(&f.weights.q1),
            q2: layers(&f.weights.q2),
            v: layers(&f.weights.v),
            v_target: layers(&f.weights.v_target),
        };
        let mut agent = Agent::from_weights(cfg, &weights).unwrap();
        for (t, (step, expected)) in f.steps.iter().zip(&case.updates).enumerate() {
            let stats = agent.update_on(&step.batch, &step.eps, 0).unwrap();
            let name = format!("{backend:?}/{} update {}", case.name, t + 1);
            assert_eq!(stats.updates, t as u64 + 1, "{name}");
            check_stats(&name, &stats, &expected.stats);
            assert_close(
                &format!("{name} log_alpha"),
                agent.alpha().ln() as f64,
                expected.log_alpha,
            );
            let after = agent.weights();
            let nets = &expected.nets;
            for (net, got, want) in [
                ("policy", &after.policy, &nets.policy),
                ("q1", &after.q1, &nets.q1),
                ("q2", &after.q2, &nets.q2),
                ("v", &after.v, &nets.v),
                ("v_target", &after.v_target, &nets.v_target),
            ] {
                assert_eq!(got.len(), want.len(), "{name} {net}: layer count");
                for (k, (g, w)) in got.iter().zip(want).enumerate() {
                    assert_all_close(
                        &format!("{name} {net} layer {k} weight"),
                        &g.weight,
                        &w.weight,
                    );
                    assert_all_close(&format!("{name} {net} layer {k} bias"), &g.bias, &w.bias);
                }
            }
            let opt = agent.optimizers();
            let steps = t as u64 + 1;
            let adam = &expected.adam;
            check_adam(
                &format!("{name} policy Adam"),
                &opt.policy,
                steps,
                &adam.policy,
            );
            check_adam(&format!("{name} q1 Adam"), &opt.q1, steps, &adam.q1);
            check_adam(&format!("{name} q2 Adam"), &opt.q2, steps, &adam.q2);
            check_adam(&format!("{name} v Adam"), &opt.v, steps, &adam.v);
            let alpha = alpha_adam(&agent, &name);
            match &expected.alpha_adam {
                Some(e) => {
                    assert_eq!(alpha.steps, steps, "{name}: log α Adam steps");
                    assert_close(&format!("{name} log α Adam m"), alpha.moment_1, e.m);
                    assert_close(
                        &format!("{name} log α Adam √v"),
                        alpha.moment_2.sqrt(),
                        e.v.sqrt(),
                    );
                }
                None => assert_eq!(alpha.steps, 0, "{name}: fixed α has no Adam step"),
            }
        }
        if case.alpha_mode == "tuned" {
            tuned_updates = case.updates.len();
        }
    }
    // From zero moments one Adam step is lr·g/(|g| + ε) whatever β1, β2 and the bias correction
    // are; only later steps see them.
    assert!(
        tuned_updates >= 3,
        "{tuned_updates} consecutive updates in the fixture"
    );
}

#[test]
fn three_updates_adam_moments_and_polyak_match_reference_on_flex() {
    consecutive_updates_match(Backend::Flex);
}

#[test]
fn three_updates_adam_moments_and_polyak_match_reference_on_ndarray() {
    consecutive_updates_match(Backend::Ndarray);
}
