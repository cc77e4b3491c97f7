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

/// The files of `target` that end in `.ext`: the file itself, or a directory's `log.ext`
/// followed by the logs of its resumed segments (`log-from-step-N.ext`) in order. `what`
/// names them in errors (`a Rerun recording`), `flag` is the setting that turns them off.
fn logs(target: &Path, ext: &str, what: &str, flag: &str) -> Result<Vec<PathBuf>> {
    let accepted = format!("accepted: a run directory, an evaluation directory or an .{ext} file");
    if target.is_file() {
        if target.extension().is_some_and(|e| e == ext) {
            return Ok(vec![target.to_path_buf()]);
        }
        return Err(RunError::usage(format!("'{}' is not {what} ({accepted})", target.display())));
    }
    if !target.is_dir() {
        return Err(RunError::usage(format!("'{}' does not exist ({accepted})", target.display())));
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(target)
        .with_context(|| format!("cannot list {}", target.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort_by_key(|p| segment_order(p));
    if files.is_empty() {
        let evals = target.join("eval");
        let hint =
            if evals.is_dir() { format!("; evaluations are in {}/<name>", evals.display()) } else { String::new() };
        return Err(RunError::usage(format!(
            "'{}' holds no {} (no .{ext} file; was it written with {flag} = false?){hint}",
            target.display(),
            what.trim_start_matches("a ").trim_start_matches("an ")
        )));
    }
    Ok(files)
}

/// The `.rrd` files of `target`: the file itself, or a directory's `log.rrd` followed by
/// the logs of its resumed segments (`log-from-step-N.rrd`) in order.
pub fn recordings(target: &Path) -> Result<Vec<PathBuf>> {
    logs(target, "rrd", "a Rerun recording", "log.rerun")
}

/// The MCAP logs of `target` (a run or evaluation directory, or an `.mcap` file) with the
/// Foxglove layout file written beside each when it closed (`None`: the log has none, as a
/// run killed before the close or written by an older version).
pub fn foxglove_layouts(target: &Path) -> Result<Vec<(PathBuf, Option<PathBuf>)>> {
    Ok(logs(target, "mcap", "an MCAP log", "log.mcap")?
        .into_iter()
        .map(|mcap| {
            let layout = crate::sinks::foxglove_layout::path_for(&mcap);
            let layout = layout.is_file().then_some(layout);
            (mcap, layout)
        })
        .collect())
}

/// `log.*` first, then the resumed segments `log-from-step-N.*` by their starting step.
fn segment_order(p: &Path) -> (bool, u64, String) {
    let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or_default().to_string();
    let step = stem.strip_prefix("log-from-step-").and_then(|n| n.parse::<u64>().ok());
    (stem != "log", step.unwrap_or(u64::MAX), stem)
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
