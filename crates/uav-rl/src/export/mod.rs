//! Exporters: a trained policy as dependency-free C, as a self-contained `no_std` Rust
//! module, or as an ONNX model, for a flight controller or a companion computer.
//!
//! Every export runs the forward pass of `uav-infer` (with its [`Reproducible`]
//! arithmetic): the C code is a line-by-line transcription of it and the Rust module
//! embeds its source. Before writing anything, an export checks that pass bit for bit
//! against the host runtime [`Policy::act`] on the test observations, with the host's
//! own arithmetic plugged in ([`check`]); the exported arithmetic then differs from the
//! host's only in `tanh` (libm-free) and, on machines with FMA kernels, in rounding each
//! multiply-add twice. The report gives the largest difference this makes on the test
//! observations.
//!
//! [`Reproducible`]: uav_infer::Reproducible

pub mod c;
pub mod check;
pub mod network;
pub mod onnx;
pub mod rust;
pub mod units;
pub mod vectors;

use std::path::{Path, PathBuf};

use crate::error::{Result, RlError};
use crate::policy::{Policy, policy_paths};

pub use network::ExportNet;
pub use vectors::TestVectors;

/// Observations in the test vectors of every export.
pub const TEST_VECTORS: usize = 1000;

/// What to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// `NAME.h`, `NAME.c` and `NAME_test.c` (C99).
    C,
    /// `NAME.rs` and `NAME_test.rs` (`no_std`, no `alloc`).
    Rust,
    /// `NAME.onnx` (opset [`onnx::OPSET`]).
    Onnx,
}

impl ExportFormat {
    /// Every format, as `uav export --format` names them.
    pub const ALL: [(&'static str, ExportFormat); 3] =
        [("c", ExportFormat::C), ("rust", ExportFormat::Rust), ("onnx", ExportFormat::Onnx)];
}

impl std::str::FromStr for ExportFormat {
    type Err = RlError;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL.iter().find(|(n, _)| *n == s).map(|(_, f)| *f).ok_or_else(|| RlError::InvalidConfig {
            key: "--format".into(),
            value: format!("{s:?}"),
            accepted: "c, rust or onnx".into(),
        })
    }
}

/// One exported policy.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportedPolicy {
    /// The run directory it came from.
    pub source: PathBuf,
    /// The symbol prefix and file stem (`uav_policy`, `uav_policy_lon`, ...).
    pub name: String,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// The task it was trained on.
    pub task: String,
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub action_dim: usize,
    /// Parameters exported (a squashed Gaussian's log-deviation rows are left out).
    pub parameters: usize,
    /// The largest `|exported - Policy::act_physical|` over the test observations, in
    /// physical action units (0 where they agree bit for bit).
    pub max_deviation: f32,
}

/// What [`export_run`] did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExportReport {
    /// One entry per policy: one for a run, two for an ftc directory (lon, lat).
    pub policies: Vec<ExportedPolicy>,
}

/// The policies of `run_dir`, each with its name: the run's own policy (`uav_policy`), or,
/// for a directory of sub-runs without a policy of its own (an ftc directory's `lon/` and
/// `lat/`), each sub-run's (`uav_policy_lon`, `uav_policy_lat`).
pub fn policies_of(run_dir: &Path) -> Result<Vec<(PathBuf, String)>> {
    let has_policy = |d: &Path| policy_paths(&d.join("policy")).1.is_file();
    if !run_dir.is_dir() {
        return Err(bad_input(run_dir, "not a directory (pass a run directory of `uav train`)"));
    }
    if has_policy(run_dir) {
        return Ok(vec![(run_dir.to_path_buf(), "uav_policy".into())]);
    }
    let entries = std::fs::read_dir(run_dir).map_err(|e| bad_input(run_dir, e.to_string()))?;
    let mut subs: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| has_policy(p)).collect();
    subs.sort();
    if subs.is_empty() {
        return Err(bad_input(
            run_dir,
            "no policy.json here nor in a sub-run (pass a run directory of `uav train`, or an ftc directory with lon/ and lat/)",
        ));
    }
    subs.into_iter()
        .map(|p| {
            let stem = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let suffix: String =
                stem.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '_' }).collect();
            Ok((p.clone(), format!("uav_policy_{suffix}")))
        })
        .collect()
}

/// Exports the policy (or policies) of `run_dir` in `format` into `out` (created if
/// missing; an ftc directory's sub-runs go into `out/lon`, `out/lat`).
///
/// Errors: [`RlError::BadFile`] for anything wrong with the input (no policy, a corrupt
/// or unreadable file, non-finite weights or bounds, an unknown activation), naming the
/// file and what is wrong; [`RlError::Io`] when the output cannot be written;
/// [`RlError::Internal`] if the exported pass does not reproduce the host runtime.
pub fn export_run(run_dir: &Path, format: ExportFormat, out: &Path) -> Result<ExportReport> {
    let found = policies_of(run_dir)?;
    let single = found.len() == 1;
    let mut report = ExportReport::default();
    for (dir, name) in found {
        let mut policy = Policy::load(&dir).map_err(as_bad_input)?;
        let net = ExportNet::from_policy(&policy, &dir)?;
        let vectors = TestVectors::generate(&net, &mut policy, TEST_VECTORS);
        check::matches_host(&net, &mut policy, &vectors.observations)?;
        let dest = if single { out.to_path_buf() } else { out.join(dir.file_name().unwrap_or_default()) };
        std::fs::create_dir_all(&dest).map_err(|e| io_err(&dest, e))?;
        let files: Vec<(String, Vec<u8>)> = match format {
            ExportFormat::C => {
                c::render(&net, &vectors, &name, &dir).into_iter().map(|(f, s)| (f, s.into_bytes())).collect()
            }
            ExportFormat::Rust => {
                rust::render(&net, &vectors, &name, &dir).into_iter().map(|(f, s)| (f, s.into_bytes())).collect()
            }
            ExportFormat::Onnx => vec![(format!("{name}.onnx"), onnx::render(&net, &name))],
        };
        let mut written = Vec::new();
        for (file, bytes) in files {
            let path = dest.join(file);
            crate::policy::write_atomic(&path, &bytes)?;
            written.push(path);
        }
        report.policies.push(ExportedPolicy {
            source: dir,
            name,
            files: written,
            task: net.task.clone(),
            obs_dim: net.obs_dim(),
            action_dim: net.action_dim(),
            parameters: net.parameters(),
            max_deviation: vectors.max_deviation(),
        });
    }
    Ok(report)
}

/// A problem with the input, as [`RlError::BadFile`] (what the command line maps to exit
/// code 2).
pub(crate) fn bad_input(path: &Path, message: impl Into<String>) -> RlError {
    RlError::BadFile { path: path.display().to_string(), message: message.into() }
}

/// Reading the input failed: that is bad input too (a missing or unreadable policy file).
fn as_bad_input(e: RlError) -> RlError {
    match e {
        RlError::Io { path, message } => RlError::BadFile { path, message },
        other => other,
    }
}

fn io_err(path: &Path, e: std::io::Error) -> RlError {
    RlError::Io { path: path.display().to_string(), message: e.to_string() }
}
