//! The run checkpoint: everything `--resume` needs to continue exactly — both agents (networks,
//! Adam states, α, counters), both replay sets, the environments and curriculum, every RNG
//! state, the loop's counters and the resolved config — in one directory replaced atomically.
//!
//! Layout of `<run>/checkpoint/`: `state.json`, `config.toml`, `right/` and `left/` (agent
//! checkpoints, see `sac::checkpoint`), `replay_right.bin` and `replay_left.bin` (bincode), and
//! `hindsight.bin` (bincode) while hindsight relabelling keeps transitions of rounds in progress.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};

use dual_arm_env::curriculum::Curriculum;
use dual_arm_env::env::EnvSnapshot;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::hindsight::ArmEpisode;
use super::metrics::{LossMeans, RoundRecord};
use crate::sac::checkpoint::write_atomically;
use crate::sac::{Agent, CheckpointError, DualAgents, ReplaySet, SacConfig};

const FORMAT: &str = "dual-arm-sac/run";
/// The kept hindsight transitions, beside `state.json` (only when there are any).
const HINDSIGHT_FILE: &str = "hindsight.bin";
const VERSION: u32 = 1;

/// What a round in progress has accumulated (per environment).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RoundProgress {
    /// Events so far, per arm.
    pub events: [dual_arm_env::env::Events; 2],
    /// Reward sums so far, per arm.
    pub reward_sum: [f64; 2],
    /// Which arm has reached its target so far (absent in checkpoints written before it existed).
    #[serde(default)]
    pub reached: [bool; 2],
}

/// What the interval since the last metrics row has accumulated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IntervalProgress {
    /// Update statistics per agent.
    pub losses: [LossMeans; 2],
    /// Reward sums over active cycles, per arm.
    pub reward_sum: [f64; 2],
    /// Active cycles, per arm.
    pub active_cycles: [u64; 2],
}

/// The loop's state besides agents and replay.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoopState {
    /// Format tag.
    pub format: String,
    /// Format version.
    pub version: u32,
    /// Vector steps done.
    pub step: u64,
    /// Transitions stored per agent.
    pub transitions: [u64; 2],
    /// Rounds finished.
    pub rounds: u64,
    /// Seconds of training before this checkpoint (all sessions).
    pub wall_s: f64,
    /// Shared curriculum.
    pub curriculum: Curriculum,
    /// Each environment's state.
    pub envs: Vec<EnvSnapshot>,
    /// Each environment's round in progress.
    pub rounds_in_progress: Vec<RoundProgress>,
    /// Exploration RNG (random warm-up actions and policy noise).
    pub rng_actions: ChaCha8Rng,
    /// Per-agent update RNGs (minibatch indices and reparameterisation noise).
    pub rng_updates: [ChaCha8Rng; 2],
    /// The recent-round window behind the progress bar's rates.
    pub recent_rounds: Vec<RoundRecord>,
    /// The current metrics interval.
    pub interval: IntervalProgress,
    /// Each environment's arms' transitions of the round in progress, kept for hindsight
    /// relabelling (`train.hindsight_relabels`), right and left; saved in `hindsight.bin`, not in
    /// `state.json` (absent: none kept).
    #[serde(skip)]
    pub hindsight: Vec<[ArmEpisode; 2]>,
}

/// A run checkpoint that cannot be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RunCheckpointError {
    /// An agent checkpoint failed.
    #[error(transparent)]
    Agent(#[from] CheckpointError),
    /// A file could not be written or read.
    #[error("run checkpoint {path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

fn file_error(path: &Path, e: impl std::fmt::Display) -> RunCheckpointError {
    RunCheckpointError::File {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn to_agent_error(e: RunCheckpointError) -> CheckpointError {
    match e {
        RunCheckpointError::Agent(e) => e,
        RunCheckpointError::File { path, message } => CheckpointError::Io {
            path,
            source: std::io::Error::other(message),
        },
    }
}

fn write_replay(path: &Path, replay: &ReplaySet) -> Result<(), RunCheckpointError> {
    let file = File::create(path).map_err(|e| file_error(path, e))?;
    bincode::serialize_into(BufWriter::new(file), replay).map_err(|e| file_error(path, e))
}

fn read_replay(path: &Path, config: &SacConfig) -> Result<ReplaySet, RunCheckpointError> {
    let file = File::open(path).map_err(|e| file_error(path, e))?;
    let replay: ReplaySet =
        bincode::deserialize_from(BufReader::new(file)).map_err(|e| file_error(path, e))?;
    let fits = replay.buffers().len() == config.n_buffers
        && replay
            .buffers()
            .iter()
            .all(|b| b.capacity() == config.capacity_per_buffer());
    if !fits {
        return Err(file_error(
            path,
            format!(
                "replay has {} buffers; the config wants {} of {} transitions",
                replay.buffers().len(),
                config.n_buffers,
                config.capacity_per_buffer()
            ),
        ));
    }
    Ok(replay)
}

/// Writes the whole run state into `dir`, replacing any previous checkpoint atomically.
pub fn save(
    dir: &Path,
    agents: &DualAgents,
    state: &LoopState,
    config_toml: &str,
) -> Result<(), RunCheckpointError> {
    write_atomically(dir, |tmp| {
        agents.right.save(tmp.join("right"))?;
        agents.left.save(tmp.join("left"))?;
        let inner = || -> Result<(), RunCheckpointError> {
            write_replay(&tmp.join("replay_right.bin"), agents.right.replay())?;
            write_replay(&tmp.join("replay_left.bin"), agents.left.replay())?;
            if state.hindsight.iter().flatten().any(|e| !e.is_empty()) {
                let path = tmp.join(HINDSIGHT_FILE);
                let file = File::create(&path).map_err(|e| file_error(&path, e))?;
                bincode::serialize_into(BufWriter::new(file), &state.hindsight)
                    .map_err(|e| file_error(&path, e))?;
            }
            let path = tmp.join("state.json");
            let text = serde_json::to_string(state).map_err(|e| file_error(&path, e))?;
            std::fs::write(&path, text).map_err(|e| file_error(&path, e))?;
            let path = tmp.join("config.toml");
            std::fs::write(&path, config_toml).map_err(|e| file_error(&path, e))
        };
        inner().map_err(to_agent_error)
    })?;
    Ok(())
}

/// Reads a checkpoint written by [`save`] for training with `config`.
pub fn load(dir: &Path, config: &SacConfig) -> Result<(DualAgents, LoopState), RunCheckpointError> {
    let path = dir.join("state.json");
    let text = std::fs::read_to_string(&path).map_err(|e| file_error(&path, e))?;
    let mut state: LoopState = serde_json::from_str(&text).map_err(|e| file_error(&path, e))?;
    let path = dir.join(HINDSIGHT_FILE);
    if path.is_file() {
        let file = File::open(&path).map_err(|e| file_error(&path, e))?;
        state.hindsight =
            bincode::deserialize_from(BufReader::new(file)).map_err(|e| file_error(&path, e))?;
    }
    if state.format != FORMAT || state.version != VERSION {
        return Err(file_error(
            &path,
            format!(
                "format {} v{} is not {FORMAT} v{VERSION}",
                state.format, state.version
            ),
        ));
    }
    let mut right = Agent::load(dir.join("right"), config)?;
    let mut left = Agent::load(dir.join("left"), config)?;
    *right.replay_mut() = read_replay(&dir.join("replay_right.bin"), config)?;
    *left.replay_mut() = read_replay(&dir.join("replay_left.bin"), config)?;
    Ok((DualAgents { right, left }, state))
}

impl LoopState {
    /// A fresh state stamped with this format.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        curriculum: Curriculum,
        envs: Vec<EnvSnapshot>,
        rng_actions: ChaCha8Rng,
        rng_updates: [ChaCha8Rng; 2],
    ) -> Self {
        let n = envs.len();
        Self {
            format: FORMAT.into(),
            version: VERSION,
            step: 0,
            transitions: [0; 2],
            rounds: 0,
            wall_s: 0.0,
            curriculum,
            envs,
            rounds_in_progress: vec![RoundProgress::default(); n],
            rng_actions,
            rng_updates,
            recent_rounds: Vec::new(),
            interval: IntervalProgress::default(),
            hindsight: Vec::new(),
        }
    }
}
