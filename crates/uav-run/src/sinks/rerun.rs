//! The Rerun sink: one `.rrd` recording per run, for the Rerun viewer 0.36
//! (`pip install rerun-sdk==0.36.*`).
//!
//! | entity | archetype | when |
//! |---|---|---|
//! | `world` | `ViewCoordinates` (right-handed, z up) | once |
//! | `world/geometry/<name>` | `Boxes3D`, `Ellipsoids3D`, `Cylinders3D`, `LineStrips3D`, `Points3D` | each logged episode's start |
//! | `world/bodies/<name>` | `Transform3D` | every logged step |
//! | `world/bodies/<name>/marker` | `Boxes3D` | once per body |
//! | `world/bodies/<name>/dot` | `Points3D` (a few pixels wide at any zoom) | once per body |
//! | `world/trajectories/episode_<n>/<name>` | `LineStrips3D` | each logged episode's end |
//! | `metrics/<name>` | `Scalars` | every logged step (reward terms, errors, actions, faults) |
//! | `metrics/episodes/<name>` | `Scalars` | every episode (return, length, success, task metrics) |
//! | `log/episodes` | `TextLog` | each logged episode's start and end |
//! | `run/config` | `TextDocument` | once: the resolved config |
//!
//! Timelines: `step` (global environment step, the default one: every entity, per-step or
//! per-episode, has it), `sim_time` (the recording clock of [`super`], seconds; logged steps
//! only) and `episode`. Each episode's trajectory has its own entity, so the
//! 3-D view tells episodes apart and shows how the paths changed over training. Once the
//! first step is logged, and again when the recording closes, its blueprint is written from
//! the task's layout
//! ([`super::rerun_blueprint`]): the scene framed on what it held, one plot per group of
//! scalars that share a meaning and a unit, the learning curves apart.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::error::{Context, Result, RunError};
use rerun::{RecordingStream, RecordingStreamBuilder};
use uav_rl::telemetry::{Frame, Shape};

use super::layout::PALETTE;
use super::layout::ResolvedLayout;
use super::rerun_blueprint::{self, episode_entity, part, step_entity};
use super::{EpisodeStart, RunMeta, Sink};

fn color(c: [u8; 4]) -> rerun::Color {
    rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

fn v3(p: [f64; 3]) -> [f32; 3] {
    [p[0] as f32, p[1] as f32, p[2] as f32]
}

/// Writes one `.rrd` file.
pub struct RerunSink {
    rec: Option<RecordingStream>,
    markers: BTreeSet<String>,
    trajectories: BTreeMap<String, (Vec<[f32; 3]>, [u8; 4])>,
    /// The logged episode's steps not yet sent, per body and per scalar.
    poses: BTreeMap<String, PoseColumns>,
    series: BTreeMap<String, ScalarColumns>,
    /// Frames in those buffers.
    buffered: usize,
    /// A training's recording (learning curves first) rather than an evaluation's.
    training: bool,
    /// The episode figures drawn as points so far (evaluations).
    figures: BTreeSet<String>,
    /// The logged episode the buffers belong to.
    episode: u64,
}

/// Frames buffered before they are sent as columns: one chunk per entity instead of one
/// row per step and entity, which is what makes logging every step cheap. It also bounds
/// what a crash can lose to this many steps.
const FLUSH_FRAMES: usize = 2_000;

/// The longest the recording's close may take: writing out what is buffered (at most
/// [`FLUSH_FRAMES`] steps and the chunk index) takes well under a second on a working disk.
const CLOSE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(30);

/// One body's buffered poses.
struct PoseColumns {
    path: String,
    color: [u8; 4],
    time_s: Vec<f64>,
    step: Vec<i64>,
    translation: Vec<[f32; 3]>,
    quaternion: Vec<rerun::Quaternion>,
}

impl PoseColumns {
    fn new(path: String, color: [u8; 4]) -> Self {
        Self { path, color, time_s: Vec::new(), step: Vec::new(), translation: Vec::new(), quaternion: Vec::new() }
    }

    fn push(&mut self, t: f64, step: u64, p: [f32; 3], q: [f32; 4]) {
        self.time_s.push(t);
        self.step.push(step as i64);
        self.translation.push(p);
        self.quaternion.push(rerun::Quaternion::from_xyzw(q));
    }
}

/// One scalar's buffered values.
struct ScalarColumns {
    path: String,
    time_s: Vec<f64>,
    step: Vec<i64>,
    value: Vec<f64>,
}

impl ScalarColumns {
    fn new(path: String) -> Self {
        Self { path, time_s: Vec::new(), step: Vec::new(), value: Vec::new() }
    }

    fn push(&mut self, t: f64, step: u64, v: f64) {
        self.time_s.push(t);
        self.step.push(step as i64);
        self.value.push(v);
    }
}

fn indexes(time_s: &[f64], step: &[i64], episode: u64) -> [rerun::TimeColumn; 3] {
    [
        rerun::TimeColumn::new_duration_secs("sim_time", time_s.iter().copied()),
        rerun::TimeColumn::new_sequence("step", step.iter().copied()),
        rerun::TimeColumn::new_sequence("episode", std::iter::repeat_n(episode as i64, step.len())),
    ]
}

impl std::fmt::Debug for RerunSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RerunSink").field("bodies", &self.markers.len()).finish()
    }
}

impl RerunSink {
    /// Creates `path` and logs the run's description.
    pub fn create(path: &Path, meta: &RunMeta) -> Result<Self> {
        // Fail now, with the OS's reason, when the file cannot be created: the recording
        // stream opens its file on a thread of its own.
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let rec = RecordingStreamBuilder::new("uav")
            .recording_name(format!("{} {} seed {} ({})", meta.task, meta.algo, meta.seed, meta.kind))
            .save(path)?;
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        rec.log_static("run/config", &rerun::TextDocument::new(meta.config_toml.clone()))?;
        Ok(Self {
            rec: Some(rec),
            markers: BTreeSet::new(),
            trajectories: BTreeMap::new(),
            poses: BTreeMap::new(),
            series: BTreeMap::new(),
            buffered: 0,
            training: meta.training(),
            figures: BTreeSet::new(),
            episode: 0,
        })
    }

    fn rec(&self) -> Result<&RecordingStream> {
        self.rec.as_ref().ok_or_else(|| RunError::failed("the Rerun recording is already closed"))
    }

    /// Sends the buffered steps as columns and keeps each body's path for its trajectory.
    fn flush_columns(&mut self, episode: u64) -> Result<()> {
        let rec = self.rec.as_ref().ok_or_else(|| RunError::failed("the Rerun recording is already closed"))?;
        for p in self.poses.values_mut().filter(|p| !p.step.is_empty()) {
            let name = p.path.rsplit('/').next().unwrap_or_default().to_string();
            self.trajectories.entry(name).or_insert_with(|| (Vec::new(), p.color)).0.extend_from_slice(&p.translation);
            let columns = rerun::Transform3D::update_fields()
                .with_many_translation(std::mem::take(&mut p.translation))
                .with_many_quaternion(std::mem::take(&mut p.quaternion))
                .columns_of_unit_batches()?;
            rec.send_columns(p.path.as_str(), indexes(&p.time_s, &p.step, episode), columns)?;
            p.time_s.clear();
            p.step.clear();
        }
        for c in self.series.values_mut().filter(|c| !c.step.is_empty()) {
            let columns = rerun::Scalars::new(std::mem::take(&mut c.value)).columns_of_unit_batches()?;
            rec.send_columns(c.path.as_str(), indexes(&c.time_s, &c.step, episode), columns)?;
            c.time_s.clear();
            c.step.clear();
        }
        self.buffered = 0;
        Ok(())
    }

    fn set_time(&self, episode: u64, step: u64, time_s: f64) -> Result<()> {
        let rec = self.rec()?;
        rec.set_duration_secs("sim_time", time_s);
        rec.set_time_sequence("step", step as i64);
        rec.set_time_sequence("episode", episode as i64);
        Ok(())
    }
}

impl Sink for RerunSink {
    fn begin_episode(&mut self, start: &EpisodeStart<'_>) -> Result<()> {
        self.episode = start.episode;
        self.set_time(start.episode, start.step, start.time_s)?;
        self.trajectories.clear();
        let rec = self.rec()?;
        rec.log(
            "log/episodes",
            &rerun::TextLog::new(format!("episode {} begins at step {}", start.episode, start.step)),
        )?;
        for item in &start.geometry.items {
            let path = format!("world/geometry/{}", part(&item.name));
            let c = color(item.color);
            match &item.shape {
                Shape::Box { center, half_extents } => rec.log(
                    path,
                    &rerun::Boxes3D::from_centers_and_half_sizes([v3(*center)], [v3(*half_extents)]).with_colors([c]),
                )?,
                Shape::Sphere { center, radius } => rec.log(
                    path,
                    &rerun::Ellipsoids3D::from_centers_and_radii([v3(*center)], [*radius as f32]).with_colors([c]),
                )?,
                Shape::Cylinder { center, radius, half_height } => rec.log(
                    path,
                    &rerun::Cylinders3D::from_lengths_and_radii([2.0 * *half_height as f32], [*radius as f32])
                        .with_centers([v3(*center)])
                        .with_colors([c]),
                )?,
                Shape::Path { points, closed } => {
                    let mut strip: Vec<[f32; 3]> = points.iter().map(|p| v3(*p)).collect();
                    if *closed && let Some(&first) = strip.first() {
                        strip.push(first);
                    }
                    rec.log(
                        path,
                        &rerun::LineStrips3D::new([strip])
                            .with_radii([rerun::Radius::new_ui_points(1.5)])
                            .with_colors([c]),
                    )?
                }
                Shape::Points { points, radius } => rec.log(
                    path,
                    &rerun::Points3D::new(points.iter().map(|p| v3(*p))).with_radii([*radius as f32]).with_colors([c]),
                )?,
            }
        }
        Ok(())
    }

    fn frame(&mut self, episode: u64, step: u64, time_s: f64, frame: &Frame) -> Result<()> {
        for b in &frame.bodies {
            if !self.markers.contains(b.name.as_ref()) {
                self.rec()?.log_static(
                    format!("world/bodies/{}/marker", part(&b.name)),
                    &rerun::Boxes3D::from_half_sizes([v3(b.half_size)]).with_colors([color(b.kind.color())]),
                )?;
                // The marker is to scale, a few pixels in a scene of hundreds of metres; the
                // dot keeps every vehicle in sight at any zoom.
                self.rec()?.log_static(
                    format!("world/bodies/{}/dot", part(&b.name)),
                    &rerun::Points3D::new([[0.0f32; 3]])
                        .with_radii([rerun::Radius::new_ui_points(5.0)])
                        .with_colors([color(b.kind.color())]),
                )?;
                self.markers.insert(b.name.to_string());
            }
            let q = b.orientation;
            let quat = [q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32];
            match self.poses.get_mut(b.name.as_ref()) {
                Some(p) => p.push(time_s, step, v3(b.position), quat),
                None => {
                    let mut p = PoseColumns::new(format!("world/bodies/{}", part(&b.name)), b.kind.color());
                    p.push(time_s, step, v3(b.position), quat);
                    self.poses.insert(b.name.to_string(), p);
                }
            }
        }
        for (name, v) in &frame.scalars {
            match self.series.get_mut(name.as_ref()) {
                Some(c) => c.push(time_s, step, *v),
                None => {
                    let mut c = ScalarColumns::new(step_entity(name));
                    c.push(time_s, step, *v);
                    self.series.insert(name.to_string(), c);
                }
            }
        }
        self.buffered += 1;
        if self.buffered >= FLUSH_FRAMES {
            self.flush_columns(episode)?;
        }
        Ok(())
    }

    fn end_episode(&mut self, episode: u64, step: u64, time_s: f64) -> Result<()> {
        self.flush_columns(episode)?;
        self.set_time(episode, step, time_s)?;
        let rec = self.rec()?;
        for (name, (pts, c)) in &self.trajectories {
            rec.log(
                format!("world/trajectories/episode_{episode:06}/{}", part(name)),
                &rerun::LineStrips3D::new([pts.clone()])
                    .with_radii([rerun::Radius::new_ui_points(1.5)])
                    .with_colors([color(*c)]),
            )?;
        }
        rec.log("log/episodes", &rerun::TextLog::new(format!("episode {episode} ends at step {step}")))?;
        self.trajectories.clear();
        Ok(())
    }

    fn episode_metrics(&mut self, episode: u64, step: u64, values: &[(String, f64)]) -> Result<()> {
        let rec = self.rec.as_ref().ok_or_else(|| RunError::failed("the Rerun recording is already closed"))?;
        if self.training {
            // Episodes that are not logged in full have no place on the recording clock.
            rec.disable_timeline("sim_time");
        }
        // An evaluation logs every episode in full: its figures stay on the recording clock
        // at the episode's end, where the views of an evaluation look.
        rec.set_time_sequence("step", step as i64);
        rec.set_time_sequence("episode", episode as i64);
        for (name, v) in values {
            if v.is_finite() {
                let path = episode_entity(name);
                // An evaluation has a figure or two per name: points, which a line of one
                // sample would not show.
                if !self.training && self.figures.insert(name.clone()) {
                    rec.log_static(path.as_str(), &rerun::SeriesPoints::new().with_marker_sizes([6.0]))?;
                }
                rec.log(path, &rerun::Scalars::single(*v))?;
            }
        }
        Ok(())
    }

    fn layout(&mut self, layout: &ResolvedLayout) -> Result<()> {
        let rec = self.rec()?;
        // Each plot's series in the palette's order, so that a state and its reference, or
        // a command and the surface's position, are told apart at a glance.
        for plot in &layout.plots {
            for (s, c) in plot.series.iter().zip(PALETTE.iter().cycle()) {
                let lines = rerun::SeriesLines::new().with_colors([rerun::Color::from_rgb(c[0], c[1], c[2])]);
                rec.log_static(step_entity(s), &lines)?;
            }
        }
        rerun_blueprint::send(rec, layout, self.training)
    }

    fn finish(&mut self) -> Result<()> {
        // The steps of an episode that the run ended in the middle of (a training's last).
        if self.rec.is_some() && self.buffered > 0 {
            self.flush_columns(self.episode)?;
        }
        let Some(rec) = self.rec.take() else { return Ok(()) };
        // The recording is written by threads of the Rerun SDK, whose own flush and close
        // wait without a bound: on a full disk or a stalled file system they would hold the
        // run for ever. The close runs on a thread of its own and is waited for a bounded
        // time; past it the run ends with an error and the thread is left to the process's
        // exit.
        let (done, wait) = std::sync::mpsc::channel();
        let closer = std::thread::Builder::new().name("rerun-close".into()).spawn(move || {
            let flushed = rec.flush_with_timeout(CLOSE_TIMEOUT);
            drop(rec);
            let _ = done.send(flushed);
        });
        if closer.is_err() {
            return Err(RunError::failed("cannot finish the Rerun recording: no thread to close it"));
        }
        match wait.recv_timeout(CLOSE_TIMEOUT + std::time::Duration::from_secs(5)) {
            Ok(Ok(())) => Ok(()),
            Ok(Err(e)) => Err(RunError::failed(format!("cannot finish the Rerun recording: {e}"))),
            Err(_) => Err(RunError::failed(format!(
                "cannot finish the Rerun recording: its file was not written within {} s (is the disk full or the file system stalled?)",
                CLOSE_TIMEOUT.as_secs()
            ))),
        }
    }
}

impl Drop for RerunSink {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
