//! The ONNX export: `NAME.onnx`, the same network for ONNX Runtime, TensorRT or any
//! runtime that reads ONNX, written as protobuf by hand (the few messages of `onnx.proto`
//! a feed-forward graph needs).
//!
//! IR version 8, default-domain opset 13 (ONNX Runtime since 1.7, TensorRT 8 and later).
//! Operators: `Gemm` (`transB = 1`, so the weights keep PyTorch's `[out, in]` layout),
//! `Relu`, `Tanh`, `Add`, `Mul`, and for a DQN policy `ArgMax` (`select_last_index = 0`: the
//! lowest index wins a tie, as on the host) and `Cast`.
//!
//! Graph input `obs`, `float32 [batch, obs_dim]`. Outputs: `action`
//! (`[batch, action_dim]`, in `[-1, 1]` as `Policy.act`, the index for DQN),
//! `physical_action` (as `Policy.act_physical`) and, for DQN, `q_values`
//! (`[batch, actions]`). A SAC policy's log-deviation rows are left out, as in the other
//! exports.
//!
//! ONNX Runtime sums in its own order with fused multiply-adds and has its own `tanh`, so
//! its results agree with the host runtime to rounding, not bit for bit.

use uav_infer::{Activation, Head};

use super::network::ExportNet;

/// The IR version written.
pub const IR_VERSION: u64 = 8;
/// The default-domain operator set written.
pub const OPSET: u64 = 13;

const FLOAT: u64 = 1;
const ATTR_INT: u64 = 2;

/// A protobuf message under construction.
#[derive(Default)]
struct Msg(Vec<u8>);

impl Msg {
    fn varint(&mut self, mut v: u64) {
        while v >= 0x80 {
            self.0.push((v as u8) | 0x80);
            v >>= 7;
        }
        self.0.push(v as u8);
    }
    fn key(&mut self, field: u32, wire: u8) {
        self.varint(u64::from(field) << 3 | u64::from(wire));
    }
    fn int(&mut self, field: u32, v: u64) -> &mut Self {
        self.key(field, 0);
        self.varint(v);
        self
    }
    fn bytes(&mut self, field: u32, b: &[u8]) -> &mut Self {
        self.key(field, 2);
        self.varint(b.len() as u64);
        self.0.extend_from_slice(b);
        self
    }
    fn str(&mut self, field: u32, s: &str) -> &mut Self {
        self.bytes(field, s.as_bytes())
    }
    fn msg(&mut self, field: u32, m: Msg) -> &mut Self {
        self.bytes(field, &m.0)
    }
}

/// A `TensorProto` of `f32` values.
fn tensor(name: &str, dims: &[usize], values: &[f32]) -> Msg {
    let mut t = Msg::default();
    for &d in dims {
        t.int(1, d as u64);
    }
    t.int(2, FLOAT).str(8, name);
    let raw: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    t.bytes(9, &raw);
    t
}

/// A `NodeProto`; `ints` are its integer attributes.
fn node(op: &str, inputs: &[&str], outputs: &[&str], ints: &[(&str, i64)]) -> Msg {
    let mut n = Msg::default();
    for i in inputs {
        n.str(1, i);
    }
    for o in outputs {
        n.str(2, o);
    }
    n.str(3, &format!("{op}_{}", outputs[0])).str(4, op);
    for &(name, v) in ints {
        let mut a = Msg::default();
        a.str(1, name).int(3, v as u64).int(20, ATTR_INT);
        n.msg(5, a);
    }
    n
}

/// A `ValueInfoProto` of a `float32 [batch, width]` tensor.
fn value_info(name: &str, width: usize) -> Msg {
    let mut shape = Msg::default();
    let mut batch = Msg::default();
    batch.str(2, "batch");
    shape.msg(1, batch);
    let mut w = Msg::default();
    w.int(1, width as u64);
    shape.msg(1, w);
    let mut tensor_type = Msg::default();
    tensor_type.int(1, FLOAT).msg(2, shape);
    let mut ty = Msg::default();
    ty.msg(1, tensor_type);
    let mut v = Msg::default();
    v.str(1, name).msg(2, ty);
    v
}

/// The model's bytes.
pub fn render(net: &ExportNet, name: &str) -> Vec<u8> {
    let mut graph = Msg::default();
    let mut nodes = Vec::new();
    let mut inits = Vec::new();
    let mut x = "obs".to_string();
    for (i, l) in net.layers.iter().enumerate() {
        let (w, b) = (format!("layers.{i}.weight"), format!("layers.{i}.bias"));
        inits.push(tensor(&w, &[l.outputs, l.inputs], &l.weight));
        inits.push(tensor(&b, &[l.outputs], &l.bias));
        let h = format!("h{i}");
        nodes.push(node("Gemm", &[&x, &w, &b], &[&h], &[("transB", 1)]));
        x = match l.activation {
            Activation::Identity => h,
            act => {
                let y = format!("y{i}");
                nodes.push(node(if act == Activation::Relu { "Relu" } else { "Tanh" }, &[&h], &[&y], &[]));
                y
            }
        };
    }
    let mut outputs = vec![value_info("action", net.action_dim()), value_info("physical_action", net.action_dim())];
    match net.head {
        Head::Argmax => {
            nodes.push(node("ArgMax", &[&x], &["index"], &[("axis", 1), ("keepdims", 1), ("select_last_index", 0)]));
            nodes.push(node("Cast", &["index"], &["action"], &[("to", FLOAT as i64)]));
            nodes.push(node("Identity", &["action"], &["physical_action"], &[]));
            nodes.push(node("Identity", &[&x], &["q_values"], &[]));
            outputs.push(value_info("q_values", net.choices));
        }
        head => {
            let op = if head == Head::SquashedGaussianMean { "Tanh" } else { "Identity" };
            nodes.push(node(op, &[&x], &["action"], &[]));
            // low + (a + 1) * 0.5 * (high - low), in the host's order.
            let n = net.action_dim();
            let range: Vec<f32> = net.action_low.iter().zip(&net.action_high).map(|(l, h)| h - l).collect();
            inits.push(tensor("one", &[], &[1.0]));
            inits.push(tensor("half", &[], &[0.5]));
            inits.push(tensor("range", &[n], &range));
            inits.push(tensor("low", &[n], &net.action_low));
            nodes.push(node("Add", &["action", "one"], &["shifted"], &[]));
            nodes.push(node("Mul", &["shifted", "half"], &["unit"], &[]));
            nodes.push(node("Mul", &["unit", "range"], &["span"], &[]));
            nodes.push(node("Add", &["span", "low"], &["physical_action"], &[]));
        }
    }
    for n in nodes {
        graph.msg(1, n);
    }
    graph.str(2, name);
    for t in inits {
        graph.msg(5, t);
    }
    graph.str(
        10,
        &format!(
            "uav policy: task {}, algorithm {}, seed {}; obs [batch, {}] -> action [batch, {}]",
            net.task,
            net.algorithm,
            net.seed,
            net.obs_dim(),
            net.action_dim()
        ),
    );
    graph.msg(11, value_info("obs", net.obs_dim()));
    for o in outputs {
        graph.msg(12, o);
    }
    let mut opset = Msg::default();
    opset.str(1, "").int(2, OPSET);
    let mut model = Msg::default();
    model.int(1, IR_VERSION).str(2, "uav").str(3, env!("CARGO_PKG_VERSION")).msg(7, graph).msg(8, opset);
    for (k, v) in [("task", net.task.as_str()), ("algorithm", net.algorithm.as_str())] {
        let mut e = Msg::default();
        e.str(1, k).str(2, v);
        model.msg(14, e);
    }
    model.0
}
