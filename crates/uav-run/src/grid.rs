//! The one grid runner behind the reproductions and sweeps: a list of trainings (a task
//! or a group, its overrides, its directory) run in parallel, one per core by default.
//!
//! Every configuration is resolved before any training starts, so a bad value fails at
//! once. A directory that already holds a complete training with exactly the same
//! configuration is reused, one with a checkpoint of it is resumed, the rest train from
//! the start. Each job trains with its own seeded generators, so its bytes do not depend on
//! how many run beside it. The stop token stops the trainings in progress with checkpoints
//! and starts no new ones.

use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

use crate::config::Overrides;
use crate::error::{Result, RunError};
use crate::train::{self, Control, TrainOptions, TrainSummary};

/// One training of the grid.
#[derive(Debug, Clone)]
pub struct Job {
    /// How progress lines name it (`td3 seed 3`).
    pub label: String,
    /// Its run directory.
    pub dir: PathBuf,
    /// The task or group (`uav train NAME`).
    pub name: String,
    /// Its overrides (`--algo`, `--seed`, `--set` ...).
    pub overrides: Overrides,
}

/// What happened to a job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Trained from the start.
    Trained,
    /// Continued from its checkpoint.
    Resumed,
    /// Already complete: nothing was run.
    Reused,
    /// Stopped before the end (resumable).
    Interrupted,
    /// Not started: stopping was asked first.
    NotStarted,
}

impl Outcome {
    /// The word a report prints.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Trained => "trained",
            Outcome::Resumed => "resumed",
            Outcome::Reused => "reused",
            Outcome::Interrupted => "interrupted",
            Outcome::NotStarted => "not started",
        }
    }

    /// Whether the run still has work to do: interrupted (it has a checkpoint) or not
    /// started. The same command resumes it.
    pub fn is_unfinished(self) -> bool {
        matches!(self, Outcome::Interrupted | Outcome::NotStarted)
    }
}

/// Serialises an [`Outcome`] as the word reports print (`"not started"`), which is what
/// `uav sweep --json` and its CSV carry.
pub fn serialize_outcome_name<S: serde::Serializer>(o: &Outcome, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(o.name())
}

/// A job's result.
#[derive(Debug, Clone, Serialize)]
pub struct Done {
    /// The run directory.
    pub dir: PathBuf,
    /// What happened.
    pub outcome: Outcome,
    /// What the training reported, when one ran.
    pub summary: Option<TrainSummary>,
}

impl Done {
    /// Wall time of this invocation's training (s; 0 when nothing ran).
    pub fn wall_s(&self) -> f64 {
        self.summary.as_ref().map(|s| s.wall_s).unwrap_or(0.0)
    }

    /// Environment steps of this invocation's training.
    pub fn steps(&self) -> u64 {
        self.summary.as_ref().map(|s| s.steps).unwrap_or(0)
    }
}

/// Runs every job on `threads` threads; returns the results in job order (the first error
/// of any job, after every job has finished). A line per finished job goes to the
/// progress display.
pub fn run(jobs: &[Job], threads: usize, control: &Control) -> Result<Vec<Done>> {
    for j in jobs {
        train::resolve_all(&j.name, &j.overrides)?;
    }
    let t0 = Instant::now();
    let runs = crate::progress::Runs::new(&control.progress, jobs.len());
    let results = crate::parallel::run(
        jobs,
        threads,
        |_, job| one(job, &control.labelled(job.label.clone())),
        |i, r| {
            let job = &jobs[i];
            let line = match r {
                Ok(d) if d.wall_s() > 0.0 => format!(
                    "[{:>6.0} s] {}: {} {} steps in {:.1} s ({:.0} steps/s)",
                    t0.elapsed().as_secs_f64(),
                    job.label,
                    d.outcome.name(),
                    d.steps(),
                    d.wall_s(),
                    d.steps() as f64 / d.wall_s()
                ),
                Ok(d) => format!("{}: {}", job.label, d.outcome.name()),
                Err(e) => format!("{}: failed: {e}", job.label),
            };
            runs.done(&line);
        },
    );
    runs.finish();
    results.into_iter().collect()
}

/// [`run`] for work that needs every run complete (a reproduction reads them all): when
/// stopping was asked before they were, the error says how many are unfinished and that
/// the same command resumes them, instead of the first missing file.
pub fn run_complete(jobs: &[Job], threads: usize, control: &Control) -> Result<Vec<Done>> {
    let done = run(jobs, threads, control)?;
    require_complete(done.iter().map(|d| d.outcome))?;
    Ok(done)
}

/// [`RunError::Interrupted`], saying how many runs are unfinished and that the same command
/// resumes them, when any of `outcomes` is; what a reproduction and `uav sweep` end with
/// after Ctrl-C.
pub fn require_complete(outcomes: impl IntoIterator<Item = Outcome>) -> Result<()> {
    let (mut unfinished, mut total) = (0, 0);
    for o in outcomes {
        unfinished += usize::from(o.is_unfinished());
        total += 1;
    }
    if unfinished > 0 {
        return Err(RunError::Interrupted(format!(
            "stopped with {unfinished} of {total} runs unfinished (each interrupted one has a checkpoint): run the same command again to resume"
        )));
    }
    Ok(())
}

fn one(job: &Job, control: &Control) -> Result<Done> {
    let dir = job.dir.clone();
    if train::is_complete(&dir, &job.name, &job.overrides)? {
        return Ok(Done { dir, outcome: Outcome::Reused, summary: None });
    }
    if control.stop.is_stopped() {
        return Ok(Done { dir, outcome: Outcome::NotStarted, summary: None });
    }
    let (summary, outcome) = if train::is_resumable(&dir, &job.name, &job.overrides)? {
        (train::resume(&dir, control)?, Outcome::Resumed)
    } else {
        let opts = TrainOptions { out: Some(dir.clone()), force: true, control: control.clone() };
        (train::train(&job.name, &job.overrides, &opts)?, Outcome::Trained)
    };
    let outcome = if summary.complete { outcome } else { Outcome::Interrupted };
    Ok(Done { dir, outcome, summary: Some(summary) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stopping_before_the_runs_are_complete_is_an_interruption_not_a_missing_file() {
        let dir = std::env::temp_dir().join(format!("uav-grid-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let control = Control::default();
        control.stop.stop();
        let jobs = vec![Job {
            label: "pendulum seed 0".into(),
            dir: dir.join("pendulum-0"),
            name: "pendulum".into(),
            overrides: Overrides { seed: Some(0), ..Overrides::default() },
        }];
        let done = run(&jobs, 1, &control).unwrap();
        assert_eq!(done[0].outcome, Outcome::NotStarted);
        let e = run_complete(&jobs, 1, &control).unwrap_err();
        assert!(e.is_interrupted() && !e.is_usage(), "{e}");
        assert!(e.to_string().contains("1 of 1 runs unfinished"), "{e}");
        assert!(e.context("reproducing table-4.1").is_interrupted());
        assert!(!RunError::failed("no").is_interrupted());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
