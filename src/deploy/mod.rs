//! Deployment (SPEC §9): the `export` bundle (safetensors weights, URDF + role map, manifest,
//! optional ONNX graphs) and the real-time [`Planner`] API that runs a bundle in a 125 Hz loop.

mod bundle;
mod error;
pub mod manifest;
mod native_policy;
pub mod onnx;
mod planner;
pub mod weights;

pub use bundle::{
    ACTION_LAYOUT, CONFIG_FILE, ExportOptions, ROLE_MAP_FILE, URDF_FILE, export_checkpoint,
    export_policies,
};
pub use error::DeployError;
pub use manifest::{BUNDLE_FORMAT, BUNDLE_VERSION, MANIFEST_FILE, Manifest};
pub use native_policy::NativePolicy;
pub use planner::{ArmOutput, Planner, PlannerOutput, ToolTarget};
