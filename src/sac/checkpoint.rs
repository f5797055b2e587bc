//! Agent checkpoints: networks, Adam states, α and counters in one directory, written atomically.
//!
//! Layout of `dir`: `agent.json` (format, the full `SacConfig`, counters, α and its Adam state),
//! `<net>.bpk` (Burn's burnpack module record) and `<net>.adam.safetensors` (Adam moments) for
//! `policy`, `q1`, `q2`, `v`, plus `v_target.bpk`. Adam moments are stored per layer position and
//! checked against the network's layer sizes on load. The replay buffers are not saved.

use std::fs;
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::Bytes;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::agent::{Agent, Optimizers, TrainedNetworks};
use super::config::{ConfigError, SacConfig};
use super::fused_adam::MlpAdam;
use super::inference::PolicyInference;
use super::networks::{PolicyNetwork, SoftQNetwork, ValueNetwork};
use super::scalar_adam::ScalarAdam;

const FORMAT: &str = "dual-arm-sac/agent";
const VERSION: u32 = 1;
const MANIFEST: &str = "agent.json";
const NETS: [&str; 4] = ["policy", "q1", "q2", "v"];

/// A checkpoint that cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// File system error.
    #[error("checkpoint {path}: {source}")]
    Io {
        /// File or directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// `agent.json` is not a manifest of this format and version.
    #[error("checkpoint manifest {path}: {message}")]
    Manifest {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The checkpoint's network shapes differ from the config's.
    #[error(
        "checkpoint {path} has another architecture: `{field}` is {checkpoint} in the checkpoint \
         but {config} in the config"
    )]
    ArchitectureMismatch {
        /// The manifest file.
        path: PathBuf,
        /// Config key that differs.
        field: &'static str,
        /// Value in the checkpoint.
        checkpoint: String,
        /// Value in the config.
        config: String,
    },
    /// A weight or optimiser file is corrupt or does not fit the network.
    #[error("checkpoint file {path}: {message}")]
    Record {
        /// The file.
        path: PathBuf,
        /// Burn's message.
        message: String,
    },
    /// The config to load with is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format: String,
    version: u32,
    config: SacConfig,
    updates: u64,
    log_alpha: f32,
    alpha_adam: ScalarAdam,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CheckpointError + '_ {
    move |source| CheckpointError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn record_err(path: &Path, e: impl std::fmt::Display) -> CheckpointError {
    CheckpointError::Record {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn write_module<M: Module>(dir: &Path, name: &str, module: M) -> Result<(), CheckpointError> {
    let path = dir.join(format!("{name}.bpk"));
    let bytes = module
        .into_record()
        .into_bytes()
        .map_err(|e| record_err(&path, e))?;
    fs::write(&path, &bytes[..]).map_err(io(&path))
}

/// Writes `policy` as `dir/policy.bpk`, the file [`PolicyInference::load`] reads (with the
/// agent manifest `agent.json` beside it).
pub fn write_policy(dir: &Path, policy: PolicyNetwork) -> Result<(), CheckpointError> {
    write_module(dir, "policy", policy)
}

fn write_optimizer(dir: &Path, name: &str, opt: &MlpAdam) -> Result<(), CheckpointError> {
    let path = dir.join(format!("{name}.adam.safetensors"));
    let bytes = opt.to_safetensors().map_err(|e| record_err(&path, e))?;
    fs::write(&path, bytes).map_err(io(&path))
}

fn read_module<M: Module>(dir: &Path, name: &str, module: M) -> Result<M, CheckpointError> {
    let path = dir.join(format!("{name}.bpk"));
    let bytes = fs::read(&path).map_err(io(&path))?;
    // Burn's reader may panic on some malformed inputs; a corrupt user file must be an error.
    let loaded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
            .and_then(|record| module.try_load_record(record))
    }));
    match loaded {
        Ok(Ok(m)) => Ok(m),
        Ok(Err(e)) => Err(record_err(&path, e)),
        Err(_) => Err(record_err(&path, "malformed burnpack data")),
    }
}

fn read_optimizer(
    dir: &Path,
    name: &str,
    layer_sizes: &[(usize, usize)],
) -> Result<MlpAdam, CheckpointError> {
    let path = dir.join(format!("{name}.adam.safetensors"));
    let bytes = fs::read(&path).map_err(io(&path))?;
    MlpAdam::from_safetensors(&bytes, layer_sizes).map_err(|e| record_err(&path, e))
}

/// Every config value that changes the shape or function of the networks.
fn architecture(c: &SacConfig) -> [(&'static str, String); 9] {
    [
        ("obs_dim", c.obs_dim.to_string()),
        ("action_dim", c.action_dim.to_string()),
        ("policy.hidden_width", c.policy.hidden_width.to_string()),
        ("policy.hidden_layers", c.policy.hidden_layers.to_string()),
        ("q.hidden_width", c.q.hidden_width.to_string()),
        ("q.hidden_layers", c.q.hidden_layers.to_string()),
        ("v.hidden_width", c.v.hidden_width.to_string()),
        ("v.hidden_layers", c.v.hidden_layers.to_string()),
        ("leaky_relu_slope", c.leaky_relu_slope.to_string()),
    ]
}

fn read_manifest(dir: &Path, config: &SacConfig) -> Result<Manifest, CheckpointError> {
    let path = dir.join(MANIFEST);
    let text = fs::read_to_string(&path).map_err(io(&path))?;
    let manifest: Manifest =
        serde_json::from_str(&text).map_err(|e| CheckpointError::Manifest {
            path: path.clone(),
            message: e.to_string(),
        })?;
    if manifest.format != FORMAT || manifest.version != VERSION {
        return Err(CheckpointError::Manifest {
            path,
            message: format!(
                "format {} v{} is not {FORMAT} v{VERSION}",
                manifest.format, manifest.version
            ),
        });
    }
    for ((field, saved), (_, wanted)) in architecture(&manifest.config)
        .into_iter()
        .zip(architecture(config))
    {
        if saved != wanted {
            return Err(CheckpointError::ArchitectureMismatch {
                path,
                field,
                checkpoint: saved,
                config: wanted,
            });
        }
    }
    Ok(manifest)
}

/// Writes all files into a fresh sibling directory, then swaps it in by rename, so `dir` always
/// holds either the old or the new complete checkpoint.
pub(crate) fn write_atomically(
    dir: &Path,
    fill: impl FnOnce(&Path) -> Result<(), CheckpointError>,
) -> Result<(), CheckpointError> {
    crate::durable::replace_dir(dir, fill, |path, e| io(path)(e))
}

impl Agent {
    /// Saves networks, optimiser states, α and counters to `dir` (replaced atomically).
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<(), CheckpointError> {
        let nets = self.networks().clone();
        let manifest = Manifest {
            format: FORMAT.into(),
            version: VERSION,
            config: self.config.clone(),
            updates: self.updates,
            log_alpha: self.log_alpha,
            alpha_adam: self.alpha_adam,
        };
        write_atomically(dir.as_ref(), |tmp| {
            write_module(tmp, "policy", nets.policy)?;
            write_module(tmp, "q1", nets.q1)?;
            write_module(tmp, "q2", nets.q2)?;
            write_module(tmp, "v", nets.v)?;
            write_module(tmp, "v_target", self.v_target.clone())?;
            let o = &self.optimizers;
            for (name, opt) in NETS.iter().zip([&o.policy, &o.q1, &o.q2, &o.v]) {
                write_optimizer(tmp, name, opt)?;
            }
            let path = tmp.join(MANIFEST);
            let text =
                serde_json::to_string_pretty(&manifest).map_err(|e| CheckpointError::Manifest {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
            fs::write(&path, text).map_err(io(&path))
        })
    }

    /// Loads a checkpoint saved by [`Agent::save`] for training with `config`; the network shapes
    /// of `config` must match the checkpoint's, the other hyperparameters may differ. The replay
    /// starts empty.
    pub fn load(dir: impl AsRef<Path>, config: &SacConfig) -> Result<Self, CheckpointError> {
        let dir = dir.as_ref();
        config.validate()?;
        let manifest = read_manifest(dir, config)?;
        let mut agent = Agent::new(config.clone(), 0)?;
        let fresh = agent.take_networks();
        let nets = TrainedNetworks {
            policy: read_module(dir, "policy", fresh.policy)?,
            q1: read_module(dir, "q1", fresh.q1)?,
            q2: read_module(dir, "q2", fresh.q2)?,
            v: read_module(dir, "v", fresh.v)?,
        };
        agent.v_target = read_module(dir, "v_target", agent.v_target)?;
        let q_sizes = SoftQNetwork::mlp_config(config).layer_sizes();
        agent.optimizers = Optimizers {
            policy: read_optimizer(
                dir,
                "policy",
                &PolicyNetwork::mlp_config(config).layer_sizes(),
            )?,
            q1: read_optimizer(dir, "q1", &q_sizes)?,
            q2: read_optimizer(dir, "q2", &q_sizes)?,
            v: read_optimizer(dir, "v", &ValueNetwork::mlp_config(config).layer_sizes())?,
        };
        agent.acting = PolicyInference::new(&nets.policy, config.backend.device());
        agent.nets = Some(nets);
        agent.updates = manifest.updates;
        agent.log_alpha = manifest.log_alpha;
        agent.alpha_adam = manifest.alpha_adam;
        Ok(agent)
    }
}

impl PolicyInference {
    /// Loads only the policy of a checkpoint, on the plain device of `config.backend` (no
    /// autodiff, no optimiser state).
    pub fn load(dir: impl AsRef<Path>, config: &SacConfig) -> Result<Self, CheckpointError> {
        let dir = dir.as_ref();
        config.validate()?;
        read_manifest(dir, config)?;
        let device = config.backend.device();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let fresh = PolicyNetwork::init(config, &device, &mut rng);
        let policy = read_module(dir, "policy", fresh)?;
        Ok(PolicyInference::new(&policy, device))
    }
}
