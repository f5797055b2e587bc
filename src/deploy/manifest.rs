//! `manifest.json` of a bundle: what the policies expect (observation layout, action scales,
//! cycle, tolerances, network shapes), which files belong to it (with sha256 hashes) and where it
//! came from (training config and its hash, crate version, creation time).

use std::path::Path;

use dual_arm_env::config::ObservationGroups;
use dual_arm_env::observation::ObsSlot;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::DeployError;
use super::weights::LayerShape;
use crate::train::TrainConfig;

/// `format` of every bundle manifest.
pub const BUNDLE_FORMAT: &str = "dual-arm-sac/bundle";
/// The manifest version this build writes and reads.
pub const BUNDLE_VERSION: u32 = 1;
/// The manifest's file name in a bundle.
pub const MANIFEST_FILE: &str = "manifest.json";

/// The whole manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always [`BUNDLE_FORMAT`].
    pub format: String,
    /// [`BUNDLE_VERSION`] when written by this build.
    pub format_version: u32,
    /// `dual-arm-sac`.
    pub crate_name: String,
    /// Version of the crate that wrote the bundle.
    pub crate_version: String,
    /// Creation time, UTC, RFC 3339 (`2025-01-31T12:00:00Z`).
    pub created_utc: String,
    /// The agent folder it was exported from (a run's `average/checkpoint` where it has one).
    pub source_checkpoint: String,
    /// The robot the policies were trained for.
    pub robot: RobotSection,
    /// The observation vector each policy reads.
    pub observation: ObservationSection,
    /// The action each policy outputs and how the environment applies it.
    pub action: ActionSection,
    /// Control cycle (s).
    pub cycle_s: f64,
    /// "Reached" tolerances the planner reports with (the curriculum's final values).
    pub tolerances: Tolerances,
    /// Network shapes and files.
    pub policy: PolicySection,
    /// The resolved training config (`robot.role_map` rewritten to the bundle's copy).
    pub training_config: TrainConfig,
    /// sha256 of `training_config` serialised as compact JSON (`serde_json::to_vec`).
    pub training_config_sha256: String,
}

/// `robot`: the URDF and role map copies and their hashes.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSection {
    /// The URDF's robot name.
    pub name: String,
    /// The URDF copy, relative to the bundle.
    pub urdf: String,
    /// sha256 of the URDF the policies were trained with (the copy is byte-identical).
    pub urdf_sha256: String,
    /// The role map copy, relative to the bundle (its `urdf` key names the copy).
    pub role_map: String,
    /// sha256 of the role map copy.
    pub role_map_sha256: String,
}

/// `observation`: length, groups switched on and every slot with its normalisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationSection {
    /// Length of the vector (55 with every group on).
    pub dim: usize,
    /// Groups switched on (Table 8 ablations switch some off).
    pub groups: ObservationGroups,
    /// Slots in order, with name, group, normalisation and documented bounds.
    pub slots: Vec<ObsSlot>,
}

/// `action`: a ∈ [−1, 1]^8 per arm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionSection {
    /// 8.
    pub dim: usize,
    /// Entry names in order.
    pub layout: Vec<String>,
    /// Δp = a[0..3] · this (m per cycle).
    pub pos_scale_m: f64,
    /// q ← normalize(q + a[3..7] · this).
    pub quat_scale: f64,
    /// φ ← φ + a[7] · π · this.
    pub arm_angle_scale: f64,
    /// The singularity clamp's joint speed limit (rad/s).
    pub max_joint_speed_rad_s: f64,
    /// The clamp's per-joint weights: w_k·|Δθ_k| ≤ max_joint_speed_rad_s · cycle_s (bundles
    /// written before the weights existed: all 1).
    #[serde(default = "unit_weights")]
    pub joint_speed_weights: [f64; 7],
}

fn unit_weights() -> [f64; 7] {
    [1.0; 7]
}

/// `tolerances`: when an arm counts as at its target.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// Tool position error (m).
    pub pos_m: f64,
    /// Quaternion distance ‖q − q_tar‖ + ‖q + q_tar‖ − 2.
    pub quat: f64,
}

/// `policy`: network shape and each arm's files.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicySection {
    /// What the files compute.
    pub description: String,
    /// Leaky-ReLU negative slope of the hidden layers.
    pub leaky_relu_slope: f64,
    /// Log-std clamp (stochastic use only).
    pub log_std_min: f32,
    /// Log-std clamp (stochastic use only).
    pub log_std_max: f32,
    /// The tensors of each weight file, input layer first.
    pub layers: Vec<LayerShape>,
    /// The right arm's files.
    pub right: ArmFiles,
    /// The left arm's files.
    pub left: ArmFiles,
}

/// One arm's files.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmFiles {
    /// Safetensors weights, relative to the bundle.
    pub weights: String,
    /// Their sha256.
    pub weights_sha256: String,
    /// ONNX graph obs → tanh(mean), if exported.
    pub onnx: Option<String>,
    /// Its sha256.
    pub onnx_sha256: Option<String>,
}

/// Lower-case hex sha256.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// sha256 of a config as compact JSON.
pub fn config_sha256(config: &TrainConfig) -> String {
    sha256_hex(&serde_json::to_vec(config).unwrap_or_default())
}

/// `YYYY-mm-ddTHH:MM:SSZ`, now.
pub fn utc_now_rfc3339() -> String {
    let t = crate::utc::UtcTime::now();
    format!(
        "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z",
        t.year, t.month, t.day, t.hour, t.minute, t.second
    )
}

impl Manifest {
    /// Reads `path`: the format and version are checked before the rest is parsed strictly, so
    /// that a manifest of another version says so rather than failing on a field.
    pub fn read(path: &Path) -> Result<Self, DeployError> {
        // Bytes, not a string: a file cut inside a multi-byte character is bad JSON, not an
        // I/O error.
        let bytes = std::fs::read(path).map_err(super::error::io(path))?;
        let bad = |field: &str, message: String| DeployError::Manifest {
            path: path.to_path_buf(),
            field: field.to_string(),
            message,
        };
        let value: serde_json::Value = serde_json::from_slice(&bytes)
            .map_err(|e| bad("(file)", format!("not valid JSON: {e}")))?;
        match value.get("format").and_then(|v| v.as_str()) {
            Some(BUNDLE_FORMAT) => {}
            Some(other) => {
                return Err(bad(
                    "format",
                    format!("is {other:?}, expected {BUNDLE_FORMAT:?}"),
                ));
            }
            None => return Err(bad("format", "missing (not a bundle manifest)".into())),
        }
        let version = value
            .get("format_version")
            .and_then(|v| v.as_u64())
            .ok_or_else(|| bad("format_version", "missing or not an integer".into()))?;
        if version != u64::from(BUNDLE_VERSION) {
            return Err(DeployError::UnsupportedVersion {
                path: path.to_path_buf(),
                found: version,
                supported: BUNDLE_VERSION,
            });
        }
        let manifest = parse_fields(value).map_err(|(field, message)| bad(&field, message))?;
        let hash = config_sha256(&manifest.training_config);
        if hash != manifest.training_config_sha256 {
            return Err(bad(
                "training_config_sha256",
                format!(
                    "is {}, the training_config hashes to {hash} (edited?)",
                    manifest.training_config_sha256
                ),
            ));
        }
        manifest
            .training_config
            .validate()
            .map_err(|m| bad("training_config", m))?;
        Ok(manifest)
    }

    /// Writes the manifest as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

/// One top-level field of the manifest, named in the error.
fn take<T: serde::de::DeserializeOwned>(
    obj: &mut serde_json::Map<String, serde_json::Value>,
    key: &'static str,
) -> Result<T, (String, String)> {
    let v = obj
        .remove(key)
        .ok_or_else(|| (key.to_string(), "missing".to_string()))?;
    serde_json::from_value(v).map_err(|e| (key.to_string(), e.to_string()))
}

/// Strict parse, field by field, so that the error names the top-level field (serde's message
/// names the nested one).
fn parse_fields(value: serde_json::Value) -> Result<Manifest, (String, String)> {
    let serde_json::Value::Object(mut obj) = value else {
        return Err(("(file)".into(), "is not a JSON object".into()));
    };
    let manifest = Manifest {
        format: take(&mut obj, "format")?,
        format_version: take(&mut obj, "format_version")?,
        crate_name: take(&mut obj, "crate_name")?,
        crate_version: take(&mut obj, "crate_version")?,
        created_utc: take(&mut obj, "created_utc")?,
        source_checkpoint: take(&mut obj, "source_checkpoint")?,
        robot: take(&mut obj, "robot")?,
        observation: take(&mut obj, "observation")?,
        action: take(&mut obj, "action")?,
        cycle_s: take(&mut obj, "cycle_s")?,
        tolerances: take(&mut obj, "tolerances")?,
        policy: take(&mut obj, "policy")?,
        training_config: take(&mut obj, "training_config")?,
        training_config_sha256: take(&mut obj, "training_config_sha256")?,
    };
    if let Some(key) = obj.keys().next() {
        return Err((key.clone(), "unknown field".into()));
    }
    Ok(manifest)
}
