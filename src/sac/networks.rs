//! The three SAC networks as Burn modules: a Leaky-ReLU MLP and the policy, soft Q and value heads.

use burn::module::Param;
use burn::nn::{LeakyRelu, LeakyReluConfig, Linear};
use burn::prelude::*;
use rand::Rng;

use super::config::{NetworkShape, SacConfig};

/// Host copy of one linear layer: `weight` is row-major `[d_input, d_output]` (Burn's layout, the
/// transpose of PyTorch's), `bias` has `d_output` entries.
#[derive(Debug, Clone, PartialEq)]
pub struct LayerWeights {
    /// Input size.
    pub d_input: usize,
    /// Output size.
    pub d_output: usize,
    /// Row-major `[d_input, d_output]`.
    pub weight: Vec<f32>,
    /// `[d_output]`.
    pub bias: Vec<f32>,
}

/// Shape of an MLP: input, `hidden_layers` Leaky-ReLU layers of `hidden_width`, linear output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MlpConfig {
    /// Input size.
    pub d_input: usize,
    /// Hidden width and depth.
    pub shape: NetworkShape,
    /// Output size.
    pub d_output: usize,
    /// Leaky-ReLU negative slope.
    pub negative_slope: f64,
}

impl MlpConfig {
    /// Sizes `(d_input, d_output)` of every linear layer, input first.
    pub fn layer_sizes(&self) -> Vec<(usize, usize)> {
        let w = self.shape.hidden_width;
        let mut sizes = vec![(self.d_input, w)];
        sizes.extend(std::iter::repeat_n((w, w), self.shape.hidden_layers - 1));
        sizes.push((w, self.d_output));
        sizes
    }

    /// Number of weights and biases.
    pub fn num_params(&self) -> usize {
        self.layer_sizes().iter().map(|(i, o)| i * o + o).sum()
    }

    /// PyTorch's default initialisation, U(±1/√fan_in) for weights and biases, drawn from `rng`
    /// on the host so that the same seed gives the same network on every backend.
    pub fn init(&self, device: &Device, rng: &mut impl Rng) -> Mlp {
        let layers = self
            .layer_sizes()
            .into_iter()
            .map(|(d_input, d_output)| {
                let bound = 1.0 / (d_input as f32).sqrt();
                let mut draw =
                    |n| -> Vec<f32> { (0..n).map(|_| rng.random_range(-bound..bound)).collect() };
                let weight = draw(d_input * d_output);
                let bias = draw(d_output);
                LayerWeights {
                    d_input,
                    d_output,
                    weight,
                    bias,
                }
            })
            .collect::<Vec<_>>();
        Mlp::from_weights(&layers, self.negative_slope, device)
    }
}

/// Fully connected network with Leaky-ReLU hidden layers and a linear output layer.
#[derive(Module, Debug)]
pub struct Mlp {
    /// Hidden layers, input first.
    pub hidden: Vec<Linear>,
    /// Output layer (no activation).
    pub output: Linear,
    /// Hidden activation.
    pub activation: LeakyRelu,
}

fn linear_from(layer: &LayerWeights, device: &Device) -> Linear {
    let weight = Tensor::<2>::from_data(
        TensorData::new(layer.weight.clone(), [layer.d_input, layer.d_output]),
        device,
    );
    let bias = Tensor::<1>::from_data(
        TensorData::new(layer.bias.clone(), [layer.d_output]),
        device,
    );
    Linear {
        weight: Param::from_tensor(weight),
        bias: Some(Param::from_tensor(bias)),
    }
}

/// Leaky-ReLU as s·x + (1 − s)·relu(x) (equal to max(x, s·x) for 0 ≤ s ≤ 1).
///
/// Why not `burn::nn::LeakyRelu`: Burn 0.22's autodiff has no leaky-ReLU op, so it records the
/// trait default (compare, scale, `mask_where`), and Flex's `mask_where` path took a quarter of a
/// paper-size update in a profile; ReLU has a fused forward and backward kernel.
fn leaky_relu<const D: usize>(x: Tensor<D>, negative_slope: f64) -> Tensor<D> {
    if negative_slope == 0.0 {
        return burn::tensor::activation::relu(x);
    }
    x.clone().mul_scalar(negative_slope)
        + burn::tensor::activation::relu(x).mul_scalar(1.0 - negative_slope)
}

fn host_vec<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data()
        .try_to_vec::<f32>()
        .expect("network parameters are f32")
}

impl Mlp {
    /// Builds the network from host weights (input layer first); used for checkpoints, reference
    /// fixtures and export.
    ///
    /// # Panics
    /// If `layers` is empty or a weight/bias length does not match its sizes (a programming error:
    /// user files go through `checkpoint`, which checks shapes first).
    pub fn from_weights(layers: &[LayerWeights], negative_slope: f64, device: &Device) -> Self {
        assert!(!layers.is_empty(), "an MLP needs an output layer");
        for l in layers {
            assert_eq!(l.weight.len(), l.d_input * l.d_output, "weight length");
            assert_eq!(l.bias.len(), l.d_output, "bias length");
        }
        let (last, hidden) = layers.split_last().expect("non-empty");
        Self {
            hidden: hidden.iter().map(|l| linear_from(l, device)).collect(),
            output: linear_from(last, device),
            activation: LeakyReluConfig::new()
                .with_negative_slope(negative_slope)
                .init(),
        }
    }

    /// Host copy of every layer, input first.
    pub fn to_weights(&self) -> Vec<LayerWeights> {
        self.layers()
            .map(|l| {
                let [d_input, d_output] = l.weight.val().dims();
                LayerWeights {
                    d_input,
                    d_output,
                    weight: host_vec(l.weight.val()),
                    bias: host_vec(l.bias.as_ref().expect("layers have biases").val()),
                }
            })
            .collect()
    }

    /// Every linear layer, input first.
    pub fn layers(&self) -> impl Iterator<Item = &Linear> {
        self.hidden.iter().chain(std::iter::once(&self.output))
    }

    /// # Shapes
    /// `x`: `[batch, d_input]` → `[batch, d_output]`.
    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        for layer in &self.hidden {
            x = leaky_relu(layer.forward(x), self.activation.negative_slope);
        }
        self.output.forward(x)
    }

    /// `self ← τ·source + (1 − τ)·self`, layer by layer (the target value update of Algorithm 1).
    /// `source` may live on the autodiff device; its values are taken without the graph.
    pub fn polyak_toward(self, source: &Mlp, tau: f32) -> Self {
        let tau = tau as f64;
        let mix_linear = |target: Linear, src: &Linear| Linear {
            weight: target.weight.map(|t| {
                t.mul_scalar(1.0 - tau)
                    .add(src.weight.val().inner().mul_scalar(tau))
            }),
            bias: target.bias.map(|b| {
                b.map(|t| {
                    let s = src.bias.as_ref().expect("layers have biases").val().inner();
                    t.mul_scalar(1.0 - tau).add(s.mul_scalar(tau))
                })
            }),
        };
        let Mlp {
            hidden,
            output,
            activation,
        } = self;
        Mlp {
            hidden: hidden
                .into_iter()
                .zip(&source.hidden)
                .map(|(t, s)| mix_linear(t, s))
                .collect(),
            output: mix_linear(output, &source.output),
            activation,
        }
    }
}

/// Gaussian policy head: the MLP outputs `action_dim` means and `action_dim` log-stds.
#[derive(Module, Debug)]
pub struct PolicyNetwork {
    /// obs → [mean | log_std].
    pub mlp: Mlp,
    /// Action size.
    pub action_dim: usize,
    /// Log-std clamp bounds.
    pub log_std_min: f64,
    /// Upper clamp.
    pub log_std_max: f64,
}

impl PolicyNetwork {
    /// MLP shape of the policy for `config`.
    pub fn mlp_config(config: &SacConfig) -> MlpConfig {
        MlpConfig {
            d_input: config.obs_dim,
            shape: config.policy,
            d_output: 2 * config.action_dim,
            negative_slope: config.leaky_relu_slope,
        }
    }

    /// Wraps an MLP whose output is `2 · config.action_dim` wide.
    pub fn new(mlp: Mlp, config: &SacConfig) -> Self {
        Self {
            mlp,
            action_dim: config.action_dim,
            log_std_min: config.log_std_min as f64,
            log_std_max: config.log_std_max as f64,
        }
    }

    /// Randomly initialised policy on `device`.
    pub fn init(config: &SacConfig, device: &Device, rng: &mut impl Rng) -> Self {
        Self::new(Self::mlp_config(config).init(device, rng), config)
    }

    /// # Shapes
    /// `obs`: `[batch, obs_dim]` → (`mean`, `log_std` clamped), each `[batch, action_dim]`.
    pub fn forward(&self, obs: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let out = self.mlp.forward(obs);
        let a = self.action_dim;
        let mean = out.clone().slice(s![.., 0..a]);
        let log_std = out
            .slice(s![.., a..2 * a])
            .clamp(self.log_std_min, self.log_std_max);
        (mean, log_std)
    }
}

/// Soft Q network Q(s, a): the MLP sees `[obs | action]`.
#[derive(Module, Debug)]
pub struct SoftQNetwork {
    /// [obs | action] → Q.
    pub mlp: Mlp,
}

impl SoftQNetwork {
    /// MLP shape of a soft Q network for `config`.
    pub fn mlp_config(config: &SacConfig) -> MlpConfig {
        MlpConfig {
            d_input: config.obs_dim + config.action_dim,
            shape: config.q,
            d_output: 1,
            negative_slope: config.leaky_relu_slope,
        }
    }

    /// Randomly initialised soft Q network on `device`.
    pub fn init(config: &SacConfig, device: &Device, rng: &mut impl Rng) -> Self {
        Self {
            mlp: Self::mlp_config(config).init(device, rng),
        }
    }

    /// # Shapes
    /// `obs`: `[batch, obs_dim]`, `action`: `[batch, action_dim]` → `[batch, 1]`.
    pub fn forward(&self, obs: Tensor<2>, action: Tensor<2>) -> Tensor<2> {
        self.mlp.forward(Tensor::cat(vec![obs, action], 1))
    }
}

/// State value network V(s) (and, as a separate instance, the target V̄).
#[derive(Module, Debug)]
pub struct ValueNetwork {
    /// obs → V.
    pub mlp: Mlp,
}

impl ValueNetwork {
    /// MLP shape of the value network for `config`.
    pub fn mlp_config(config: &SacConfig) -> MlpConfig {
        MlpConfig {
            d_input: config.obs_dim,
            shape: config.v,
            d_output: 1,
            negative_slope: config.leaky_relu_slope,
        }
    }

    /// Randomly initialised value network on `device`.
    pub fn init(config: &SacConfig, device: &Device, rng: &mut impl Rng) -> Self {
        Self {
            mlp: Self::mlp_config(config).init(device, rng),
        }
    }

    /// # Shapes
    /// `obs`: `[batch, obs_dim]` → `[batch, 1]`.
    pub fn forward(&self, obs: Tensor<2>) -> Tensor<2> {
        self.mlp.forward(obs)
    }
}
