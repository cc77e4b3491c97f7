//! A group of tasks trained into one directory, one ordinary run per member (the
//! fault-tolerant controller: `lon/` and `lat/`), each with the same overrides:
//!
//! ```text
//! RUN/
//!   run.json      {"kind": "group", "group": "ftc", "members": [["lon", "ftc-lon"], ["lat", "ftc-lat"]]}
//!   status.json   "complete" once every member is
//!   lon/          a complete `uav train ftc-lon` run
//!   lat/          a complete `uav train ftc-lat` run
//! ```
//!
//! Each member can be resumed, evaluated and reused on its own.

use std::path::Path;
use std::time::Instant;

use uav_rl::tasks::registry::GroupInfo;

use super::{Control, TrainOptions, TrainSummary, single};
use crate::config::{self, Overrides};
use crate::error::{Result, RunError};
use crate::rundir::{self, RunKind};

/// Trains every member of `group` into a new run directory.
pub fn train(group: &GroupInfo, overrides: &Overrides, opts: &TrainOptions) -> Result<TrainSummary> {
    // Every member's config is resolved before anything is written, so a bad value fails
    // at once.
    let configs = group
        .members
        .iter()
        .map(|(sub, task)| Ok((*sub, config::resolve(task, overrides)?)))
        .collect::<Result<Vec<_>>>()?;
    let first = &configs[0].1;
    let dir = opts.out.clone().unwrap_or_else(|| rundir::default_run_dir(group.name, &first.algo, first.seed));
    crate::lock::RunLock::check_free(&dir)?;
    rundir::prepare(&dir, opts.force)?;
    let _lock = crate::lock::RunLock::acquire(&dir)?;
    let members = group.members.iter().map(|(s, t)| (s.to_string(), t.to_string())).collect();
    rundir::write_kind(&dir, &RunKind::Group { group: group.name.into(), members })?;
    for (sub, config) in &configs {
        let sdir = dir.join(sub);
        rundir::prepare(&sdir, true)?;
        rundir::write_kind(&sdir, &RunKind::Single { task: config.task.clone() })?;
        crate::error::write(&sdir.join("config.toml"), config.to_toml())?;
    }
    members_loop(&dir, &opts.control, |sub, control| {
        let config = &configs.iter().find(|(s, _)| *s == sub).expect("a member").1;
        single::start(&dir.join(sub), config, control)
    })
}

/// Continues the group in `dir`: complete members are kept, the rest resume.
pub fn resume(dir: &Path, control: &Control) -> Result<TrainSummary> {
    let RunKind::Group { members, .. } = rundir::read_kind(dir)? else {
        return Err(RunError::usage(format!("'{}' is not a group of runs", dir.display())));
    };
    let subs: Vec<String> = members.into_iter().map(|(s, _)| s).collect();
    members_loop_owned(dir, &subs, control)
}

fn members_loop_owned(dir: &Path, subs: &[String], control: &Control) -> Result<TrainSummary> {
    run_members(dir, subs.iter().map(String::as_str), control, |sub, control| single::resume(&dir.join(sub), control))
}

fn members_loop(
    dir: &Path,
    control: &Control,
    start: impl FnMut(&str, &Control) -> Result<TrainSummary>,
) -> Result<TrainSummary> {
    let subs: Vec<String> = match rundir::read_kind(dir)? {
        RunKind::Group { members, .. } => members.into_iter().map(|(s, _)| s).collect(),
        _ => Vec::new(),
    };
    run_members(dir, subs.iter().map(String::as_str), control, start)
}

fn run_members<'a>(
    dir: &Path,
    subs: impl Iterator<Item = &'a str>,
    control: &Control,
    mut train: impl FnMut(&str, &Control) -> Result<TrainSummary>,
) -> Result<TrainSummary> {
    let t0 = Instant::now();
    let (mut steps, mut parts, mut complete) = (0, Vec::new(), true);
    rundir::write_status(dir, serde_json::json!({ "status": "running" }))?;
    for sub in subs {
        if control.stop.is_stopped() {
            complete = false;
            break;
        }
        let s = train(sub, &control.labelled(sub))?;
        steps += s.steps;
        complete &= s.complete;
        parts.push((sub.to_string(), s));
        if !complete {
            break;
        }
    }
    rundir::write_status(dir, serde_json::json!({ "status": if complete { "complete" } else { "interrupted" } }))?;
    Ok(TrainSummary {
        run_dir: dir.to_path_buf(),
        complete,
        steps,
        final_mean_return: None,
        wall_s: t0.elapsed().as_secs_f64(),
        parts,
    })
}
