//! Training: a name (a task or a group of tasks) and the command line's overrides become a
//! run directory, which can be resumed from its newest checkpoint.
//!
//! What kind of run a name makes is decided once, here, from the registry and the
//! resolved config, and recorded in the directory's `run.json`; resuming reads it back:
//!
//! - a task: one run ([`single`]), or, when its config has a `[tilt]` section, one sub-run
//!   per TILT stage ([`tilt`]);
//! - a group (`ftc`): one sub-run per member task ([`group`]).

pub mod group;
pub mod progress;
pub mod single;
pub mod tilt;

use std::path::{Path, PathBuf};

use serde::Serialize;
use uav_rl::tasks::registry;

use crate::config::{self, Overrides, RunConfig};
use crate::error::{Result, RunError};
use crate::lock::RunLock;
use crate::progress::Progress;
use crate::rundir::{self, RunKind};
use crate::stop::StopToken;

/// How the caller follows and stops long work: where progress goes, the label that names
/// this piece of work among others (a run of a grid), and the token that stops it.
#[derive(Debug, Clone)]
pub struct Control {
    /// Where progress goes.
    pub progress: Progress,
    /// Names this work among others in the progress display; empty when it is alone.
    pub label: String,
    /// Raised, it stops the work at the next step with a checkpoint.
    pub stop: StopToken,
}

impl Default for Control {
    fn default() -> Self {
        Self { progress: crate::progress::silent(), label: String::new(), stop: StopToken::new() }
    }
}

impl Control {
    /// The same progress and stop token, another label.
    pub fn labelled(&self, label: impl Into<String>) -> Self {
        Self { label: label.into(), ..self.clone() }
    }

    /// The same stop token, no progress display.
    pub fn quiet(&self) -> Self {
        Self { progress: crate::progress::silent(), label: String::new(), stop: self.stop.clone() }
    }
}

/// Options of a training.
#[derive(Debug, Clone, Default)]
pub struct TrainOptions {
    /// Where to write the run; `None` picks [`rundir::default_run_dir`].
    pub out: Option<PathBuf>,
    /// Overwrite an existing run directory.
    pub force: bool,
    /// Progress and stopping.
    pub control: Control,
}

/// What a finished (or interrupted) training reports.
#[derive(Debug, Clone, Serialize)]
pub struct TrainSummary {
    /// The run directory.
    pub run_dir: PathBuf,
    /// Whether the whole budget ran (false: interrupted, resumable).
    pub complete: bool,
    /// Environment steps taken (over every stage or member).
    pub steps: u64,
    /// Mean return of the last evaluation.
    pub final_mean_return: Option<f64>,
    /// Wall-clock seconds of this invocation.
    pub wall_s: f64,
    /// The sub-runs (TILT's stages, a group's members) by name, for runs made of several.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<(String, TrainSummary)>,
}

/// What `uav train NAME` trains.
#[derive(Debug, Clone, Copy)]
pub enum Trainable {
    /// A registered task.
    Task(&'static registry::TaskInfo),
    /// A registered group of tasks.
    Group(&'static registry::GroupInfo),
}

impl Trainable {
    /// The task or group called `name`.
    pub fn find(name: &str) -> Result<Self> {
        if let Some(g) = registry::group(name) {
            return Ok(Trainable::Group(g));
        }
        registry::info(name)
            .map(Trainable::Task)
            .map_err(|_| RunError::usage(format!("unknown task '{name}' (accepted: {})", trainable_names().join(", "))))
    }
}

/// Every name `uav train` accepts besides the planner: the tasks, then the groups.
pub fn trainable_names() -> Vec<&'static str> {
    registry::TASKS.iter().map(|t| t.name).chain(registry::GROUPS.iter().map(|g| g.name)).collect()
}

/// The configs a training of `name` with `overrides` writes, each with the sub-directory
/// it goes to (empty for the run's own), checked: what a reuse check compares against.
pub fn resolve_all(name: &str, overrides: &Overrides) -> Result<Vec<(String, RunConfig)>> {
    match Trainable::find(name)? {
        Trainable::Task(t) => Ok(vec![(String::new(), config::resolve(t.name, overrides)?)]),
        Trainable::Group(g) => {
            g.members.iter().map(|(sub, task)| Ok((sub.to_string(), config::resolve(task, overrides)?))).collect()
        }
    }
}

/// Starts a new training of `name` (a task or a group).
pub fn train(name: &str, overrides: &Overrides, opts: &TrainOptions) -> Result<TrainSummary> {
    match Trainable::find(name)? {
        Trainable::Group(g) => group::train(g, overrides, opts),
        Trainable::Task(t) => {
            let config = config::resolve(t.name, overrides)?;
            let dir =
                opts.out.clone().unwrap_or_else(|| rundir::default_run_dir(&config.task, &config.algo, config.seed));
            RunLock::check_free(&dir)?;
            rundir::prepare(&dir, opts.force)?;
            let _lock = RunLock::acquire(&dir)?;
            if config.tilt.is_some() {
                tilt::start(&dir, &config, &opts.control)
            } else {
                single::start(&dir, &config, &opts.control)
            }
        }
    }
}

/// Continues the training in `dir` from its newest checkpoint (a complete run or stage is
/// left as it is).
pub fn resume(dir: &Path, control: &Control) -> Result<TrainSummary> {
    let kind = rundir::read_kind(dir)?;
    let _lock = match kind {
        RunKind::Planner { .. } => None,
        _ => Some(RunLock::acquire(dir)?),
    };
    match kind {
        RunKind::Single { .. } => single::resume(dir, control),
        RunKind::Tilt { .. } => tilt::resume(dir, control),
        RunKind::Group { .. } => group::resume(dir, control),
        RunKind::Planner { .. } => Err(RunError::usage(format!(
            "'{}' is a planner's directory; a planner's training is not resumed (train it again with --force)",
            dir.display()
        ))),
    }
}

/// Whether `dir` holds a complete training of `name` with exactly these overrides (what a
/// grid of runs reuses).
pub fn is_complete(dir: &Path, name: &str, overrides: &Overrides) -> Result<bool> {
    let configs = resolve_all(name, overrides)?;
    Ok(configs.iter().all(|(sub, c)| rundir::is_complete_with(&dir.join(sub), &c.to_toml()))
        && rundir::status(dir) == "complete")
}

/// Whether `dir` holds a checkpoint of a training of `name` with exactly these overrides.
pub fn is_resumable(dir: &Path, name: &str, overrides: &Overrides) -> Result<bool> {
    let configs = resolve_all(name, overrides)?;
    let top = &configs[0];
    let text = top.1.to_toml();
    let same = |sub: &str| std::fs::read_to_string(dir.join(sub).join("config.toml")).is_ok_and(|t| t == text);
    Ok(match rundir::read_kind(dir) {
        Ok(RunKind::Group { .. }) => configs
            .iter()
            .all(|(sub, c)| std::fs::read_to_string(dir.join(sub).join("config.toml")).is_ok_and(|t| t == c.to_toml())),
        Ok(RunKind::Tilt { .. }) => same(""),
        Ok(RunKind::Single { .. }) => rundir::is_resumable_with(dir, &text),
        _ => false,
    })
}
