//! `uav view`: the run's Rerun recording in the Rerun viewer.
//!
//! The recordings are written by the `rerun` crate 0.36, so the viewer must be 0.36 too:
//! the `rerun` command that `pip install rerun-sdk==0.36.*` installs. It is looked up as
//! `$UAV_RERUN` when set, else `rerun` on the `PATH`.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::{Context, Result, RunError};

/// The viewer's minor version that reads our recordings.
pub const RERUN_MINOR: &str = "0.36";

/// How to get the matching viewer.
pub fn install_hint() -> String {
    format!("install the matching viewer with: pip install 'rerun-sdk=={RERUN_MINOR}.*'  (then run: rerun FILE.rrd)")
}

/// The `.rrd` files of `target`: the file itself, or a directory's `log.rrd` followed by
/// the logs of its resumed segments (`log-from-step-N.rrd`) in order.
pub fn recordings(target: &Path) -> Result<Vec<PathBuf>> {
    if target.is_file() {
        if target.extension().is_some_and(|e| e == "rrd") {
            return Ok(vec![target.to_path_buf()]);
        }
        return Err(RunError::usage(format!(
            "'{}' is not a Rerun recording (accepted: an .rrd file or a run directory)",
            target.display()
        )));
    }
    if !target.is_dir() {
        return Err(RunError::usage(format!(
            "'{}' does not exist (accepted: a run directory, an evaluation directory or an .rrd file)",
            target.display()
        )));
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(target)
        .with_context(|| format!("cannot list {}", target.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "rrd"))
        .collect();
    // `log.rrd` first, then the resumed segments by their starting step.
    files.sort_by_key(|p| {
        let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
        let step = stem.strip_prefix("log-from-step-").and_then(|n| n.parse::<u64>().ok());
        (stem != "log", step.unwrap_or(u64::MAX), stem)
    });
    if files.is_empty() {
        let evals = target.join("eval");
        let hint =
            if evals.is_dir() { format!("; evaluations are in {}/<name>", evals.display()) } else { String::new() };
        return Err(RunError::usage(format!(
            "'{}' holds no Rerun recording (no .rrd file; was it written with log.rerun = false?){hint}",
            target.display()
        )));
    }
    Ok(files)
}

/// The MCAP logs of `target` (a run or evaluation directory, or an `.mcap` file), each with
/// the Foxglove layout file written beside it when it closed.
pub fn foxglove_layouts(target: &Path) -> Result<Vec<(PathBuf, PathBuf)>> {
    let logs: Vec<PathBuf> = if target.is_file() && target.extension().is_some_and(|e| e == "mcap") {
        vec![target.to_path_buf()]
    } else {
        recordings(target)
            .map_err(|_| {
                RunError::usage(format!(
                    "'{}' holds no recording (accepted: a run directory, an evaluation directory or an .mcap file)",
                    target.display()
                ))
            })?
            .iter()
            .map(|rrd| rrd.with_extension("mcap"))
            .filter(|m| m.is_file())
            .collect()
    };
    let mut out = Vec::new();
    for mcap in logs {
        let layout = crate::sinks::foxglove_layout::path_for(&mcap);
        if !layout.is_file() {
            return Err(RunError::usage(format!(
                "'{}' has no Foxglove layout beside it ('{}' is written when the recording closes; was the run interrupted or written by an older version?)",
                mcap.display(),
                layout.display()
            )));
        }
        out.push((mcap, layout));
    }
    if out.is_empty() {
        return Err(RunError::usage(format!(
            "'{}' holds no MCAP log (was it written with log.mcap = false?)",
            target.display()
        )));
    }
    Ok(out)
}

fn viewer() -> PathBuf {
    std::env::var_os("UAV_RERUN").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("rerun"))
}

/// Starts the viewer on `target`'s recordings (or prints the command when `print_only`).
pub fn view(target: &Path, print_only: bool) -> Result<()> {
    let files = recordings(target)?;
    let bin = viewer();
    let shown: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    if print_only {
        println!("{} {}", bin.display(), shown.join(" "));
        return Ok(());
    }
    let version = match Command::new(&bin).arg("--version").output() {
        Ok(out) => String::from_utf8_lossy(&out.stdout).trim().to_string(),
        Err(_) => {
            return Err(RunError::failed(format!(
                "the Rerun viewer ('{}') is not installed or not on PATH; {}",
                bin.display(),
                install_hint()
            )));
        }
    };
    if !version.contains(&format!(" {RERUN_MINOR}.")) {
        return Err(RunError::failed(format!(
            "'{}' is {version}, but these recordings need Rerun {RERUN_MINOR}; {}",
            bin.display(),
            install_hint()
        )));
    }
    eprintln!("opening {} in {version}", shown.join(", "));
    let status = Command::new(&bin).args(&files).status().with_context(|| format!("cannot start {}", bin.display()))?;
    if !status.success() {
        return Err(RunError::failed(format!("the Rerun viewer exited with {status}")));
    }
    Ok(())
}
