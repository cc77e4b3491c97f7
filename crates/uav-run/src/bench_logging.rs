//! `uav bench logging`: what the sinks cost a training run. Each task trains the same
//! budget three times, one after the other on one thread: with no logs at all, with the
//! default logging (`[log]` defaults: metrics of every episode, full trajectories of every
//! 50th, MCAP + Rerun + plots), and with every episode's trajectory logged. The figures are
//! wall time, environment steps per second, the overhead against no logs, and the sizes of
//! the files written.

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::Result;

use crate::config::Overrides;
use crate::train::{self, TrainOptions};

/// One task's budget in the benchmark.
#[derive(Debug, Clone, Copy)]
pub struct LoggingCase {
    /// Task name.
    pub task: &'static str,
    /// `--steps` for the run, when the task is budgeted in steps.
    pub steps: Option<u64>,
    /// `--episodes` for the run, when the task is budgeted in episodes.
    pub episodes: Option<u64>,
    /// Further `--set` overrides.
    pub sets: &'static [&'static str],
}

/// The default cases: each task's default training settings on a budget of seconds to a
/// minute, with learning on for most of it (Pendulum's learning starts earlier than its
/// default 10,000 steps so that the short run learns as a long one does).
pub const CASES: &[LoggingCase] = &[
    LoggingCase { task: "pendulum", steps: Some(5_000), episodes: None, sets: &["train.learning_starts=1000"] },
    LoggingCase { task: "path-following", steps: None, episodes: Some(200), sets: &[] },
    LoggingCase { task: "formation", steps: None, episodes: Some(100), sets: &[] },
];

/// One measured variant.
#[derive(Debug, Clone)]
pub struct LoggingRow {
    /// Task.
    pub task: String,
    /// `off`, `default` or `every-episode`.
    pub variant: &'static str,
    /// Environment steps.
    pub steps: u64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Wall time of the `off` variant of the same task, s.
    pub baseline_s: f64,
    /// Bytes of `log.mcap` and `log.rrd`.
    pub mcap_bytes: u64,
    /// See `mcap_bytes`.
    pub rrd_bytes: u64,
}

impl fmt::Display for LoggingRow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:<15} {:<14} {:>8} steps {:>8.2} s {:>9.0} steps/s  overhead {:>+6.1} %  log.mcap {:>9} B  log.rrd {:>9} B",
            self.task,
            self.variant,
            self.steps,
            self.wall_s,
            self.steps as f64 / self.wall_s.max(1e-9),
            100.0 * (self.wall_s / self.baseline_s.max(1e-9) - 1.0),
            self.mcap_bytes,
            self.rrd_bytes
        )
    }
}

fn size(p: &Path) -> u64 {
    std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)
}

/// Runs every case in `cases` under `scratch` (cleared per run); `on_row` sees each row.
pub fn logging(
    cases: &[LoggingCase],
    seed: u64,
    scratch: &Path,
    mut on_row: impl FnMut(&LoggingRow),
) -> Result<Vec<LoggingRow>> {
    let variants: [(&'static str, &[&str]); 3] = [
        ("off", &["log.mcap=false", "log.rerun=false", "log.plots=false", "log.trajectory_every=0"]),
        ("default", &[]),
        ("every-episode", &["log.trajectory_every=1"]),
    ];
    let mut rows = Vec::new();
    for case in cases {
        let mut baseline = f64::NAN;
        for (variant, sets) in variants {
            let dir: PathBuf = scratch.join(format!("{}-{variant}", case.task));
            let o = Overrides {
                seed: Some(seed),
                steps: case.steps,
                episodes: case.episodes,
                // Periodic evaluations and checkpoints are the same work in every variant; they
                // are switched off so the difference is the logging alone.
                sets: ["train.eval_every=0", "train.checkpoint_every=0"]
                    .iter()
                    .chain(case.sets.iter())
                    .chain(sets.iter())
                    .map(|s| s.to_string())
                    .collect(),
                ..Overrides::default()
            };
            let t0 = Instant::now();
            let summary = train::train(
                case.task,
                &o,
                &TrainOptions { out: Some(dir.clone()), force: true, control: Default::default() },
            )?;
            let wall_s = t0.elapsed().as_secs_f64();
            if variant == "off" {
                baseline = wall_s;
            }
            let row = LoggingRow {
                task: case.task.into(),
                variant,
                steps: summary.steps,
                wall_s,
                baseline_s: baseline,
                mcap_bytes: size(&dir.join("log.mcap")),
                rrd_bytes: size(&dir.join("log.rrd")),
            };
            on_row(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}
