//! `export`: a training checkpoint → a self-contained deployment bundle, written atomically.
//!
//! Layout of the bundle directory:
//! - `manifest.json` — see [`Manifest`];
//! - `right.safetensors`, `left.safetensors` — each arm's policy weights (see `weights`);
//! - `right.onnx`, `left.onnx` — with `--onnx`: observation → tanh(mean) as ONNX graphs;
//! - `robot.urdf` — byte copy of the URDF the policies were trained with;
//! - `role_map.toml` — the role map, its `urdf` key pointing at `robot.urdf`;
//! - `config.toml` — the training config (human-readable copy of `manifest.training_config`,
//!   `robot.role_map = "role_map.toml"`, so `train --config BUNDLE/config.toml` works).

use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};

use dual_arm_env::DualArmRobot;
use dual_arm_env::observation::ObservationSpec;

use super::error::io;
use super::manifest::{
    ActionSection, ArmFiles, BUNDLE_FORMAT, BUNDLE_VERSION, MANIFEST_FILE, Manifest,
    ObservationSection, PolicySection, RobotSection, Tolerances, config_sha256, sha256_hex,
    utc_now_rfc3339,
};
use super::weights::{layer_shapes, to_safetensors};
use super::{DeployError, onnx};
use crate::evaluate::EvalError;
use crate::sac::{LayerWeights, PolicyInference, PolicyNetwork};
use crate::train::TrainConfig;

use crate::robot_files::robot_files;
/// The URDF and role map copies' names in a bundle.
pub use crate::robot_files::{ROLE_MAP_FILE, URDF_FILE};
/// The training config copy's name in a bundle.
pub const CONFIG_FILE: &str = "config.toml";
/// Action entries in order.
pub const ACTION_LAYOUT: [&str; 8] = [
    "dp_x", "dp_y", "dp_z", "dq_w", "dq_x", "dq_y", "dq_z", "dphi",
];

/// What `export` writes besides the always-present files.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ExportOptions {
    /// Also write `right.onnx` and `left.onnx` (default: false).
    pub onnx: bool,
}

fn checkpoint_err(path: &Path, message: impl Into<String>) -> DeployError {
    DeployError::Checkpoint {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Exports a training checkpoint (a run directory of `train`, whose `average/` policy it takes
/// where there is one, or an agent folder such as its `checkpoint/`) to the bundle directory
/// `out` (replaced atomically if it is an older bundle).
pub fn export_checkpoint(
    checkpoint: &Path,
    out: &Path,
    options: &ExportOptions,
) -> Result<Manifest, DeployError> {
    let dir = crate::evaluate::resolve_checkpoint(checkpoint).map_err(|e| match e {
        EvalError::Checkpoint { path, message } => DeployError::Checkpoint { path, message },
        other => checkpoint_err(checkpoint, other.to_string()),
    })?;
    let config = TrainConfig::load(&dir.join("config.toml"))?;
    let load = |side: &str| PolicyInference::load(dir.join(side), &config.sac);
    let (right, left) = (load("right")?, load("left")?);
    export_policies(
        [&right, &left],
        &config,
        &dir.display().to_string(),
        out,
        options,
    )
}

/// Exports two policies (right, left) with the config they were trained with; `source` is
/// recorded as `source_checkpoint`.
pub fn export_policies(
    policies: [&PolicyInference; 2],
    config: &TrainConfig,
    source: &str,
    out: &Path,
    options: &ExportOptions,
) -> Result<Manifest, DeployError> {
    let role_map_path = &config.robot.role_map;
    // A robot that does not load is named as such; reading or rewriting its files is I/O.
    let robot = DualArmRobot::load(role_map_path).map_err(|e| DeployError::Robot {
        path: role_map_path.clone(),
        source: Box::new(e),
    })?;
    let (urdf, role_map) =
        robot_files(role_map_path, "bundle").map_err(|e| checkpoint_err(&e.path, e.message))?;

    let spec = ObservationSpec::new(config.env.observation);
    let sizes = PolicyNetwork::mlp_config(&config.sac).layer_sizes();
    let layers: Vec<Vec<LayerWeights>> = policies
        .iter()
        .zip(["right", "left"])
        .map(|(p, side)| {
            let w = p.policy().mlp.to_weights();
            let got: Vec<_> = w.iter().map(|l| (l.d_input, l.d_output)).collect();
            if got != sizes {
                return Err(checkpoint_err(
                    Path::new(source),
                    format!(
                        "{side} policy has layers {got:?}, the config's sac section gives {sizes:?}"
                    ),
                ));
            }
            Ok(w)
        })
        .collect::<Result<_, _>>()?;
    if spec.dim() != config.sac.obs_dim {
        return Err(checkpoint_err(
            Path::new(source),
            format!(
                "sac.obs_dim = {} but env.observation gives {}",
                config.sac.obs_dim,
                spec.dim()
            ),
        ));
    }

    let mut training_config = config.clone();
    training_config.robot.role_map = PathBuf::from(ROLE_MAP_FILE);
    let c = &config.env;
    let mut files: Vec<(String, Vec<u8>)> = vec![
        (URDF_FILE.into(), urdf.clone()),
        (ROLE_MAP_FILE.into(), role_map.clone().into_bytes()),
        (CONFIG_FILE.into(), training_config.to_toml().into_bytes()),
    ];
    let mut arm_files = Vec::new();
    for (side, layers) in ["right", "left"].into_iter().zip(&layers) {
        let name = format!("{side}.safetensors");
        let metadata = HashMap::from([
            ("format".to_string(), "dual-arm-sac/policy".to_string()),
            ("arm".to_string(), side.to_string()),
            (
                "layout".to_string(),
                "layers.{k}.weight [d_input, d_output] row-major, y = x·W + b; leaky-ReLU hidden \
                 layers; output = [mean (action_dim) | log_std (action_dim)]"
                    .to_string(),
            ),
            (
                "leaky_relu_slope".to_string(),
                config.sac.leaky_relu_slope.to_string(),
            ),
        ]);
        let bytes = to_safetensors(layers, metadata, &out.join(&name))?;
        let weights_sha256 = sha256_hex(&bytes);
        files.push((name.clone(), bytes));
        let (onnx_name, onnx_sha256) = if options.onnx {
            let name = format!("{side}.onnx");
            let bytes = onnx::policy_model(
                layers,
                config.sac.leaky_relu_slope,
                config.sac.action_dim,
                &format!("dual-arm-sac {side} policy"),
            );
            let hash = sha256_hex(&bytes);
            files.push((name.clone(), bytes));
            (Some(name), Some(hash))
        } else {
            (None, None)
        };
        arm_files.push(ArmFiles {
            weights: name,
            weights_sha256,
            onnx: onnx_name,
            onnx_sha256,
        });
    }
    let [right_files, left_files]: [ArmFiles; 2] = arm_files.try_into().expect("two arms");

    let manifest = Manifest {
        format: BUNDLE_FORMAT.into(),
        format_version: BUNDLE_VERSION,
        crate_name: env!("CARGO_PKG_NAME").into(),
        crate_version: env!("CARGO_PKG_VERSION").into(),
        created_utc: utc_now_rfc3339(),
        source_checkpoint: source.into(),
        robot: RobotSection {
            name: robot.name.clone(),
            urdf: URDF_FILE.into(),
            urdf_sha256: sha256_hex(&urdf),
            role_map: ROLE_MAP_FILE.into(),
            role_map_sha256: sha256_hex(role_map.as_bytes()),
        },
        observation: ObservationSection {
            dim: spec.dim(),
            groups: spec.groups,
            slots: spec.slots.clone(),
        },
        action: ActionSection {
            dim: config.sac.action_dim,
            layout: ACTION_LAYOUT.map(String::from).to_vec(),
            pos_scale_m: c.action_pos_scale_m,
            quat_scale: c.action_quat_scale,
            arm_angle_scale: c.action_arm_angle_scale,
            max_joint_speed_rad_s: c.max_joint_speed_rad_s,
            joint_speed_weights: c.joint_speed_weights,
        },
        cycle_s: c.cycle_s,
        tolerances: Tolerances {
            pos_m: c.curriculum.pos_tolerance_final_m,
            quat: c.curriculum.quat_tolerance_final,
        },
        policy: PolicySection {
            description: "per arm: observation → hidden leaky-ReLU layers → [mean | log_std]; the \
                          deployed action is tanh(mean) (deterministic)"
                .into(),
            leaky_relu_slope: config.sac.leaky_relu_slope,
            log_std_min: config.sac.log_std_min,
            log_std_max: config.sac.log_std_max,
            layers: layer_shapes(&sizes),
            right: right_files,
            left: left_files,
        },
        training_config_sha256: config_sha256(&training_config),
        training_config,
    };
    files.push((MANIFEST_FILE.into(), manifest.to_json().into_bytes()));
    write_bundle_atomically(out, &files)?;
    Ok(manifest)
}

/// Writes `files` into a fresh sibling directory, then swaps it in by rename, so `out` holds
/// either the old or the new complete bundle and nothing is left behind on error. An existing
/// `out` that is not a bundle (non-empty, no manifest) is refused rather than replaced.
fn write_bundle_atomically(out: &Path, files: &[(String, Vec<u8>)]) -> Result<(), DeployError> {
    if out.exists() {
        let is_empty_dir = out.is_dir() && fs::read_dir(out).map_err(io(out))?.next().is_none();
        if !is_empty_dir && !out.join(MANIFEST_FILE).is_file() {
            return Err(DeployError::Io {
                path: out.to_path_buf(),
                source: std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    "exists and is not a bundle (no manifest.json); refusing to replace it",
                ),
            });
        }
    }
    crate::durable::replace_dir(
        out,
        |tmp| {
            files.iter().try_for_each(|(file, bytes)| {
                let path = tmp.join(file);
                fs::write(&path, bytes).map_err(io(&path))
            })
        },
        |path, e| io(path)(e),
    )
}
