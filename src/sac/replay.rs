//! Replay memory: preallocated f32 struct-of-arrays ring buffers, one per environment, sampled in turn.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// A transition that cannot be stored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReplayError {
    /// A slice has the wrong length.
    #[error("replay push: `{field}` has {actual} values, expected {expected}")]
    Length {
        /// `obs`, `action` or `next_obs`.
        field: &'static str,
        /// Configured size.
        expected: usize,
        /// Given size.
        actual: usize,
    },
    /// A value is NaN or infinite (it would poison every later gradient step).
    #[error("replay push: `{field}`[{index}] is not finite ({value})")]
    NonFinite {
        /// `obs`, `action`, `reward` or `next_obs`.
        field: &'static str,
        /// Element index.
        index: usize,
        /// The value.
        value: f32,
    },
    /// No buffer holds a transition yet.
    #[error("replay sample: all buffers are empty")]
    Empty,
    /// Environment index out of range.
    #[error("replay push: buffer {index} does not exist (there are {count})")]
    NoSuchBuffer {
        /// Given index.
        index: usize,
        /// Number of buffers.
        count: usize,
    },
}

/// One stored transition, borrowed from a buffer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TransitionRef<'a> {
    /// s_t.
    pub obs: &'a [f32],
    /// a_t.
    pub action: &'a [f32],
    /// r_t.
    pub reward: f32,
    /// s_{t+1}.
    pub next_obs: &'a [f32],
    /// The episode ended in a terminal state.
    pub terminated: bool,
    /// The episode was cut by a time limit.
    pub truncated: bool,
}

/// A sampled minibatch, row-major, reused between gradient steps.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReplayBatch {
    /// Rows in the batch.
    pub len: usize,
    /// `[len, obs_dim]`.
    pub obs: Vec<f32>,
    /// `[len, action_dim]`.
    pub actions: Vec<f32>,
    /// `[len]`.
    pub rewards: Vec<f32>,
    /// `[len, obs_dim]`.
    pub next_obs: Vec<f32>,
    /// `[len]`, 1.0 where the episode ended in a terminal state (no bootstrap).
    pub terminated: Vec<f32>,
    /// `[len]`, 1.0 where the episode was cut by a time limit (still bootstrapped).
    pub truncated: Vec<f32>,
}

impl ReplayBatch {
    fn clear(&mut self) {
        self.len = 0;
        self.obs.clear();
        self.actions.clear();
        self.rewards.clear();
        self.next_obs.clear();
        self.terminated.clear();
        self.truncated.clear();
    }
}

/// One preallocated ring buffer of transitions (struct of arrays).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayBuffer {
    obs_dim: usize,
    action_dim: usize,
    capacity: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    next_obs: Vec<f32>,
    terminated: Vec<f32>,
    truncated: Vec<f32>,
}

fn check(field: &'static str, values: &[f32], expected: usize) -> Result<(), ReplayError> {
    if values.len() != expected {
        return Err(ReplayError::Length {
            field,
            expected,
            actual: values.len(),
        });
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(ReplayError::NonFinite {
            field,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

impl ReplayBuffer {
    /// An empty buffer; all memory is reserved now (zeroed pages are only touched when written).
    pub fn new(obs_dim: usize, action_dim: usize, capacity: usize) -> Self {
        Self {
            obs_dim,
            action_dim,
            capacity,
            len: 0,
            next: 0,
            obs: vec![0.0; capacity * obs_dim],
            actions: vec![0.0; capacity * action_dim],
            rewards: vec![0.0; capacity],
            next_obs: vec![0.0; capacity * obs_dim],
            terminated: vec![0.0; capacity],
            truncated: vec![0.0; capacity],
        }
    }

    /// Stored transitions (at most `capacity`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True before the first push.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Maximum number of transitions; the oldest is overwritten after that.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Stores one transition, overwriting the oldest when full. Allocates nothing.
    pub fn push(
        &mut self,
        obs: &[f32],
        action: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
        truncated: bool,
    ) -> Result<(), ReplayError> {
        check("obs", obs, self.obs_dim)?;
        check("action", action, self.action_dim)?;
        check("reward", &[reward], 1)?;
        check("next_obs", next_obs, self.obs_dim)?;
        let i = self.next;
        let (o, a) = (self.obs_dim, self.action_dim);
        self.obs[i * o..(i + 1) * o].copy_from_slice(obs);
        self.actions[i * a..(i + 1) * a].copy_from_slice(action);
        self.rewards[i] = reward;
        self.next_obs[i * o..(i + 1) * o].copy_from_slice(next_obs);
        self.terminated[i] = f32::from(u8::from(terminated));
        self.truncated[i] = f32::from(u8::from(truncated));
        self.next = (i + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        Ok(())
    }

    /// Appends the transition in ring slot `slot` to `batch`.
    fn append_row(&self, slot: usize, batch: &mut ReplayBatch) {
        let (o, a) = (self.obs_dim, self.action_dim);
        batch
            .obs
            .extend_from_slice(&self.obs[slot * o..(slot + 1) * o]);
        batch
            .actions
            .extend_from_slice(&self.actions[slot * a..(slot + 1) * a]);
        batch.rewards.push(self.rewards[slot]);
        batch
            .next_obs
            .extend_from_slice(&self.next_obs[slot * o..(slot + 1) * o]);
        batch.terminated.push(self.terminated[slot]);
        batch.truncated.push(self.truncated[slot]);
        batch.len += 1;
    }

    /// Draws `batch_size` transitions uniformly with replacement into `batch` (its vectors keep
    /// their capacity, so after the first call nothing is allocated).
    pub fn sample_into(
        &self,
        rng: &mut impl Rng,
        batch_size: usize,
        batch: &mut ReplayBatch,
    ) -> Result<(), ReplayError> {
        if self.is_empty() {
            return Err(ReplayError::Empty);
        }
        batch.clear();
        for _ in 0..batch_size {
            let slot = rng.random_range(0..self.len);
            self.append_row(slot, batch);
        }
        Ok(())
    }

    /// The transition `age` pushes ago (0 = newest); `None` past the stored ones.
    pub fn get(&self, age: usize) -> Option<TransitionRef<'_>> {
        if age >= self.len {
            return None;
        }
        let slot = (self.next + self.capacity - 1 - age) % self.capacity;
        let (o, a) = (self.obs_dim, self.action_dim);
        Some(TransitionRef {
            obs: &self.obs[slot * o..(slot + 1) * o],
            action: &self.actions[slot * a..(slot + 1) * a],
            reward: self.rewards[slot],
            next_obs: &self.next_obs[slot * o..(slot + 1) * o],
            terminated: self.terminated[slot] != 0.0,
            truncated: self.truncated[slot] != 0.0,
        })
    }
}

/// One agent's replay: one buffer per environment; consecutive gradient steps sample from the
/// buffers in turn (skipping empty ones), as the authors' four workers do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplaySet {
    buffers: Vec<ReplayBuffer>,
    next_buffer: usize,
}

impl ReplaySet {
    /// `n_buffers` buffers of `capacity_per_buffer` transitions each.
    pub fn new(
        obs_dim: usize,
        action_dim: usize,
        n_buffers: usize,
        capacity_per_buffer: usize,
    ) -> Self {
        Self {
            buffers: (0..n_buffers)
                .map(|_| ReplayBuffer::new(obs_dim, action_dim, capacity_per_buffer))
                .collect(),
            next_buffer: 0,
        }
    }

    /// The buffers, in environment order.
    pub fn buffers(&self) -> &[ReplayBuffer] {
        &self.buffers
    }

    /// Transitions stored over all buffers.
    pub fn len(&self) -> usize {
        self.buffers.iter().map(ReplayBuffer::len).sum()
    }

    /// True when no buffer holds a transition.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Stores a transition of environment `env_index`.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        env_index: usize,
        obs: &[f32],
        action: &[f32],
        reward: f32,
        next_obs: &[f32],
        terminated: bool,
        truncated: bool,
    ) -> Result<(), ReplayError> {
        let count = self.buffers.len();
        self.buffers
            .get_mut(env_index)
            .ok_or(ReplayError::NoSuchBuffer {
                index: env_index,
                count,
            })?
            .push(obs, action, reward, next_obs, terminated, truncated)
    }

    /// Samples the next gradient step's batch from the next non-empty buffer in turn; returns the
    /// index of the buffer it used.
    pub fn sample_into(
        &mut self,
        rng: &mut impl Rng,
        batch_size: usize,
        batch: &mut ReplayBatch,
    ) -> Result<usize, ReplayError> {
        let n = self.buffers.len();
        for k in 0..n {
            let index = (self.next_buffer + k) % n;
            if !self.buffers[index].is_empty() {
                self.buffers[index].sample_into(rng, batch_size, batch)?;
                self.next_buffer = (index + 1) % n;
                return Ok(index);
            }
        }
        Err(ReplayError::Empty)
    }
}
