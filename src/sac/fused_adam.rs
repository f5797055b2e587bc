//! Adam for one MLP with `torch.optim.Adam`'s update rule, fused into one host pass per tensor.
//!
//! Why not `burn::optim::Adam`: it runs about twelve element-wise tensor ops per parameter
//! tensor (each a full pass over memory plus an allocation); on the paper's 2.76 M parameters
//! that was a large share of a CPU update. Here each tensor is read out (zero-copy on Flex when
//! the tensor is not shared), updated in place in a single loop, and put back. The state is kept per
//! layer of the MLP (moments of weight and bias), so it is saved and restored by position.

use std::collections::HashMap;
use std::path::Path;

use burn::module::Param;
use burn::nn::Linear;
use burn::optim::GradientsParams;
use burn::prelude::*;

/// First and second moments of one parameter tensor.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Moments {
    /// m (first moment).
    pub m: Vec<f32>,
    /// v (second moment).
    pub v: Vec<f32>,
}

/// Adam state of one MLP: β, ε, the step count and the moments of every layer's weight and bias.
#[derive(Debug, Clone, PartialEq)]
pub struct MlpAdam {
    /// β1 (default: 0.9).
    pub beta_1: f32,
    /// β2 (default: 0.999).
    pub beta_2: f32,
    /// ε added to √v̂.
    pub epsilon: f32,
    /// Steps taken.
    pub steps: u64,
    /// `[weight, bias]` moments per layer, input layer first; empty before the first step.
    pub layers: Vec<[Moments; 2]>,
}

/// An Adam state file that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct AdamStateError(pub String);

#[derive(Clone, Copy)]
struct Coefficients {
    beta_1: f32,
    beta_2: f32,
    step_size: f32,
    bias_correction2_sqrt: f32,
    epsilon: f32,
}

fn update_tensor<const D: usize>(
    param: Tensor<D>,
    grad: Option<Tensor<D>>,
    moments: &mut Moments,
    c: Coefficients,
) -> Tensor<D> {
    let Some(grad) = grad else {
        return param;
    };
    let inner = param.inner();
    let device = inner.device();
    // Both read-outs are zero-copy on Flex when the tensor is unshared; the update is in place
    // and the buffer goes back into a tensor without a copy.
    let mut data = inner.into_data();
    let grad_data = grad.into_data();
    let p = data.as_mut_slice::<f32>().expect("parameters are f32");
    let g = grad_data.as_slice::<f32>().expect("gradients are f32");
    if moments.m.len() != p.len() {
        moments.m = vec![0.0; p.len()];
        moments.v = vec![0.0; p.len()];
    }
    // torch.optim.Adam (single-tensor form): m ← β1 m + (1 − β1) g; v ← β2 v + (1 − β2) g²;
    // p ← p − lr/(1 − β1^t) · m / (√v / √(1 − β2^t) + ε).
    for (((p, g), m), v) in p.iter_mut().zip(g).zip(&mut moments.m).zip(&mut moments.v) {
        *m = c.beta_1 * *m + (1.0 - c.beta_1) * g;
        *v = c.beta_2 * *v + (1.0 - c.beta_2) * g * g;
        let denom = v.sqrt() / c.bias_correction2_sqrt + c.epsilon;
        *p -= c.step_size * *m / denom;
    }
    let updated = Tensor::<D>::from_data(data, &device);
    Tensor::from_inner(updated).require_grad()
}

impl MlpAdam {
    /// Fresh state with PyTorch's β and the given ε.
    pub fn new(epsilon: f32) -> Self {
        Self {
            beta_1: 0.9,
            beta_2: 0.999,
            epsilon,
            steps: 0,
            layers: Vec::new(),
        }
    }

    /// One Adam step of every layer of `mlp` with the gradients found for it in `grads` (a
    /// parameter without a gradient is left unchanged).
    pub fn step(
        &mut self,
        lr: f64,
        mlp: crate::sac::networks::Mlp,
        grads: &mut GradientsParams,
    ) -> crate::sac::networks::Mlp {
        self.steps += 1;
        let t = self.steps as i32;
        let c = Coefficients {
            beta_1: self.beta_1,
            beta_2: self.beta_2,
            step_size: (lr / (1.0 - (self.beta_1 as f64).powi(t))) as f32,
            bias_correction2_sqrt: (1.0 - (self.beta_2 as f64).powi(t)).sqrt() as f32,
            epsilon: self.epsilon,
        };
        let n_layers = mlp.hidden.len() + 1;
        if self.layers.len() != n_layers {
            self.layers = vec![Default::default(); n_layers];
        }
        let mut states = self.layers.iter_mut();
        let mut step_linear = |linear: Linear| {
            let [w_state, b_state] = states.next().expect("one state per layer");
            let weight_id = linear.weight.id;
            let weight = linear
                .weight
                .map(|w| update_tensor(w, grads.remove::<2>(weight_id), w_state, c));
            let bias = linear.bias.map(|b: Param<Tensor<1>>| {
                let id = b.id;
                b.map(|t| update_tensor(t, grads.remove::<1>(id), b_state, c))
            });
            Linear { weight, bias }
        };
        let crate::sac::networks::Mlp {
            hidden,
            output,
            activation,
        } = mlp;
        let hidden = hidden.into_iter().map(&mut step_linear).collect();
        let output = step_linear(output);
        crate::sac::networks::Mlp {
            hidden,
            output,
            activation,
        }
    }

    /// The state as safetensors bytes (`layers.{k}.{weight|bias}.{m|v}`, metadata: β, ε, steps).
    pub fn to_safetensors(&self) -> Result<Vec<u8>, AdamStateError> {
        let mut named: Vec<(String, Vec<u8>, usize)> = Vec::new();
        for (k, layer) in self.layers.iter().enumerate() {
            for (part, moments) in ["weight", "bias"].iter().zip(layer) {
                for (which, values) in [("m", &moments.m), ("v", &moments.v)] {
                    let bytes = values.iter().flat_map(|x| x.to_le_bytes()).collect();
                    named.push((format!("layers.{k}.{part}.{which}"), bytes, values.len()));
                }
            }
        }
        let views = named
            .iter()
            .map(|(name, bytes, n)| {
                safetensors::tensor::TensorView::new(safetensors::Dtype::F32, vec![*n], bytes)
                    .map(|v| (name.clone(), v))
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| AdamStateError(e.to_string()))?;
        let metadata = HashMap::from([
            ("beta_1".to_string(), self.beta_1.to_string()),
            ("beta_2".to_string(), self.beta_2.to_string()),
            ("epsilon".to_string(), self.epsilon.to_string()),
            ("steps".to_string(), self.steps.to_string()),
            ("layers".to_string(), self.layers.len().to_string()),
        ]);
        safetensors::serialize(views, Some(metadata)).map_err(|e| AdamStateError(e.to_string()))
    }

    /// Reads a state written by [`MlpAdam::to_safetensors`] for a network whose layers have
    /// `layer_sizes` (`(d_input, d_output)`); every moment must have the layer's size.
    pub fn from_safetensors(
        bytes: &[u8],
        layer_sizes: &[(usize, usize)],
    ) -> Result<Self, AdamStateError> {
        let err = |m: String| AdamStateError(m);
        let file = safetensors::SafeTensors::deserialize(bytes).map_err(|e| err(e.to_string()))?;
        let (_, header) =
            safetensors::SafeTensors::read_metadata(bytes).map_err(|e| err(e.to_string()))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let get = |key: &str| -> Result<&String, AdamStateError> {
            meta.get(key)
                .ok_or_else(|| err(format!("metadata `{key}` is missing")))
        };
        let parse_f32 = |key: &str| -> Result<f32, AdamStateError> {
            get(key)?
                .parse()
                .map_err(|_| err(format!("metadata `{key}` is not a number")))
        };
        let steps: u64 = get("steps")?
            .parse()
            .map_err(|_| err("metadata `steps` is not an integer".into()))?;
        let n_layers: usize = get("layers")?
            .parse()
            .map_err(|_| err("metadata `layers` is not an integer".into()))?;
        let mut state = Self {
            beta_1: parse_f32("beta_1")?,
            beta_2: parse_f32("beta_2")?,
            epsilon: parse_f32("epsilon")?,
            steps,
            layers: Vec::new(),
        };
        if n_layers == 0 {
            return Ok(state);
        }
        if n_layers != layer_sizes.len() {
            return Err(err(format!(
                "{n_layers} layers, the network has {}",
                layer_sizes.len()
            )));
        }
        for (k, (d_in, d_out)) in layer_sizes.iter().enumerate() {
            let mut layer: [Moments; 2] = Default::default();
            for (part, (moments, len)) in ["weight", "bias"]
                .iter()
                .zip(layer.iter_mut().zip([d_in * d_out, *d_out]))
            {
                for which in ["m", "v"] {
                    let name = format!("layers.{k}.{part}.{which}");
                    let view = file
                        .tensor(&name)
                        .map_err(|e| err(format!("`{name}`: {e}")))?;
                    if view.dtype() != safetensors::Dtype::F32 || view.shape() != [len] {
                        return Err(err(format!(
                            "`{name}` is {:?} {:?}, expected F32 [{len}]",
                            view.dtype(),
                            view.shape()
                        )));
                    }
                    let values: Vec<f32> = view
                        .data()
                        .chunks_exact(4)
                        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                        .collect();
                    if which == "m" {
                        moments.m = values;
                    } else {
                        moments.v = values;
                    }
                }
            }
            state.layers.push(layer);
        }
        Ok(state)
    }

    /// Saves the state to `path` (plain write: the checkpoint writer makes the directory atomic).
    pub fn save(&self, path: &Path) -> Result<(), AdamStateError> {
        let bytes = self.to_safetensors()?;
        std::fs::write(path, bytes).map_err(|e| AdamStateError(e.to_string()))
    }
}
