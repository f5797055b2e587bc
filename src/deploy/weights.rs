//! Policy weights as safetensors: `layers.{k}.weight` (F32 `[d_input, d_output]`, row-major:
//! y = x·W + b, the transpose of PyTorch's `nn.Linear.weight`) and `layers.{k}.bias`
//! (F32 `[d_output]`), input layer first; the last layer's outputs are the `action_dim` means then
//! the `action_dim` log-stds. Readable by any safetensors reader.

use std::collections::HashMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::DeployError;
use crate::sac::LayerWeights;

/// Name and shape of one layer's tensors, as listed in the manifest.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayerShape {
    /// Weight tensor name.
    pub weight: String,
    /// Bias tensor name.
    pub bias: String,
    /// Input size.
    pub d_input: usize,
    /// Output size.
    pub d_output: usize,
}

/// The manifest's layer list for layers of sizes `(d_input, d_output)`.
pub fn layer_shapes(sizes: &[(usize, usize)]) -> Vec<LayerShape> {
    sizes
        .iter()
        .enumerate()
        .map(|(k, &(d_input, d_output))| LayerShape {
            weight: format!("layers.{k}.weight"),
            bias: format!("layers.{k}.bias"),
            d_input,
            d_output,
        })
        .collect()
}

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Serialises `layers` (named by [`layer_shapes`]) with `metadata`.
pub fn to_safetensors(
    layers: &[LayerWeights],
    metadata: HashMap<String, String>,
    path: &Path,
) -> Result<Vec<u8>, DeployError> {
    let err = |message: String| DeployError::Weights {
        path: path.to_path_buf(),
        field: "file".into(),
        message,
    };
    let sizes: Vec<_> = layers.iter().map(|l| (l.d_input, l.d_output)).collect();
    let shapes = layer_shapes(&sizes);
    let mut named = Vec::new();
    for (l, s) in layers.iter().zip(&shapes) {
        named.push((
            s.weight.clone(),
            f32_bytes(&l.weight),
            vec![l.d_input, l.d_output],
        ));
        named.push((s.bias.clone(), f32_bytes(&l.bias), vec![l.d_output]));
    }
    let views = named
        .iter()
        .map(|(name, bytes, shape)| {
            safetensors::tensor::TensorView::new(safetensors::Dtype::F32, shape.clone(), bytes)
                .map(|v| (name.clone(), v))
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| err(e.to_string()))?;
    safetensors::serialize(views, Some(metadata)).map_err(|e| err(e.to_string()))
}

/// Reads the layers of `bytes` (from `path`), checking every tensor against `shapes`.
pub fn from_safetensors(
    bytes: &[u8],
    shapes: &[LayerShape],
    path: &Path,
) -> Result<Vec<LayerWeights>, DeployError> {
    let err = |field: &str, message: String| DeployError::Weights {
        path: path.to_path_buf(),
        field: field.to_string(),
        message,
    };
    let file = safetensors::SafeTensors::deserialize(bytes)
        .map_err(|e| err("file", format!("not a safetensors file: {e}")))?;
    let expected: usize = shapes.len() * 2;
    if file.len() != expected {
        let mut names = file.names();
        names.sort();
        return Err(err(
            "file",
            format!(
                "holds {} tensors {names:?}, the manifest lists {expected} ({} layers)",
                file.len(),
                shapes.len()
            ),
        ));
    }
    let read = |name: &str, shape: &[usize]| -> Result<Vec<f32>, DeployError> {
        let view = file
            .tensor(name)
            .map_err(|_| err(name, "missing (listed in the manifest)".into()))?;
        if view.dtype() != safetensors::Dtype::F32 || view.shape() != shape {
            return Err(err(
                name,
                format!(
                    "is {:?} {:?}, the manifest says F32 {shape:?}",
                    view.dtype(),
                    view.shape()
                ),
            ));
        }
        let values: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(err(
                name,
                format!("entry {i} is {} (not finite)", values[i]),
            ));
        }
        Ok(values)
    };
    shapes
        .iter()
        .map(|s| {
            Ok(LayerWeights {
                d_input: s.d_input,
                d_output: s.d_output,
                weight: read(&s.weight, &[s.d_input, s.d_output])?,
                bias: read(&s.bias, &[s.d_output])?,
            })
        })
        .collect()
}
