//! The deployment bundle and `Planner`: the native policy equals the Burn policy, the bundle is
//! complete and readable by a plain safetensors reader, and `Planner::step` gives the joint
//! targets the training-side policy + environment give on the same state.

mod deploy_common;

use std::sync::Arc;

use deploy_common::{
    random_observations, scratch, shipped_bundle, shipped_checkpoint, shipped_policies,
};
use dual_arm_env::config::{EnvConfig, Scenario};
use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::DualArmEnv;
use dual_arm_env::observation::ObservationSpec;
use dual_arm_env::sampler::TaskSampler;
use dual_arm_env::task::Task;
use dual_arm_env::vec_env::env_seed;
use dual_arm_env::{ArmSide, DualArmRobot};
use dual_arm_sac::deploy::manifest::{config_sha256, sha256_hex};
use dual_arm_sac::deploy::{
    BUNDLE_FORMAT, BUNDLE_VERSION, ExportOptions, Manifest, NativePolicy, Planner, ToolTarget,
    export_checkpoint,
};
use dual_arm_sac::evaluate::{
    PlannerKind, SacPlanner, TaskListSpec, evaluate_scenario, resolve_checkpoint,
};
use dual_arm_sac::sac::{LayerWeights, PolicyInference, PolicyNetwork, SacConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Action agreement of two f32 forward passes. Not 1e-6: sums of 256 products rounded in a
/// different order, and the rounding grows with the weights. Measured, each pass against the
/// exact (f64) value of the same f32 weights: up to 4e-6 on the first shipped policy, 1.4e-5 on
/// the second, 3.9e-5 on the current one (380 000 updates at lr 1e-3), Burn and native as far from
/// the exact value as from each other.
const TOLERANCE: f64 = 1e-4;

fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

/// tanh(mean) in f64 from the f32 weights: the exact value both f32 implementations round.
fn reference_f64(layers: &[LayerWeights], slope: f64, obs: &[f32], action_dim: usize) -> Vec<f64> {
    let mut x: Vec<f64> = obs.iter().map(|&v| f64::from(v)).collect();
    for (k, l) in layers.iter().enumerate() {
        let last = k + 1 == layers.len();
        let mut y: Vec<f64> = l.bias.iter().map(|&b| f64::from(b)).collect();
        for (xi, row) in x.iter().zip(l.weight.chunks_exact(l.d_output)) {
            for (o, w) in y.iter_mut().zip(row) {
                *o += xi * f64::from(*w);
            }
        }
        if !last {
            y.iter_mut().for_each(|v| *v = v.max(slope * *v));
        }
        x = y;
    }
    x[..action_dim].iter().map(|m| m.tanh()).collect()
}

/// Largest differences over `n` random observations: (native − Burn, native − f64, Burn − f64).
fn native_vs_burn(policy: &PolicyInference, slope: f64, n: usize, seed: u64) -> [f64; 3] {
    let mut native = NativePolicy::from_inference(policy, slope);
    let layers = policy.policy().mlp.to_weights();
    let (d, a) = (policy.obs_dim(), policy.action_dim());
    let obs = random_observations(&mut ChaCha8Rng::seed_from_u64(seed), n, d);
    let mut burn = vec![0.0f32; n * a];
    policy.mean_action_into(&obs, n, &mut burn);
    let mut ours = vec![0.0f32; n * a];
    let mut worst = [0.0f64; 3];
    for ((o, act), theirs) in obs
        .chunks_exact(d)
        .zip(ours.chunks_exact_mut(a))
        .zip(burn.chunks_exact(a))
    {
        native.mean_action_into(o, act);
        let exact = reference_f64(&layers, slope, o, a);
        for ((x, y), z) in act.iter().zip(theirs).zip(&exact) {
            let (x, y) = (f64::from(*x), f64::from(*y));
            worst[0] = worst[0].max((x - y).abs());
            worst[1] = worst[1].max((x - z).abs());
            worst[2] = worst[2].max((y - z).abs());
        }
    }
    worst
}

#[test]
fn the_native_policy_matches_the_burn_policy_for_default_and_paper_networks() {
    let (config, policies) = shipped_policies();
    for (p, seed) in policies.iter().zip([1, 2]) {
        let diff = native_vs_burn(p, config.sac.leaky_relu_slope, 500, seed);
        eprintln!(
            "default nets (shipped): max |native − burn|, |native − f64|, |burn − f64| = {diff:?}"
        );
        assert!(
            diff.iter().all(|d| *d <= TOLERANCE),
            "shipped policy: {diff:?}"
        );
    }
    let paper = SacConfig::paper();
    let device = paper.backend.device();
    let net = PolicyNetwork::init(&paper, &device, &mut ChaCha8Rng::seed_from_u64(7));
    let policy = PolicyInference::new(&net, device);
    let diff = native_vs_burn(&policy, paper.leaky_relu_slope, 200, 3);
    eprintln!(
        "paper nets (random init): max |native − burn|, |native − f64|, |burn − f64| = {diff:?}"
    );
    assert!(
        diff.iter().all(|d| *d <= TOLERANCE),
        "paper policy: {diff:?}"
    );
}

#[test]
fn the_bundle_is_complete_and_its_weights_read_with_a_plain_safetensors_reader() {
    let dir = scratch("complete");
    let bundle = shipped_bundle(&dir, true);
    let (config, policies) = shipped_policies();
    let manifest = Manifest::read(&bundle.join("manifest.json")).unwrap();
    assert_eq!(manifest.format, BUNDLE_FORMAT);
    assert_eq!(manifest.format_version, BUNDLE_VERSION);
    assert_eq!(manifest.crate_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(manifest.robot.name, "dual_arm_srs");
    assert_eq!(manifest.cycle_s, 0.008);
    assert_eq!(
        (manifest.tolerances.pos_m, manifest.tolerances.quat),
        (0.01, 0.2)
    );
    assert_eq!(manifest.action.dim, 8);
    assert_eq!(manifest.action.pos_scale_m, 1.0 / 300.0);
    let spec = ObservationSpec::new(config.env.observation);
    // default.toml: Table 3's 55 values without quat_rev's 4.
    assert_eq!(manifest.observation.dim, 51);
    assert_eq!(manifest.observation.slots, spec.slots);
    assert!(manifest.created_utc.ends_with('Z') && manifest.created_utc.len() == 20);
    // The config is the training one, pointing at the bundle's role map.
    assert_eq!(manifest.training_config.sac, config.sac);
    assert_eq!(manifest.training_config.env, config.env);
    assert_eq!(
        manifest.training_config.robot.role_map,
        std::path::Path::new("role_map.toml")
    );
    assert_eq!(
        manifest.training_config_sha256,
        config_sha256(&manifest.training_config)
    );
    // The URDF is a byte copy of the trained-with file.
    let urdf = std::fs::read(bundle.join("robot.urdf")).unwrap();
    let original = std::fs::read(
        &DualArmRobot::load(&config.robot.role_map)
            .unwrap()
            .urdf_path,
    )
    .unwrap();
    assert_eq!(urdf, original);
    assert_eq!(manifest.robot.urdf_sha256, sha256_hex(&original));
    // The role map copy loads on its own, from the bundle.
    let robot = DualArmRobot::load(&bundle.join("role_map.toml")).unwrap();
    assert_eq!(robot.urdf_path.file_name().unwrap(), "robot.urdf");
    // Weights and biases: bitwise the Burn policy's, under the names and shapes the manifest
    // lists (compared as bit patterns: `==` on f32 would let −0.0 pass for 0.0).
    for (side, policy) in ["right", "left"].into_iter().zip(&policies) {
        let bytes = std::fs::read(bundle.join(format!("{side}.safetensors"))).unwrap();
        let file = safetensors::SafeTensors::deserialize(&bytes).unwrap();
        let layers = policy.policy().mlp.to_weights();
        assert_eq!(file.len(), 2 * layers.len());
        assert_eq!(manifest.policy.layers.len(), layers.len());
        let bits = |view: safetensors::tensor::TensorView| -> Vec<u32> {
            assert_eq!(view.dtype(), safetensors::Dtype::F32);
            view.data()
                .chunks_exact(4)
                .map(|b| u32::from_le_bytes(b.try_into().unwrap()))
                .collect()
        };
        let burn_bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (l, shape) in layers.iter().zip(&manifest.policy.layers) {
            let w = file.tensor(&shape.weight).unwrap();
            assert_eq!(w.shape(), [l.d_input, l.d_output]);
            assert_eq!(bits(w), burn_bits(&l.weight), "{side} {}", shape.weight);
            let b = file.tensor(&shape.bias).unwrap();
            assert_eq!(b.shape(), [l.d_output]);
            assert_eq!(bits(b), burn_bits(&l.bias), "{side} {}", shape.bias);
        }
    }
    for f in ["config.toml", "right.onnx", "left.onnx"] {
        assert!(bundle.join(f).is_file(), "{f}");
    }
    // Atomic write: nothing but the bundle next to it.
    let siblings: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(siblings, ["bundle"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Both arms' targets of a task, θ_tar near the drawn target joints as in training.
fn training_targets(task: &Task) -> [ToolTarget; 2] {
    [&task.right, &task.left].map(|t| ToolTarget {
        near_joints_rad: Some(t.target_joints),
        ..ToolTarget::from_isometry(&t.target_tool)
    })
}

#[test]
fn planner_step_gives_the_joint_targets_of_the_training_policy_and_environment() {
    let dir = scratch("equivalence");
    let bundle = shipped_bundle(&dir, false);
    let mut planner = Planner::load(&bundle).unwrap();
    let (config, policies) = shipped_policies();
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map).unwrap());
    let curriculum = Curriculum::final_values(config.env.curriculum);
    // Eq. 25 over the whole joint limits, not the trained ranges.
    let full_ranges = EnvConfig {
        task_joint_ranges_deg: None,
        ..config.env.clone()
    };
    let sampler = TaskSampler::new(&robot, &full_ranges, config.env.scenario).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let mut env = DualArmEnv::new(Arc::clone(&robot), &config.env, 0, 1.0).unwrap();
    let (mut worst_joint, mut worst_action, mut cycles, mut events) = (0.0f64, 0.0f32, 0, 0);
    for _task in 0..4 {
        let task = sampler.sample(&robot, 1.0, &mut rng).unwrap();
        env.start_round(task);
        planner.reset();
        let targets = training_targets(&task);
        for _ in 0..150 {
            let joints = ArmSide::BOTH.map(|s| *env.joints(s));
            // Training side: Burn policy on the env's observation, env step.
            let mut actions = [[0.0f32; 8]; 2];
            for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                policies[i].mean_action_into(env.observation(side), 1, &mut actions[i]);
            }
            let out = planner
                .step(&joints[0], &joints[1], &targets[0], &targets[1])
                .unwrap();
            for (i, side) in ArmSide::BOTH.into_iter().enumerate() {
                assert_eq!(planner.last_observation(side), env.observation(side));
                // An arm that has reached is held by both sides; its policy does not run.
                assert_eq!(out.arm(side).active, !env.reached(side));
                if env.reached(side) {
                    continue;
                }
                let diff = max_abs_diff(&out.arm(side).action, &actions[i]);
                worst_action = worst_action.max(diff);
                assert!(
                    f64::from(diff) <= TOLERANCE,
                    "{side:?} action differs by {diff}"
                );
            }
            let r = env.step(&actions, &curriculum).unwrap();
            for side in ArmSide::BOTH {
                let (ours, theirs) = (out.arm(side), r.arm(side));
                for (a, b) in ours.joint_targets_rad.iter().zip(env.joints(side)) {
                    worst_joint = worst_joint.max((a - b).abs());
                }
                assert_eq!(ours.events, theirs.events, "{side:?} events");
                assert_eq!(ours.reached, env.reached(side));
                for (a, b) in ours.collision_indices.iter().zip(&theirs.collision_indices) {
                    assert!((a - b).abs() <= 1e-6);
                }
                assert!((ours.pos_error_m - theirs.pos_error_m).abs() <= 1e-6);
                events += usize::from(ours.events.any());
            }
            cycles += 1;
            if r.round_ended {
                break;
            }
        }
    }
    eprintln!(
        "{cycles} cycles, {events} arm-cycles with events, max |Δaction| = {worst_action:e}, \
         max |Δjoint target| = {worst_joint:e} rad"
    );
    // The actions agree to f32 rounding (≤ TOLERANCE), which the IK turns into joint targets
    // that agree to ~1e-6 rad (a tool step of 3e-5 × 3.3 mm is 0.1 µm).
    assert!(worst_joint <= 1e-5, "{worst_joint}");
    assert!(cycles >= 400 && events > 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_arm_at_its_target_is_held_and_reported_reached() {
    let dir = scratch("reached");
    let bundle = shipped_bundle(&dir, false);
    let mut planner = Planner::load(&bundle).unwrap();
    let robot = planner.robot().clone();
    let right = robot.right.limits().middle_rad();
    let left = robot.left.limits().middle_rad();
    let at_right = ToolTarget::from_isometry(&robot.right.fk(&right).tool);
    let elsewhere =
        ToolTarget::from_isometry(&robot.left.fk(&[0.3, 0.4, 0.0, 1.2, 0.0, 0.2, 0.0]).tool);
    let out = planner.step(&right, &left, &at_right, &elsewhere).unwrap();
    assert!(out.right.reached && !out.right.active);
    assert_eq!(out.right.joint_targets_rad, right, "held");
    assert_eq!(out.right.action, [0.0; 8]);
    assert!(out.left.active && !out.left.reached);
    assert!(out.left.pos_error_m > 0.01);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn exporting_again_replaces_the_bundle_and_a_foreign_folder_is_refused() {
    let dir = scratch("replace");
    let bundle = shipped_bundle(&dir, true);
    // Again, without ONNX: the old ONNX files are gone (replaced, not merged).
    let options = ExportOptions { onnx: false };
    export_checkpoint(&deploy_common::shipped_checkpoint(), &bundle, &options).unwrap();
    assert!(!bundle.join("right.onnx").exists());
    Planner::load(&bundle).unwrap();
    let foreign = dir.join("notes");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("keep.txt"), "mine").unwrap();
    let err = export_checkpoint(&deploy_common::shipped_checkpoint(), &foreign, &options)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("notes") && err.contains("not a bundle"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(foreign.join("keep.txt")).unwrap(),
        "mine"
    );
    let mut siblings: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    siblings.sort();
    assert_eq!(siblings, ["bundle", "notes"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn planner_held_escape_replays_the_evaluations_held_escape_run() {
    // The evaluation's `sac` with held escape 1 (Burn policies, `HeldEscape` seeded per task)
    // on Table 7 tasks with holds, replayed through `Planner::step` with the same seed: the same
    // random actions at the same cycles give the same joint targets.
    let dir = scratch("held-escape");
    let bundle = shipped_bundle(&dir, false);
    let mut planner = Planner::load(&bundle).unwrap();
    let (config, policies) = shipped_policies();
    let robot = Arc::new(DualArmRobot::load(&config.robot.role_map).unwrap());
    let sac =
        SacPlanner::load(&resolve_checkpoint(&shipped_checkpoint()).unwrap(), &config).unwrap();
    let spec = TaskListSpec {
        // With the sliding safety layer holds are rare; the collision-prone zone has a few
        // (the shipped policy: 4 tasks with a hold in the first 200).
        scenario: Scenario::CollisionProne,
        tasks: 600,
        seed: 0,
        range: 1.0,
        trajectory_tasks: 600,
        held_escape: 1.0,
    };
    let mut env = config.env.clone();
    env.max_steps = 400;
    let results = evaluate_scenario(&robot, &env, spec, &[PlannerKind::Sac], Some(&sac)).unwrap();
    let (mut replayed, mut held_cycles, mut worst) = (0, 0, 0.0f64);
    let (mut escaped, mut followed) = (0, 0);
    // (task, cycle, arm) of the first cycle after a safety-layer hold, for the reached case below.
    let mut first_escape = None;
    for (i, record) in results.records[0].1.iter().enumerate() {
        let trajectory = record.trajectory.as_ref().unwrap();
        let still = trajectory.windows(2).filter(|w| w[0] != w[1]).count() < trajectory.len() - 1;
        if !still || replayed == 8 {
            continue;
        }
        replayed += 1;
        let task = &results.tasks[i];
        let targets = training_targets(task);
        planner.reset();
        planner.set_held_escape(1.0, env_seed(0, i)).unwrap();
        let mut joints = trajectory[0];
        let mut held_before = [false; 2];
        for (cycle, next) in trajectory[1..].iter().enumerate() {
            let out = planner
                .step(&joints[0], &joints[1], &targets[0], &targets[1])
                .unwrap();
            for (k, side) in ArmSide::BOTH.into_iter().enumerate() {
                // The policy's own action on what the planner observed: an arm the safety layer
                // held last cycle acts at random instead (probability 1), any other follows it.
                if out.arm(side).active {
                    let mut mean = [0.0f32; 8];
                    policies[k].mean_action_into(planner.last_observation(side), 1, &mut mean);
                    let diff = f64::from(max_abs_diff(&out.arm(side).action, &mean));
                    if held_before[k] {
                        assert!(diff > 1e-3, "{side:?} held last cycle, not escaped: {diff}");
                        escaped += 1;
                        first_escape.get_or_insert((i, cycle, k));
                    } else {
                        assert!(
                            diff <= TOLERANCE,
                            "{side:?} not held, yet {diff} off the policy"
                        );
                        followed += 1;
                    }
                }
                held_before[k] = out.arm(side).held;
                held_cycles += usize::from(out.arm(side).held);
                for (a, b) in out.arm(side).joint_targets_rad.iter().zip(&next[k]) {
                    worst = worst.max((a - b).abs());
                }
            }
            // Continue from the evaluation's joints, as a robot's encoders would report them.
            joints = *next;
        }
    }
    eprintln!(
        "{replayed} tasks replayed, {held_cycles} held arm-cycles ({escaped} escaped, {followed} \
         followed the policy), max |Δjoint| = {worst:e}"
    );
    assert!(replayed >= 3, "{replayed}");
    assert!(held_cycles >= 20, "{held_cycles}");
    assert!(escaped >= 10 && followed >= 100, "{escaped} / {followed}");

    // An arm held by the safety layer whose target is then where its tool is: reached, so it is
    // held as reached (zero action, joint target = measured joints), not escaped at random.
    let (i, cycle, k) = first_escape.expect("an escape");
    let trajectory = results.records[0].1[i].trajectory.as_ref().unwrap();
    let mut targets = training_targets(&results.tasks[i]);
    planner.reset();
    planner.set_held_escape(1.0, env_seed(0, i)).unwrap();
    for j in &trajectory[..cycle] {
        planner
            .step(&j[0], &j[1], &targets[0], &targets[1])
            .unwrap();
    }
    let joints = trajectory[cycle];
    let side = ArmSide::BOTH[k];
    targets[k] = ToolTarget::from_isometry(&robot.arm(side).fk(&joints[k]).tool);
    let out = planner
        .step(&joints[0], &joints[1], &targets[0], &targets[1])
        .unwrap();
    assert!(out.arm(side).reached && !out.arm(side).active, "{side:?}");
    assert_eq!(out.arm(side).action, [0.0; 8]);
    assert_eq!(out.arm(side).joint_targets_rad, joints[k]);
    // The policies' f32 rounding (≤ TOLERANCE) through the IK; measured up to 2.0e-6 rad.
    assert!(worst <= 1e-5, "{worst}");
    let e = planner.set_held_escape(-0.1, 0).unwrap_err();
    assert!(e.to_string().contains("held_escape"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
