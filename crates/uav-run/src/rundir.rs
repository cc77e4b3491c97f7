//! Run directories: how one is created, what says what it holds (`run.json`), its status,
//! its checkpoints and its CSV files.
//!
//! ```text
//! RUN/
//!   run.json          what the directory is: {"format": 1, "kind": "single" | "tilt" | "group" | "planner", ...}
//!   config.toml       the config exactly as resolved
//!   status.json       "running", "interrupted" (resumable), "complete" or "failed" (with
//!                     the reason: a divergence, an I/O error)
//!   metrics.csv       one row per training episode
//!   evaluations.csv   one row per periodic deterministic evaluation
//!   checkpoints/      step_<N>.ckpt (the whole training state), step_<N>.json (what it
//!                     was written with: rows, config digest) and `latest`
//!   policy.*          the trained policy
//! ```

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Context, Result, RunError};

/// The version of `run.json` this code writes and reads.
pub const RUN_FORMAT: u32 = 1;

/// How many checkpoints a run keeps (the newest ones).
pub const KEEP_CHECKPOINTS: usize = 2;

/// What a run directory holds, as its `run.json` records it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RunKind {
    /// One training of one task.
    Single {
        /// The task.
        task: String,
    },
    /// A TILT training (Algorithm 5): one sub-run per stage.
    Tilt {
        /// The task.
        task: String,
        /// The stage directories, in order.
        stages: Vec<String>,
    },
    /// Several tasks trained side by side, one sub-run each.
    Group {
        /// The group's name.
        group: String,
        /// Sub-directory and task of each member.
        members: Vec<(String, String)>,
    },
    /// A chapter-3 planner's Q-table.
    Planner {
        /// The reward it was trained with.
        reward: String,
    },
}

#[derive(Debug, Serialize, Deserialize)]
struct RunFile {
    format: u32,
    #[serde(flatten)]
    kind: RunKind,
}

/// Writes `dir/run.json`.
pub fn write_kind(dir: &Path, kind: &RunKind) -> Result<()> {
    let text = serde_json::to_string_pretty(&RunFile { format: RUN_FORMAT, kind: kind.clone() })?;
    uav_rl::policy::write_atomic(&dir.join("run.json"), text.as_bytes())?;
    Ok(())
}

/// What `dir` holds: its `run.json`, or for a directory written before `run.json`
/// existed, what its files say (a `config.toml` with or without `[tilt]`, a group's
/// `ftc.json`, a planner's `planner.json`).
pub fn read_kind(dir: &Path) -> Result<RunKind> {
    let path = dir.join("run.json");
    if path.is_file() {
        let text = crate::error::read_to_string(&path)?;
        let file: RunFile = serde_json::from_str(&text)
            .map_err(|e| RunError::usage(format!("{}: not a run description ({e})", path.display())))?;
        if file.format != RUN_FORMAT {
            return Err(RunError::usage(format!(
                "{}: format {} (this version reads format {RUN_FORMAT})",
                path.display(),
                file.format
            )));
        }
        return Ok(file.kind);
    }
    if dir.join("ftc.json").is_file() {
        return Ok(RunKind::Group {
            group: "ftc".into(),
            members: vec![("lon".into(), "ftc-lon".into()), ("lat".into(), "ftc-lat".into())],
        });
    }
    if dir.join("planner.json").is_file() && dir.join("qtable.bin").is_file() {
        let text = crate::error::read_to_string(&dir.join("planner.json"))?;
        let v: serde_json::Value = serde_json::from_str(&text)?;
        return Ok(RunKind::Planner { reward: v["reward"].as_str().unwrap_or("pedestrian").to_string() });
    }
    let config = dir.join("config.toml");
    if config.is_file() {
        let text = crate::error::read_to_string(&config)?;
        let table: toml::Table =
            text.parse().map_err(|e| RunError::usage(format!("{}: malformed TOML: {e}", config.display())))?;
        let task = table.get("task").and_then(|t| t.as_str()).unwrap_or_default().to_string();
        if let Some(stages) = table.get("tilt").and_then(|t| t.get("stages")).and_then(|s| s.as_str()) {
            let plan = uav_rl::tilt::TiltConfig { stages: stages.into(), ..Default::default() };
            return Ok(RunKind::Tilt { task, stages: plan.stages().iter().map(|s| s.dir().to_string()).collect() });
        }
        return Ok(RunKind::Single { task });
    }
    Err(RunError::usage(format!("'{}' is not a run directory (no run.json or config.toml)", dir.display())))
}

/// The default run directory name: `runs/<name>__<algo>__<seed>__<YYYYmmddTHHMMSSZ>`.
pub fn default_run_dir(name: &str, algo: &str, seed: u64) -> PathBuf {
    PathBuf::from("runs").join(format!("{name}__{algo}__{seed}__{}", utc_stamp()))
}

fn utc_stamp() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z", rem / 3600, (rem / 60) % 60, rem % 60)
}

/// Makes `dir` an empty, writable run directory (clearing it when `force`), so that a
/// directory that cannot be written is reported before any training.
pub fn prepare(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        // Never removed, even with --force: it is not a run directory.
        return Err(RunError::usage(format!(
            "'{}' is a file, not a run directory (choose another --out)",
            dir.display()
        )));
    }
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir).map(|mut d| d.next().is_some()).unwrap_or(true);
        if non_empty && !force {
            return Err(RunError::usage(format!(
                "run directory '{}' already exists and is not empty (use --force to overwrite it, or --resume {} to continue it)",
                dir.display(),
                dir.display()
            )));
        }
        if non_empty {
            std::fs::remove_dir_all(dir).with_context(|| format!("cannot clear {}", dir.display()))?;
        }
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| RunError::usage(format!("cannot create run directory '{}': {e}", dir.display())))?;
    let probe = dir.join(".write-test");
    std::fs::write(&probe, b"ok")
        .map_err(|e| RunError::usage(format!("run directory '{}' is not writable: {e}", dir.display())))?;
    std::fs::remove_file(&probe).ok();
    Ok(())
}

/// Writes `status.json` with `fields` (at least `status`): atomically, or when that fails
/// (a full disk has no room for the temporary copy) over the existing file in place, whose
/// block the file system already holds, so that a run that fails for want of space still
/// says so.
pub fn write_status(dir: &Path, fields: serde_json::Value) -> Result<()> {
    let path = dir.join("status.json");
    let text = fields.to_string();
    let atomic = uav_rl::policy::write_atomic(&path, text.as_bytes());
    let Err(e) = atomic else { return Ok(()) };
    let in_place = OpenOptions::new().write(true).open(&path).and_then(|mut f| {
        f.write_all(text.as_bytes())?;
        f.set_len(text.len() as u64)?;
        f.sync_all()
    });
    in_place.map_err(|_| RunError::from(e))
}

/// The `status` field of `dir/status.json` (empty when there is none).
pub fn status(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("status.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["status"].as_str().map(String::from))
        .unwrap_or_default()
}

/// Whether `dir` holds a complete run whose `config.toml` is exactly `config_text` (so a
/// reproduction can reuse it instead of training again).
pub fn is_complete_with(dir: &Path, config_text: &str) -> bool {
    let same = std::fs::read_to_string(dir.join("config.toml")).map(|t| t == config_text).unwrap_or(false);
    same && status(dir) == "complete"
}

/// Whether `dir` holds a checkpoint of a run whose `config.toml` is exactly `config_text`.
pub fn is_resumable_with(dir: &Path, config_text: &str) -> bool {
    let same = std::fs::read_to_string(dir.join("config.toml")).map(|t| t == config_text).unwrap_or(false);
    same && dir.join("checkpoints").join("latest").is_file()
}

/// The newest checkpoint of `dir`.
pub fn latest_checkpoint(dir: &Path) -> Result<PathBuf> {
    if !dir.join("config.toml").is_file() {
        return Err(RunError::usage(format!("'{}' is not a run directory (no config.toml)", dir.display())));
    }
    let marker = dir.join("checkpoints").join("latest");
    let name = std::fs::read_to_string(&marker).map_err(|_| {
        RunError::usage(format!("{}: no checkpoint to resume from (missing {})", dir.display(), marker.display()))
    })?;
    let path = dir.join("checkpoints").join(name.trim());
    if !path.is_file() {
        return Err(RunError::usage(format!("{}: the latest checkpoint {} is missing", dir.display(), path.display())));
    }
    Ok(path)
}

/// What a checkpoint was written with, kept beside it as `step_<N>.json`, so that a resume
/// can tell whether the run directory still agrees with it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CheckpointInfo {
    /// The environment step of the checkpoint.
    pub step: u64,
    /// Rows of `metrics.csv` written when it was taken (one per finished episode).
    pub episodes: u64,
    /// Rows of `evaluations.csv` written when it was taken.
    pub evaluations: u64,
    /// [`config_digest`] of the `config.toml` the run was trained with.
    pub config_digest: String,
}

/// The digest of a `config.toml`'s text, as [`CheckpointInfo::config_digest`] holds it.
pub fn config_digest(text: &str) -> String {
    uav_dynamics::digest::Digest::tagged_hex(text.as_bytes())
}

/// The [`CheckpointInfo`] beside checkpoint `ckpt`, when there is a readable one (runs
/// written before it existed have none).
pub fn checkpoint_info(ckpt: &Path) -> Option<CheckpointInfo> {
    let text = std::fs::read_to_string(ckpt.with_extension("json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Saves checkpoint `bytes` of step `info.step` and its [`CheckpointInfo`] in
/// `dir/checkpoints`, points `latest` at it and drops all but the newest
/// [`KEEP_CHECKPOINTS`].
pub fn save_checkpoint(dir: &Path, info: &CheckpointInfo, bytes: &[u8]) -> Result<()> {
    let ckdir = dir.join("checkpoints");
    crate::error::create_dir_all(&ckdir)?;
    let name = format!("step_{:010}.ckpt", info.step);
    let ckpt = ckdir.join(&name);
    uav_rl::policy::write_atomic(&ckpt, bytes)?;
    uav_rl::policy::write_atomic(&ckpt.with_extension("json"), serde_json::to_string(info)?.as_bytes())?;
    uav_rl::policy::write_atomic(&ckdir.join("latest"), name.as_bytes())?;
    let mut ckpts = checkpoint_files(&ckdir);
    ckpts.sort();
    for old in ckpts.iter().rev().skip(KEEP_CHECKPOINTS) {
        std::fs::remove_file(old).ok();
        std::fs::remove_file(old.with_extension("json")).ok();
    }
    Ok(())
}

fn checkpoint_files(ckdir: &Path) -> Vec<PathBuf> {
    match std::fs::read_dir(ckdir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "ckpt"))
            .collect(),
        Err(_) => Vec::new(),
    }
}

/// The checkpoints a resume of `dir` may start from, best first: the one `latest` names,
/// then the others kept, newest first (the fallbacks when a newer one is corrupt or ahead
/// of the CSV files).
pub fn resume_candidates(dir: &Path) -> Result<Vec<PathBuf>> {
    let latest = latest_checkpoint(dir);
    let mut others = checkpoint_files(&dir.join("checkpoints"));
    others.sort();
    others.reverse();
    let mut out = Vec::new();
    if let Ok(l) = &latest {
        out.push(l.clone());
    }
    out.extend(others.into_iter().filter(|p| latest.as_ref().map_or(true, |l| l != p)));
    if out.is_empty() {
        return Err(latest.err().unwrap_or_else(|| RunError::usage(format!("{}: no checkpoint", dir.display()))));
    }
    Ok(out)
}

/// The complete data rows of a CSV (lines ended by a newline, after the header); 0 when
/// there is no file.
pub fn csv_rows(path: &Path) -> u64 {
    match std::fs::read(path) {
        Ok(bytes) => (bytes.iter().filter(|&&b| b == b'\n').count() as u64).saturating_sub(1),
        Err(_) => 0,
    }
}

/// Opens a CSV for appending rows (writing `header` first when it is new or not
/// `append`).
pub fn open_csv(path: &Path, header: &str, append: bool) -> Result<BufWriter<File>> {
    let exists = append && path.is_file();
    let f = OpenOptions::new()
        .create(true)
        .append(exists)
        .write(true)
        .truncate(!exists)
        .open(path)
        .map_err(|e| RunError::io(path, format!("cannot open: {e}")))?;
    let mut w = BufWriter::new(f);
    if !exists {
        writeln!(w, "{header}").map_err(|e| RunError::io(path, e))?;
    }
    Ok(w)
}

/// Keeps the header and the first `rows` data rows of a CSV (rows written after the
/// checkpoint a run resumes from are written again).
pub fn truncate_csv(path: &Path, rows: usize) -> Result<()> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(()) };
    let kept: Vec<&str> = text.lines().take(rows + 1).collect();
    let mut out = kept.join("\n");
    out.push('\n');
    std::fs::write(path, out).map_err(|e| RunError::io(path, format!("cannot rewrite: {e}")))
}

/// The named columns of a run's `metrics.csv`, one vector per name (empty cells and `NaN`
/// read as NaN).
pub fn read_metric_columns(dir: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    read_csv_columns(&dir.join("metrics.csv"), names)
}

/// The named columns of a numeric CSV this crate writes (`metrics.csv`, `uav eval --trace`),
/// one vector per name; a missing column is an error naming the file.
pub fn read_csv_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let text = crate::error::read_to_string(path)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let cols = names
        .iter()
        .map(|n| {
            header
                .iter()
                .position(|h| h == n)
                .ok_or_else(|| RunError::failed(format!("{}: no column {n}", path.display())))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        for (o, &c) in out.iter_mut().zip(&cols) {
            o.push(f.get(c).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_round_trip_through_run_json() {
        let dir = std::env::temp_dir().join(format!("uav-rundir-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for kind in [
            RunKind::Single { task: "pendulum".into() },
            RunKind::Tilt { task: "landing".into(), stages: vec!["stage1-bc".into()] },
            RunKind::Group { group: "ftc".into(), members: vec![("lon".into(), "ftc-lon".into())] },
            RunKind::Planner { reward: "basic".into() },
        ] {
            write_kind(&dir, &kind).unwrap();
            assert_eq!(read_kind(&dir).unwrap(), kind);
        }
        std::fs::write(dir.join("run.json"), r#"{"format": 9, "kind": "single", "task": "x"}"#).unwrap();
        let e = read_kind(&dir).unwrap_err();
        assert!(e.is_usage() && e.to_string().contains("format 9"), "{e}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
