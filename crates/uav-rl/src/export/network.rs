//! The network an exporter writes: the policy's layers as `uav-infer` runs them, checked
//! for what an export cannot carry.

use std::path::Path;

use uav_infer::{Dense, Head, Mlp, Reproducible, Sum};

use super::bad_input;
use crate::error::Result;
use crate::nn::Activation;
use crate::policy::{Policy, PolicyHead, policy_paths};

/// One dense layer, owned.
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// Input width.
    pub inputs: usize,
    /// Output width (as exported: a squashed Gaussian's last layer keeps its means only).
    pub outputs: usize,
    /// `[outputs, inputs]`, row-major.
    pub weight: Vec<f32>,
    /// `[outputs]`.
    pub bias: Vec<f32>,
    /// The nonlinearity.
    pub activation: uav_infer::Activation,
    /// The summation order, from the layer's width in the trained network.
    pub sum: Sum,
}

/// A policy ready to export: finite weights and bounds, the head, the task.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportNet {
    /// The layers.
    pub layers: Vec<Layer>,
    /// How the output becomes an action.
    pub head: Head,
    /// Physical action bounds (empty for an argmax head, whose action is an index).
    pub action_low: Vec<f32>,
    /// Physical action upper bounds.
    pub action_high: Vec<f32>,
    /// For an argmax head, the number of discrete actions.
    pub choices: usize,
    /// The task the policy was trained on.
    pub task: String,
    /// The algorithm that trained it.
    pub algorithm: String,
    /// The run's seed.
    pub seed: u64,
}

impl ExportNet {
    /// The network of a loaded policy. A squashed Gaussian's last layer keeps only its
    /// `action_dim` mean rows: the log-deviations never reach the action, and each output is
    /// computed on its own, so the kept rows give the same bits as the whole layer.
    ///
    /// Errors name the file and the first non-finite weight, bias or bound.
    pub fn from_policy(policy: &Policy, dir: &Path) -> Result<Self> {
        let (st_path, json_path) = policy_paths(&dir.join("policy"));
        let meta = &policy.meta;
        let net = policy.network();
        let n = net.layers().len();
        let mut layers = Vec::with_capacity(n);
        for (i, spec) in net.layers().iter().enumerate() {
            let (w, b) = net.layer_params(i);
            for (name, values) in [("weight", w), ("bias", b)] {
                if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                    return Err(bad_input(
                        &st_path,
                        format!(
                            "layers.{i}.{name}[{k}] is {}: an exported policy needs finite weights (the run diverged?)",
                            values[k]
                        ),
                    ));
                }
            }
            let keep = if i + 1 == n && meta.head == PolicyHead::SquashedGaussianMean {
                meta.action_dim
            } else {
                spec.outputs
            };
            layers.push(Layer {
                inputs: spec.inputs,
                outputs: keep,
                weight: w[..keep * spec.inputs].to_vec(),
                bias: b[..keep].to_vec(),
                activation: match spec.activation {
                    Activation::Relu => uav_infer::Activation::Relu,
                    Activation::Tanh => uav_infer::Activation::Tanh,
                    Activation::Identity => uav_infer::Activation::Identity,
                },
                sum: Sum::for_outputs(spec.outputs),
            });
        }
        let head = match meta.head {
            PolicyHead::Deterministic => Head::Deterministic,
            PolicyHead::SquashedGaussianMean => Head::SquashedGaussianMean,
            PolicyHead::Argmax => Head::Argmax,
        };
        for (name, values) in [("action_low", &meta.action_low), ("action_high", &meta.action_high)] {
            if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                return Err(bad_input(
                    &json_path,
                    format!("{name}[{k}] is {}: physical bounds must be finite", values[k]),
                ));
            }
        }
        let (action_low, action_high) = if head == Head::Argmax {
            (Vec::new(), Vec::new())
        } else {
            (meta.action_low.clone(), meta.action_high.clone())
        };
        let out = Self {
            choices: if head == Head::Argmax { net.outputs() } else { 0 },
            layers,
            head,
            action_low,
            action_high,
            task: meta.task.clone(),
            algorithm: meta.algorithm.clone(),
            seed: meta.seed,
        };
        out.with_mlp(|m| m.check()).map_err(|e| bad_input(&json_path, e.to_string()))?;
        Ok(out)
    }

    /// Runs `f` on the `uav-infer` view of this network.
    pub fn with_mlp<R>(&self, f: impl FnOnce(&Mlp<'_>) -> R) -> R {
        let dense: Vec<Dense<'_>> = self
            .layers
            .iter()
            .map(|l| Dense {
                inputs: l.inputs,
                outputs: l.outputs,
                weight: &l.weight,
                bias: &l.bias,
                activation: l.activation,
                sum: l.sum,
            })
            .collect();
        f(&Mlp { layers: &dense, head: self.head, action_low: &self.action_low, action_high: &self.action_high })
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        self.layers[0].inputs
    }

    /// Action width (1 for an argmax head).
    pub fn action_dim(&self) -> usize {
        if self.head == Head::Argmax { 1 } else { self.action_low.len() }
    }

    /// The widest layer: each of the pass's two scratch buffers holds this many values.
    pub fn max_width(&self) -> usize {
        self.layers.iter().map(|l| l.outputs).max().unwrap_or(0)
    }

    /// Exported parameters (weights and biases).
    pub fn parameters(&self) -> usize {
        self.layers.iter().map(|l| l.weight.len() + l.bias.len()).sum()
    }

    /// The physical action the exported code computes for `obs` (an index for an argmax
    /// head). Errs on an observation or action of the wrong length.
    pub fn act_physical(&self, obs: &[f32], action: &mut [f32]) -> std::result::Result<(), uav_infer::Error> {
        let mut scratch = vec![0.0; 2 * self.max_width()];
        self.with_mlp(|m| m.act_physical::<Reproducible>(obs, &mut scratch, action))
    }
}
