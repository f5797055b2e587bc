//! Which Burn CPU backend runs the networks; Burn 0.22 selects it by the `Device` value.

use burn::prelude::Device;
use serde::{Deserialize, Serialize};

/// A Burn CPU backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// Burn's ndarray backend (named by the user; deprecated upstream in 0.22).
    Ndarray,
    /// Burn's flex backend (pure Rust, gemm kernels); the default, being clearly faster here (see
    /// the README's learner benchmarks).
    #[default]
    Flex,
}

impl Backend {
    /// The plain (inference) device of this backend.
    pub fn device(self) -> Device {
        match self {
            #[allow(deprecated)]
            Backend::Ndarray => Device::ndarray(),
            Backend::Flex => Device::flex(),
        }
    }
}
