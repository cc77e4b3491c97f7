//! `uav bench tasks`: how long the thesis's slowest trainings take, as a user runs them.
//! Each task trains exactly what `uav train TASK --seed S` trains (its default algorithm,
//! preset, budget, evaluations, checkpoints and logging) into a scratch run directory that
//! is removed afterwards; the figures are wall time, episodes, environment steps and steps
//! per second. Path following is 2,000 episodes; formation is its curriculum of 3 x 2,000
//! episodes, so the full benchmark takes tens of minutes: `--episodes` shortens every task
//! to that budget for a quick look.

use std::fmt;
use std::path::Path;
use std::time::Instant;

use crate::config::Overrides;
use crate::error::{Result, RunError};
use crate::train::{self, Control, TrainOptions};

/// The tasks measured by default, slowest last.
pub const TASKS: &[&str] = &["path-following", "formation"];

/// One task's measurement.
#[derive(Debug, Clone)]
pub struct TaskRow {
    /// Task name.
    pub task: String,
    /// The `uav train` command line that trains the same thing.
    pub command: String,
    /// Episodes run (from `metrics.csv`, one line per episode).
    pub episodes: u64,
    /// Environment steps.
    pub steps: u64,
    /// Wall-clock seconds of the whole training (acting, updates, evaluations, checkpoints,
    /// logs).
    pub wall_s: f64,
}

impl TaskRow {
    /// Environment steps per second over the whole training.
    pub fn steps_per_s(&self) -> f64 {
        self.steps as f64 / self.wall_s.max(1e-9)
    }
}

impl fmt::Display for TaskRow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:<15} {:>6} episodes {:>10} steps {:>9.1} s ({:>5.1} min) {:>8.0} steps/s  ({})",
            self.task,
            self.episodes,
            self.steps,
            self.wall_s,
            self.wall_s / 60.0,
            self.steps_per_s(),
            self.command
        )
    }
}

/// Episodes recorded in a run's `metrics.csv` (every line after the header is one).
fn episodes_of(run_dir: &Path) -> u64 {
    std::fs::read_to_string(run_dir.join("metrics.csv"))
        .map(|s| s.lines().skip(1).filter(|l| !l.trim().is_empty()).count() as u64)
        .unwrap_or(0)
}

/// Trains every task in `tasks` under `scratch` (cleared per task), one after the other on
/// this thread, reporting and stopping through `control`; `on_row` sees each row as it is
/// measured. A training stopped before its budget ends the benchmark with an error.
pub fn tasks(
    tasks: &[&str],
    seed: u64,
    episodes: Option<u64>,
    scratch: &Path,
    control: &Control,
    mut on_row: impl FnMut(&TaskRow),
) -> Result<Vec<TaskRow>> {
    for t in tasks {
        if !TASKS.contains(t) {
            return Err(RunError::usage(format!("invalid value '{t}' for '--tasks' (accepted: {})", TASKS.join(", "))));
        }
    }
    if episodes == Some(0) {
        return Err(RunError::usage("invalid value '0' for '--episodes' (accepted: an integer >= 1)"));
    }
    let mut rows = Vec::new();
    for &task in tasks {
        let dir = scratch.join(task);
        let o = Overrides { seed: Some(seed), episodes, ..Overrides::default() };
        let t0 = Instant::now();
        let summary =
            train::train(task, &o, &TrainOptions { out: Some(dir.clone()), force: true, control: control.clone() })?;
        let wall_s = t0.elapsed().as_secs_f64();
        if !summary.complete {
            return Err(RunError::failed(format!("the {task} training was interrupted; no figure is reported")));
        }
        let mut command = format!("uav train {task} --seed {seed}");
        if let Some(n) = episodes {
            command.push_str(&format!(" --episodes {n}"));
        }
        let row = TaskRow { task: task.into(), command, episodes: episodes_of(&dir), steps: summary.steps, wall_s };
        on_row(&row);
        rows.push(row);
        std::fs::remove_dir_all(&dir).ok();
    }
    Ok(rows)
}
