//! ONNX export of a deterministic policy, observation `[batch, obs_dim]` → tanh(mean)
//! `[batch, action_dim]`, as a standard graph (MatMul, Add, LeakyRelu, Tanh; opset 13,
//! IR version 7) that onnxruntime, tract or any ONNX runtime runs.
//!
//! The protobuf is written by hand: a minimal encoder for the few `onnx.proto` messages a graph
//! of initialisers and nodes needs (field numbers from onnx/onnx.proto3), so no protobuf crate is
//! needed. Weights are stored as `raw_data` (little-endian f32). The output layer keeps only its
//! mean columns (the log-stds do not enter the deterministic action).
//!
//! ONNX LeakyRelu is max-form (x for x ≥ 0, α·x otherwise); Burn's is s·x + (1 − s)·relu(x): the
//! same function up to one rounding of the positive branch.

use crate::sac::LayerWeights;

/// ONNX IR version written (opset 13 goes with IR 7).
pub const IR_VERSION: u64 = 7;
/// Default-domain opset written.
pub const OPSET_VERSION: u64 = 13;
/// Name of the graph input.
pub const INPUT_NAME: &str = "observation";
/// Name of the graph output.
pub const OUTPUT_NAME: &str = "action";

/// Protobuf wire format, the parts ONNX needs.
mod pb {
    pub fn varint(out: &mut Vec<u8>, mut v: u64) {
        loop {
            let byte = (v & 0x7f) as u8;
            v >>= 7;
            if v == 0 {
                out.push(byte);
                return;
            }
            out.push(byte | 0x80);
        }
    }

    fn key(out: &mut Vec<u8>, field: u32, wire_type: u32) {
        varint(out, u64::from(field << 3 | wire_type));
    }

    /// Varint field (int32, int64, enum).
    pub fn int(out: &mut Vec<u8>, field: u32, v: i64) {
        key(out, field, 0);
        varint(out, v as u64);
    }

    /// Length-delimited field (bytes, string, embedded message).
    pub fn bytes(out: &mut Vec<u8>, field: u32, data: &[u8]) {
        key(out, field, 2);
        varint(out, data.len() as u64);
        out.extend_from_slice(data);
    }

    pub fn string(out: &mut Vec<u8>, field: u32, s: &str) {
        bytes(out, field, s.as_bytes());
    }

    /// 32-bit field (float).
    pub fn float(out: &mut Vec<u8>, field: u32, v: f32) {
        key(out, field, 5);
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// `TensorProto.DataType.FLOAT`.
const FLOAT: i64 = 1;
/// `AttributeProto.AttributeType.FLOAT`.
const ATTR_FLOAT: i64 = 1;

/// TensorProto: dims 1, data_type 2, name 8, raw_data 9.
fn tensor(name: &str, dims: &[usize], values: &[f32]) -> Vec<u8> {
    let mut t = Vec::with_capacity(values.len() * 4 + 64);
    for &d in dims {
        pb::int(&mut t, 1, d as i64);
    }
    pb::int(&mut t, 2, FLOAT);
    pb::string(&mut t, 8, name);
    let raw: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    pb::bytes(&mut t, 9, &raw);
    t
}

/// NodeProto: input 1, output 2, name 3, op_type 4, attribute 5.
fn node(
    op_type: &str,
    name: &str,
    inputs: &[&str],
    output: &str,
    attributes: &[Vec<u8>],
) -> Vec<u8> {
    let mut n = Vec::new();
    for i in inputs {
        pb::string(&mut n, 1, i);
    }
    pb::string(&mut n, 2, output);
    pb::string(&mut n, 3, name);
    pb::string(&mut n, 4, op_type);
    for a in attributes {
        pb::bytes(&mut n, 5, a);
    }
    n
}

/// AttributeProto of type FLOAT: name 1, f 2, type 20.
fn float_attribute(name: &str, v: f32) -> Vec<u8> {
    let mut a = Vec::new();
    pb::string(&mut a, 1, name);
    pb::float(&mut a, 2, v);
    pb::int(&mut a, 20, ATTR_FLOAT);
    a
}

/// ValueInfoProto of a float tensor `[batch, width]`: name 1, type 2 (TypeProto.tensor_type 1:
/// elem_type 1, shape 2 (TensorShapeProto.dim 1: dim_value 1 | dim_param 2)).
fn value_info(name: &str, width: usize) -> Vec<u8> {
    let mut batch = Vec::new();
    pb::string(&mut batch, 2, "batch");
    let mut fixed = Vec::new();
    pb::int(&mut fixed, 1, width as i64);
    let mut shape = Vec::new();
    pb::bytes(&mut shape, 1, &batch);
    pb::bytes(&mut shape, 1, &fixed);
    let mut tensor_type = Vec::new();
    pb::int(&mut tensor_type, 1, FLOAT);
    pb::bytes(&mut tensor_type, 2, &shape);
    let mut type_proto = Vec::new();
    pb::bytes(&mut type_proto, 1, &tensor_type);
    let mut v = Vec::new();
    pb::string(&mut v, 1, name);
    pb::bytes(&mut v, 2, &type_proto);
    v
}

/// The ONNX model (ModelProto bytes) of tanh(mean(obs)) for a policy with `layers` (input layer
/// first, the last one `2·action_dim` wide) and Leaky-ReLU slope `negative_slope`.
///
/// # Panics
/// If `layers` is empty or the last layer is narrower than `action_dim` (programming errors).
pub fn policy_model(
    layers: &[LayerWeights],
    negative_slope: f64,
    action_dim: usize,
    doc: &str,
) -> Vec<u8> {
    let (last, hidden) = layers.split_last().expect("a policy has an output layer");
    assert!(last.d_output >= action_dim, "output layer holds the means");
    let mut graph = Vec::new();
    let mut initializers = Vec::new();
    let mut x = INPUT_NAME.to_string();
    for (k, l) in hidden.iter().enumerate() {
        let (w, b) = (format!("layers.{k}.weight"), format!("layers.{k}.bias"));
        initializers.push(tensor(&w, &[l.d_input, l.d_output], &l.weight));
        initializers.push(tensor(&b, &[l.d_output], &l.bias));
        let (mm, add, act) = (format!("h{k}_matmul"), format!("h{k}_add"), format!("h{k}"));
        pb::bytes(
            &mut graph,
            1,
            &node("MatMul", &mm, &[x.as_str(), w.as_str()], &mm, &[]),
        );
        pb::bytes(
            &mut graph,
            1,
            &node("Add", &add, &[mm.as_str(), b.as_str()], &add, &[]),
        );
        let alpha = float_attribute("alpha", negative_slope as f32);
        pb::bytes(
            &mut graph,
            1,
            &node("LeakyRelu", &act, &[add.as_str()], &act, &[alpha]),
        );
        x = act;
    }
    let k = hidden.len();
    let mean_weight: Vec<f32> = last
        .weight
        .chunks_exact(last.d_output)
        .flat_map(|row| &row[..action_dim])
        .copied()
        .collect();
    let (w, b) = (
        format!("layers.{k}.weight_mean"),
        format!("layers.{k}.bias_mean"),
    );
    initializers.push(tensor(&w, &[last.d_input, action_dim], &mean_weight));
    initializers.push(tensor(&b, &[action_dim], &last.bias[..action_dim]));
    pb::bytes(
        &mut graph,
        1,
        &node(
            "MatMul",
            "mean_matmul",
            &[x.as_str(), w.as_str()],
            "mean_matmul",
            &[],
        ),
    );
    pb::bytes(
        &mut graph,
        1,
        &node("Add", "mean", &["mean_matmul", b.as_str()], "mean", &[]),
    );
    pb::bytes(
        &mut graph,
        1,
        &node("Tanh", "tanh", &["mean"], OUTPUT_NAME, &[]),
    );
    pb::string(&mut graph, 2, "policy");
    for t in &initializers {
        pb::bytes(&mut graph, 5, t);
    }
    pb::string(&mut graph, 10, doc);
    pb::bytes(
        &mut graph,
        11,
        &value_info(INPUT_NAME, hidden.first().unwrap_or(last).d_input),
    );
    pb::bytes(&mut graph, 12, &value_info(OUTPUT_NAME, action_dim));

    // ModelProto: ir_version 1, producer_name 2, producer_version 3, graph 7, opset_import 8.
    let mut opset = Vec::new();
    pb::string(&mut opset, 1, "");
    pb::int(&mut opset, 2, OPSET_VERSION as i64);
    let mut model = Vec::new();
    pb::int(&mut model, 1, IR_VERSION as i64);
    pb::string(&mut model, 2, env!("CARGO_PKG_NAME"));
    pb::string(&mut model, 3, env!("CARGO_PKG_VERSION"));
    pb::bytes(&mut model, 7, &graph);
    pb::bytes(&mut model, 8, &opset);
    model
}
