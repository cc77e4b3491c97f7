//! The thesis's results, reproduced: each figure or table is one file here and one line of
//! [`FIGURES`]. A reproduction trains its runs through the grid runner (complete runs are
//! reused, interrupted ones resumed), evaluates them and writes CSV, PNG and
//! `summary.json` beside the thesis's figures.

pub mod fig_4_28;
pub mod fig_4_4;
pub mod fig_4_4_report;
pub mod fig_5_3;
pub mod fig_5_3_peer;
pub mod fig_5_3_plots;
pub mod table_3_3;
pub mod table_4_1;
pub mod table_4_1_report;

use std::path::PathBuf;

use crate::error::{Result, RunError};
use crate::train::Control;

/// What a reproduction is asked; each takes the options it documents and refuses the rest.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// `--seeds`: the seeds of every variant.
    pub seeds: Option<Vec<u64>>,
    /// `--seed`: the one seed of a reproduction that trains once.
    pub seed: Option<u64>,
    /// `--episodes`: training episodes (per run, per phase or per curriculum case).
    pub episodes: Option<u64>,
    /// `--cases`: curriculum cases.
    pub cases: Option<u64>,
    /// `--variants`: the compared variants.
    pub variants: Option<String>,
    /// `--trials`: evaluation trials per cell.
    pub trials: Option<u32>,
    /// `--set KEY=VALUE` of every run.
    pub sets: Vec<String>,
    /// `--peer`: the peer implementation to train beside ours (`sb3`).
    pub peer: Option<String>,
    /// Where the runs, CSVs and PNGs go.
    pub out: PathBuf,
    /// Trainings at once.
    pub jobs: usize,
    /// Progress and stopping.
    pub control: Control,
}

/// What a reproduction reports: a text for the terminal and the same as JSON.
pub trait Report: std::fmt::Debug {
    /// The report as text: ours beside the thesis's.
    fn text(&self) -> String;
    /// The report as JSON.
    fn json(&self) -> serde_json::Value;
}

/// One reproducible result.
#[derive(Debug, Clone, Copy)]
pub struct Figure {
    /// Its name (`uav reproduce NAME`).
    pub name: &'static str,
    /// One line saying what it is.
    pub summary: &'static str,
    /// The options it takes (the others are refused).
    pub options: &'static [&'static str],
    /// Runs it.
    pub run: fn(&Options) -> Result<Box<dyn Report>>,
}

/// Every reproduction.
pub const FIGURES: &[Figure] =
    &[table_3_3::FIGURE, fig_4_4::FIGURE, table_4_1::FIGURE, fig_4_28::FIGURE, fig_5_3::FIGURE];

/// The names of the options that are set.
fn given(o: &Options) -> Vec<&'static str> {
    let mut v = Vec::new();
    if o.seeds.is_some() {
        v.push("seeds");
    }
    if o.seed.is_some() {
        v.push("seed");
    }
    if o.episodes.is_some() {
        v.push("episodes");
    }
    if o.cases.is_some() {
        v.push("cases");
    }
    if o.variants.is_some() {
        v.push("variants");
    }
    if o.trials.is_some() {
        v.push("trials");
    }
    if !o.sets.is_empty() {
        v.push("set");
    }
    if o.peer.is_some() {
        v.push("peer");
    }
    v
}

/// Runs the reproduction called `name`.
pub fn reproduce(name: &str, o: &Options) -> Result<Box<dyn Report>> {
    let fig = FIGURES.iter().find(|f| f.name == name).ok_or_else(|| {
        let names: Vec<&str> = FIGURES.iter().map(|f| f.name).collect();
        RunError::usage(format!("invalid value '{name}' for what to reproduce (accepted: {})", names.join(", ")))
    })?;
    if let Some(bad) = given(o).into_iter().find(|g| !fig.options.contains(g)) {
        let takes: Vec<String> = fig.options.iter().map(|t| format!("--{t}")).collect();
        return Err(RunError::usage(format!("--{bad} does not apply to {name} (it takes {})", takes.join(", "))));
    }
    if o.jobs == 0 {
        return Err(RunError::usage("invalid value '0' for '--jobs' (accepted: an integer >= 1)"));
    }
    (fig.run)(o)
}

/// The seeds asked, or `default`; an empty list is refused.
fn seeds(o: &Options, default: std::ops::Range<u64>) -> Result<Vec<u64>> {
    let s = o.seeds.clone().unwrap_or_else(|| default.collect());
    if s.is_empty() {
        return Err(RunError::usage("--seeds: give at least one seed, e.g. --seeds 0..3"));
    }
    Ok(s)
}
