//! The policy file and its inference runtime.
//!
//! A trained policy is two files side by side: `policy.safetensors` holds the actor's
//! weights as PyTorch-layout tensors (`layers.{i}.weight` `[out, in]` and `layers.{i}.bias`
//! `[out]`, `f32`), readable by the `safetensors` package from Python with plain NumPy;
//! `policy.json` describes how to run them (layer activations, the output head, the
//! action bounds, the task, the algorithm, its config and the seed).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};

use crate::error::{Result, RlError};
use crate::nn::{LayerSpec, Mlp, Tape};

/// The version of the policy format this code writes and reads.
pub const POLICY_FORMAT_VERSION: u32 = 1;

/// How the network's output becomes an action in `[-1, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PolicyHead {
    /// The output is the action (the actor ends in tanh): DDPG, TD3, behaviour cloning.
    Deterministic,
    /// The output is `[mean, log_std]` of a tanh-squashed Gaussian; the policy acts with
    /// `tanh(mean)` (SAC's deterministic action).
    SquashedGaussianMean,
    /// The output is one value per discrete action; the policy acts with the index of the
    /// largest (lowest index on ties) as `f32` (DQN). `action_dim` is 1 and the bounds are
    /// `[0, n - 1]`, which [`Policy::act_physical`] leaves as they are.
    Argmax,
}

/// The JSON sidecar `policy.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyMeta {
    /// Always [`POLICY_FORMAT_VERSION`] for files this code writes.
    pub format_version: u32,
    /// The task the policy was trained on (e.g. `pendulum`).
    pub task: String,
    /// The algorithm that trained it (e.g. `td3`).
    pub algorithm: String,
    /// The run's seed.
    pub seed: u64,
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub action_dim: usize,
    /// The layers, in order.
    pub layers: Vec<LayerSpec>,
    /// How the output becomes an action.
    pub head: PolicyHead,
    /// Physical action lower bounds: an action `a` in `[-1, 1]` maps to
    /// `low + (a + 1) (high - low) / 2`.
    pub action_low: Vec<f32>,
    /// Physical action upper bounds.
    pub action_high: Vec<f32>,
    /// The training config as resolved, for the record.
    pub config: serde_json::Value,
    /// `fnv1a64:` and 16 hex digits: the FNV-1a digest of `policy.safetensors`, set by
    /// [`save_policy`] and checked by [`Policy::load`], so a truncated or altered weights
    /// file (or one from another policy) is refused by name. Absent in files written
    /// before it existed, which load unchecked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights_digest: Option<String>,
}

/// The [`PolicyMeta::weights_digest`] of a weights file's bytes.
pub fn weights_digest(safetensors: &[u8]) -> String {
    uav_dynamics::digest::Digest::tagged_hex(safetensors)
}

/// Paths of the two files of a policy whose stem is `path` (with or without extension).
pub fn policy_paths(path: &Path) -> (PathBuf, PathBuf) {
    let stem = if path.extension().is_some_and(|e| e == "safetensors" || e == "json") {
        path.with_extension("")
    } else {
        path.to_path_buf()
    };
    (stem.with_extension("safetensors"), stem.with_extension("json"))
}

fn io_err(path: &Path, e: std::io::Error) -> RlError {
    RlError::Io { path: path.display().to_string(), message: e.to_string() }
}

fn bad_file(path: &Path, message: impl Into<String>) -> RlError {
    RlError::BadFile { path: path.display().to_string(), message: message.into() }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so
/// a crash never leaves a truncated file under the final name; when the write fails (a
/// full disk) the temporary file is removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    let tmp = path.with_extension(format!("{}.partial", path.extension().and_then(|e| e.to_str()).unwrap_or("")));
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(e) = written {
        // A full disk: the partial file goes, what was under the name stays.
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(path, e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_err(path, e)
    })
}

/// The safetensors bytes of an actor. Tensor order and header are fixed, so the same
/// network gives the same bytes.
pub fn actor_to_safetensors(actor: &Mlp) -> Result<Vec<u8>> {
    let mut names = Vec::new();
    let mut data: Vec<(Vec<usize>, Vec<u8>)> = Vec::new();
    for (i, l) in actor.layers().iter().enumerate() {
        let (w, b) = actor.layer_params(i);
        names.push(format!("layers.{i}.weight"));
        data.push((vec![l.outputs, l.inputs], w.iter().flat_map(|v| v.to_le_bytes()).collect()));
        names.push(format!("layers.{i}.bias"));
        data.push((vec![l.outputs], b.iter().flat_map(|v| v.to_le_bytes()).collect()));
    }
    let mut views = Vec::new();
    for (name, (shape, bytes)) in names.iter().zip(&data) {
        let view = TensorView::new(Dtype::F32, shape.clone(), bytes)
            .map_err(|e| RlError::Internal(format!("tensor {name}: {e}")))?;
        views.push((name.clone(), view));
    }
    let meta: HashMap<String, String> = [("format".to_string(), format!("uav-policy-{POLICY_FORMAT_VERSION}"))].into();
    safetensors::tensor::serialize(views, Some(meta)).map_err(|e| RlError::Internal(format!("safetensors: {e}")))
}

/// Writes `policy.safetensors` and `policy.json` for `actor` at `path` (a stem).
pub fn save_policy(path: &Path, actor: &Mlp, meta: &PolicyMeta) -> Result<()> {
    let (st_path, json_path) = policy_paths(path);
    let weights = actor_to_safetensors(actor)?;
    let meta = PolicyMeta { weights_digest: Some(weights_digest(&weights)), ..meta.clone() };
    write_atomic(&st_path, &weights)?;
    let json = serde_json::to_vec_pretty(&meta).map_err(|e| RlError::Internal(e.to_string()))?;
    write_atomic(&json_path, &json)
}

/// A loaded policy, ready to act without allocating.
#[derive(Debug, Clone)]
pub struct Policy {
    /// The sidecar.
    pub meta: PolicyMeta,
    net: Mlp,
    tape: Tape,
    out: Vec<f32>,
}

impl Policy {
    /// A policy from a network and its description (no files involved).
    pub fn from_parts(net: Mlp, meta: PolicyMeta) -> Self {
        let mut p = Self { out: vec![0.0; net.outputs()], net, meta, tape: Tape::default() };
        // One forward pass sizes the tape, so later calls reuse its buffers.
        let zeros = vec![0.0; p.net.inputs()];
        p.net.forward(&zeros, 1, &mut p.tape);
        p
    }

    /// Loads `policy.safetensors` + `policy.json` from `path` (the stem, either file, or a
    /// run directory holding `policy.*`).
    pub fn load(path: &Path) -> Result<Self> {
        let stem = if path.is_dir() { path.join("policy") } else { path.to_path_buf() };
        let (st_path, json_path) = policy_paths(&stem);
        let json = std::fs::read(&json_path).map_err(|e| io_err(&json_path, e))?;
        // A broken sidecar is reported as such, before a missing weights file.
        if let Err(e) = serde_json::from_slice::<PolicyMeta>(&json) {
            return Err(bad_file(&json_path, e.to_string()));
        }
        let bytes = std::fs::read(&st_path).map_err(|e| io_err(&st_path, e))?;
        Self::from_bytes(&json, &bytes, &json_path, &st_path)
    }

    /// A policy from the bytes of its two files, checked as [`Policy::load`] checks them;
    /// the paths are what errors name.
    pub fn from_bytes(json: &[u8], bytes: &[u8], json_path: &Path, st_path: &Path) -> Result<Self> {
        let (json_path, st_path) = (json_path.to_path_buf(), st_path.to_path_buf());
        let meta: PolicyMeta = serde_json::from_slice(json).map_err(|e| bad_file(&json_path, e.to_string()))?;
        if meta.format_version != POLICY_FORMAT_VERSION {
            return Err(bad_file(
                &json_path,
                format!("format_version {} (accepted: {POLICY_FORMAT_VERSION})", meta.format_version),
            ));
        }
        if let Some(want) = &meta.weights_digest {
            let got = weights_digest(bytes);
            if &got != want {
                return Err(bad_file(
                    &st_path,
                    format!(
                        "digest {got} does not match {want} in {} (the weights were altered or truncated, or belong to another policy)",
                        json_path.display()
                    ),
                ));
            }
        }
        let tensors = SafeTensors::deserialize(bytes).map_err(|e| bad_file(&st_path, e.to_string()))?;
        let mut params = Vec::new();
        for (i, l) in meta.layers.iter().enumerate() {
            for (name, shape) in [
                (format!("layers.{i}.weight"), vec![l.outputs, l.inputs]),
                (format!("layers.{i}.bias"), vec![l.outputs]),
            ] {
                let t = tensors.tensor(&name).map_err(|e| bad_file(&st_path, format!("tensor `{name}`: {e}")))?;
                if t.dtype() != Dtype::F32 || t.shape() != shape.as_slice() {
                    return Err(bad_file(
                        &st_path,
                        format!("tensor `{name}` is {:?} {:?}, expected F32 {shape:?}", t.dtype(), t.shape()),
                    ));
                }
                let start = params.len();
                params.extend(t.data().chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])));
                if let Some(j) = params[start..].iter().position(|v| !v.is_finite()) {
                    return Err(bad_file(
                        &st_path,
                        format!(
                            "{name}[{j}] is {}: a policy's weights are finite (those of a diverged training are not a policy)",
                            params[start + j]
                        ),
                    ));
                }
            }
        }
        if meta.action_low.iter().chain(&meta.action_high).any(|v| !v.is_finite()) {
            return Err(bad_file(&json_path, "action_low and action_high must be finite"));
        }
        let net = Mlp::from_parts(meta.layers.clone(), params)
            .ok_or_else(|| bad_file(&json_path, "layers do not chain (each layer's inputs = previous outputs)"))?;
        let want_out = match meta.head {
            PolicyHead::Deterministic => meta.action_dim,
            PolicyHead::SquashedGaussianMean => 2 * meta.action_dim,
            PolicyHead::Argmax => net.outputs().max(1),
        };
        if meta.head == PolicyHead::Argmax && meta.action_dim != 1 {
            return Err(bad_file(&json_path, format!("an argmax head has action_dim 1, not {}", meta.action_dim)));
        }
        if net.inputs() != meta.obs_dim || net.outputs() != want_out {
            return Err(bad_file(
                &json_path,
                format!(
                    "network maps {} -> {}, but obs_dim {} and a {:?} head need {} -> {want_out}",
                    net.inputs(),
                    net.outputs(),
                    meta.obs_dim,
                    meta.head,
                    meta.obs_dim
                ),
            ));
        }
        if meta.action_low.len() != meta.action_dim || meta.action_high.len() != meta.action_dim {
            return Err(bad_file(&json_path, "action_low and action_high need action_dim entries"));
        }
        Ok(Self::from_parts(net, meta))
    }

    /// The action in `[-1, 1]` for `obs`. Allocates nothing.
    pub fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        self.net.predict(obs, &mut self.tape, &mut self.out);
        match self.meta.head {
            PolicyHead::Deterministic => action.copy_from_slice(&self.out[..action.len()]),
            PolicyHead::SquashedGaussianMean => {
                for (a, m) in action.iter_mut().zip(&self.out) {
                    *a = m.tanh();
                }
            }
            PolicyHead::Argmax => {
                let mut best = 0;
                for (i, &v) in self.out.iter().enumerate().skip(1) {
                    if v > self.out[best] {
                        best = i;
                    }
                }
                action[0] = best as f32;
            }
        }
    }

    /// The action scaled to its physical bounds (a discrete index stays an index).
    pub fn act_physical(&mut self, obs: &[f32], action: &mut [f32]) {
        self.act(obs, action);
        if self.meta.head == PolicyHead::Argmax {
            return;
        }
        for ((a, lo), hi) in action.iter_mut().zip(&self.meta.action_low).zip(&self.meta.action_high) {
            *a = lo + (*a + 1.0) * 0.5 * (hi - lo);
        }
    }

    /// The network.
    pub fn network(&self) -> &Mlp {
        &self.net
    }
}
