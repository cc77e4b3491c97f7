//! Where telemetry goes: an MCAP file for Foxglove, a Rerun recording, and an in-memory
//! trace for the PNG plots. Sinks see [`uav_rl::telemetry`] frames only, never a task.
//!
//! The [`Recorder`] decides what is logged ([`LogConfig`]): during training, every
//! episode's metrics always, and the full trajectory (every step's bodies and scalars) of
//! every `trajectory_every`-th episode; during evaluation, every step of every episode.
//!
//! # Clocks
//!
//! A recording holds many episodes, each with its own simulated clock from 0. So that a
//! viewer plays them one after the other instead of on top of each other, every sink uses
//! the *recording clock*: each logged episode starts [`EPISODE_GAP_S`] after the previous
//! one ended. The episode's own clock is the scalar `episode_time_s`; the global
//! environment step and the episode index are timelines (Rerun) or fields (MCAP) too.

pub mod foxglove;
pub mod foxglove_layout;
pub mod layout;
pub mod mcap;
pub mod rerun;
pub mod rerun_blueprint;
pub mod trace;

use std::path::{Path, PathBuf};

use crate::error::Result;
use serde::{Deserialize, Serialize};
use uav_rl::Env;
use uav_rl::layout::Layout;
use uav_rl::telemetry::{Frame, Geometry};

use layout::{LayoutTracker, ResolvedLayout};

use crate::error::RunError;

/// Simulated seconds between two logged episodes on the recording clock.
pub const EPISODE_GAP_S: f64 = 1.0;

/// The scalar every logged step carries: the episode's own clock, s.
pub const EPISODE_TIME: &str = "episode_time_s";

/// What a run logs besides `metrics.csv` (config section `[log]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LogConfig {
    /// Log the full trajectory of every N-th training episode (episodes 0, N, 2N, ...);
    /// 0 logs none. Default 50: with it, logging costs under the 10 % of training time
    /// that a run may spend on it on every task (see `uav bench logging`).
    pub trajectory_every: u64,
    /// Write `log.mcap` (Foxglove). Default true.
    pub mcap: bool,
    /// Write `log.rrd` (Rerun viewer 0.36). Default true.
    pub rerun: bool,
    /// Draw PNG plots into the run directory (learning curves; trajectories and errors of
    /// evaluations). Default true.
    pub plots: bool,
}

impl Default for LogConfig {
    fn default() -> Self {
        Self { trajectory_every: 50, mcap: true, rerun: true, plots: true }
    }
}

impl LogConfig {
    /// Nothing but the CSV files.
    pub fn off() -> Self {
        Self { trajectory_every: 0, mcap: false, rerun: false, plots: false }
    }
}

/// What the files say about the run that wrote them (MCAP metadata, Rerun's recording
/// properties).
#[derive(Debug, Clone, Default)]
pub struct RunMeta {
    /// Task name.
    pub task: String,
    /// Algorithm name (or `eval`).
    pub algo: String,
    /// The run's seed.
    pub seed: u64,
    /// The resolved config, as TOML.
    pub config_toml: String,
    /// What this recording is: `train`, `eval`, ...
    pub kind: String,
}

impl RunMeta {
    /// A training's recording (learning curves first), rather than an evaluation's or a
    /// flight's.
    pub fn training(&self) -> bool {
        self.kind == "train"
    }
}

/// One logged episode's opening.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeStart<'a> {
    /// Episode index within the recording's run.
    pub episode: u64,
    /// Global environment step when it starts.
    pub step: u64,
    /// Recording clock at its start, s.
    pub time_s: f64,
    /// Its static scene.
    pub geometry: &'a Geometry,
}

/// A destination of telemetry.
pub trait Sink {
    /// A logged episode begins.
    fn begin_episode(&mut self, start: &EpisodeStart<'_>) -> Result<()>;
    /// One step of a logged episode (the first frame is the state after `reset`).
    /// `time_s` is the recording clock.
    fn frame(&mut self, episode: u64, step: u64, time_s: f64, frame: &Frame) -> Result<()>;
    /// The logged episode ends (its trajectories can be written whole).
    fn end_episode(&mut self, episode: u64, step: u64, time_s: f64) -> Result<()>;
    /// Any episode (logged or not) ended with these figures (return, length, success,
    /// task metrics).
    fn episode_metrics(&mut self, episode: u64, step: u64, values: &[(String, f64)]) -> Result<()>;
    /// How the recording is to be shown: called once its first step is logged, then again
    /// for the whole recording just before [`Sink::finish`], each call replacing the last.
    /// Default: nothing to write.
    fn layout(&mut self, layout: &ResolvedLayout) -> Result<()> {
        let _ = layout;
        Ok(())
    }
    /// Writes everything out and closes the file.
    fn finish(&mut self) -> Result<()>;
}

/// The files one recording writes, e.g. `log.mcap` and `log.rrd` for `stem = "log"`.
pub fn log_paths(dir: &Path, stem: &str) -> (PathBuf, PathBuf) {
    (dir.join(format!("{stem}.mcap")), dir.join(format!("{stem}.rrd")))
}

/// Turns telemetry into sink calls, as the [`LogConfig`] asks.
pub struct Recorder {
    sinks: Vec<Box<dyn Sink>>,
    every: u64,
    frame: Frame,
    /// The episode being logged, if one is.
    active: Option<u64>,
    /// Recording clock at the start of the active episode, s.
    offset_s: f64,
    /// Recording clock of the last frame, s.
    clock_s: f64,
    /// Frames of the active episode so far.
    frames: u64,
    /// The first logged episode's trace, for the plots.
    pub trace: Option<trace::Trace>,
    keep_trace: bool,
    layout: LayoutTracker,
    /// Whether the layout of the first logged step has been written.
    provisional: bool,
}

impl std::fmt::Debug for Recorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder").field("sinks", &self.sinks.len()).field("every", &self.every).finish()
    }
}

/// A log file that cannot be opened: bad usage (a directory the user named that is not
/// writable, exit 2), unless the disk is full, over quota or failing, which is a failure
/// while running (exit 1) like the same error later in the run.
fn open_error(what: &str, path: &Path, e: RunError) -> RunError {
    let message = format!("cannot write {what} '{}': {e:#}", path.display());
    // The libraries below report the operating system's error only as text.
    let resource = ["(os error 28)", "(os error 122)", "(os error 5)"].iter().any(|code| message.contains(code));
    if resource { RunError::failed(message) } else { RunError::usage(message) }
}

impl Recorder {
    /// A recorder that logs nothing (no files).
    pub fn none() -> Self {
        Self::with_sinks(Vec::new(), 0, false)
    }

    fn with_sinks(sinks: Vec<Box<dyn Sink>>, every: u64, keep_trace: bool) -> Self {
        Self {
            sinks,
            every,
            frame: Frame::default(),
            active: None,
            offset_s: 0.0,
            clock_s: -EPISODE_GAP_S,
            frames: 0,
            trace: None,
            keep_trace,
            layout: LayoutTracker::default(),
            provisional: false,
        }
    }

    /// Opens the files of recording `stem` in `dir` (`<stem>.mcap`, `<stem>.rrd`), so that a
    /// directory that cannot be written fails now, before any training. `every` is the
    /// trajectory period in episodes (1 logs every episode, 0 none); `keep_trace` keeps the
    /// first logged episode in memory for plots.
    pub fn open(dir: &Path, stem: &str, cfg: &LogConfig, meta: &RunMeta, every: u64, keep_trace: bool) -> Result<Self> {
        let (mcap_path, rrd_path) = log_paths(dir, stem);
        let mut sinks: Vec<Box<dyn Sink>> = Vec::new();
        if cfg.mcap {
            let sink =
                mcap::McapSink::create(&mcap_path, meta).map_err(|e| open_error("the MCAP log", &mcap_path, e))?;
            sinks.push(Box::new(sink));
        }
        if cfg.rerun {
            let sink = rerun::RerunSink::create(&rrd_path, meta)
                .map_err(|e| open_error("the Rerun recording", &rrd_path, e))?;
            sinks.push(Box::new(sink));
        }
        Ok(Self::with_sinks(sinks, every, keep_trace))
    }

    /// Whether episode `episode` is one whose trajectory is logged.
    pub fn wants(&self, episode: u64) -> bool {
        (!self.sinks.is_empty() || self.keep_trace) && self.every > 0 && episode.is_multiple_of(self.every)
    }

    /// An episode has just been reset: starts logging it if it is one to log.
    pub fn begin<E: Env + ?Sized>(&mut self, env: &E, episode: u64, step: u64) -> Result<()> {
        if !self.wants(episode) {
            self.active = None;
            return Ok(());
        }
        if self.layout.declared.is_none() {
            self.layout.declared = Some(env.layout());
        }
        self.begin_scene(env.geometry(), episode, step, |f| env.telemetry(f))
    }

    /// The plots of what is logged, for something that is not an [`Env`] (a planner's
    /// flight); an [`Env`]'s own come with its first logged episode.
    pub fn set_layout(&mut self, layout: Layout) {
        self.layout.declared = Some(layout);
    }

    /// Starts logging episode `episode` of something that is not an [`Env`] (a planner's
    /// flight): its scene and its first frame, which `fill` writes.
    pub fn begin_scene(
        &mut self,
        geometry: Geometry,
        episode: u64,
        step: u64,
        fill: impl FnOnce(&mut Frame),
    ) -> Result<()> {
        self.active = Some(episode);
        self.offset_s = self.clock_s + EPISODE_GAP_S;
        self.frames = 0;
        let start = EpisodeStart { episode, step, time_s: self.offset_s, geometry: &geometry };
        if !self.sinks.is_empty() {
            self.layout.scene(&geometry);
        }
        for s in &mut self.sinks {
            s.begin_episode(&start)?;
        }
        if self.keep_trace && self.trace.is_none() {
            self.trace = Some(trace::Trace::new(episode, geometry));
        }
        self.record(episode, step, fill)?;
        if !self.provisional {
            // The layout of what the first step logged, so that a run killed before its
            // files close still opens arranged; the one of the whole recording replaces it
            // at the close.
            self.provisional = true;
            let layout = self.layout.resolve();
            for s in &mut self.sinks {
                s.layout(&layout)?;
            }
        }
        Ok(())
    }

    /// A step was taken: logs it when its episode is being logged.
    #[inline]
    pub fn step<E: Env + ?Sized>(&mut self, env: &E, step: u64) -> Result<()> {
        match self.active {
            Some(episode) => self.record(episode, step, |f| env.telemetry(f)),
            None => Ok(()),
        }
    }

    /// One step of an episode begun with [`Recorder::begin_scene`], written by `fill`.
    pub fn step_with(&mut self, step: u64, fill: impl FnOnce(&mut Frame)) -> Result<()> {
        match self.active {
            Some(episode) => self.record(episode, step, fill),
            None => Ok(()),
        }
    }

    fn record(&mut self, episode: u64, step: u64, fill: impl FnOnce(&mut Frame)) -> Result<()> {
        self.frame.clear();
        fill(&mut self.frame);
        // A task without a clock gets one second per step.
        let own = self.frame.sim_time.unwrap_or(self.frames as f64);
        self.frame.scalar(EPISODE_TIME, own);
        if !self.sinks.is_empty() {
            self.layout.frame(&self.frame);
        }
        self.clock_s = self.offset_s + own;
        self.frames += 1;
        for s in &mut self.sinks {
            s.frame(episode, step, self.clock_s, &self.frame)?;
        }
        if let Some(t) = self.trace.as_mut().filter(|t| t.episode == episode) {
            t.push(own, &self.frame);
        }
        Ok(())
    }

    /// An episode ended with `values` (return, length, ...): every sink gets the figures,
    /// and a logged episode is closed.
    pub fn end(&mut self, episode: u64, step: u64, values: &[(String, f64)]) -> Result<()> {
        if self.active == Some(episode) {
            for s in &mut self.sinks {
                s.end_episode(episode, step, self.clock_s)?;
            }
            self.active = None;
        }
        if !self.sinks.is_empty() {
            self.layout.episode(values);
        }
        for s in &mut self.sinks {
            s.episode_metrics(episode, step, values)?;
        }
        Ok(())
    }

    /// Writes how the recording is to be shown, then closes every file.
    pub fn finish(&mut self) -> Result<()> {
        let layout = self.layout.resolve();
        let mut first_error = Ok(());
        for s in &mut self.sinks {
            // A layout that cannot be written keeps neither this file nor the others from
            // closing; the first error is the run's.
            let written = s.layout(&layout);
            let closed = s.finish();
            if first_error.is_ok() {
                first_error = written.and(closed);
            }
        }
        first_error?;
        self.sinks.clear();
        Ok(())
    }
}
