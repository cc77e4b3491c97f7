//! The Rerun sink: one `.rrd` recording per run, for the Rerun viewer 0.36
//! (`pip install rerun-sdk==0.36.*`).
//!
//! | entity | archetype | when |
//! |---|---|---|
//! | `world` | `ViewCoordinates` (right-handed, z up) | once |
//! | `world/geometry/<name>` | `Boxes3D`, `Ellipsoids3D`, `Cylinders3D`, `LineStrips3D`, `Points3D` | each logged episode's start |
//! | `world/bodies/<name>` | `Transform3D` | every logged step |
//! | `world/bodies/<name>/marker` | `Boxes3D` | once per body |
//! | `world/trajectories/episode_<n>/<name>` | `LineStrips3D` | each logged episode's end |
//! | `metrics/<name>` | `Scalars` | every logged step (reward terms, errors, actions, faults) |
//! | `metrics/episodes/<name>` | `Scalars` | every episode (return, length, success, task metrics) |
//! | `log/episodes` | `TextLog` | each logged episode's start and end |
//! | `run/config` | `TextDocument` | once: the resolved config |
//!
//! Timelines: `sim_time` (the recording clock of [`super`], seconds), `step` (global
//! environment step) and `episode`. Each episode's trajectory has its own entity, so the
//! 3-D view tells episodes apart and shows how the paths changed over training. A default
//! blueprint puts the 3-D view beside the two time-series views.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use anyhow::{Context, Result};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, Horizontal, Spatial3DView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{RecordingStream, RecordingStreamBuilder};
use uav_rl::telemetry::{Frame, Shape};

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
    /// Entity paths of `metrics/<name>`, built once per name.
    scalar_paths: BTreeMap<String, String>,
}

impl std::fmt::Debug for RerunSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RerunSink").field("bodies", &self.markers.len()).finish()
    }
}

/// Entity-path part for a free-form name (Rerun splits paths on `/` and escapes the rest).
fn part(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect()
}

impl RerunSink {
    /// Creates `path` and logs the run's description and the default blueprint.
    pub fn create(path: &Path, meta: &RunMeta) -> Result<Self> {
        // Fail now, with the OS's reason, when the file cannot be created: the recording
        // stream opens its file on a thread of its own.
        std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let rec = RecordingStreamBuilder::new("uav")
            .recording_name(format!("{} {} seed {} ({})", meta.task, meta.algo, meta.seed, meta.kind))
            .save(path)?;
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        rec.log_static("run/config", &rerun::TextDocument::new(meta.config_toml.clone()))?;
        let blueprint = Blueprint::new(Horizontal::new([
            Spatial3DView::new("scene").with_origin("world").into(),
            Vertical::new([
                TimeSeriesView::new("step scalars")
                    .with_origin("metrics")
                    .with_contents(["+ $origin/**", "- $origin/episodes/**"])
                    .into(),
                TimeSeriesView::new("episodes").with_origin("metrics/episodes").into(),
            ])
            .into(),
        ]))
        .with_time_panel(TimePanel::new().with_timeline("sim_time"));
        blueprint.send(&rec, BlueprintActivation { make_active: true, make_default: true })?;
        Ok(Self {
            rec: Some(rec),
            markers: BTreeSet::new(),
            trajectories: BTreeMap::new(),
            scalar_paths: BTreeMap::new(),
        })
    }

    fn rec(&self) -> Result<&RecordingStream> {
        self.rec.as_ref().context("the Rerun recording is already closed")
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
                    rec.log(path, &rerun::LineStrips3D::new([strip]).with_colors([c]))?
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
        self.set_time(episode, step, time_s)?;
        let rec = self.rec.as_ref().context("the Rerun recording is already closed")?;
        for b in &frame.bodies {
            let path = format!("world/bodies/{}", part(&b.name));
            let q = b.orientation;
            rec.log(
                path.as_str(),
                &rerun::Transform3D::from_translation_rotation(
                    v3(b.position),
                    rerun::Quaternion::from_xyzw([q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32]),
                ),
            )?;
            if !self.markers.contains(b.name.as_ref()) {
                rec.log_static(
                    format!("{path}/marker"),
                    &rerun::Boxes3D::from_half_sizes([v3(b.half_size)]).with_colors([color(b.kind.color())]),
                )?;
                self.markers.insert(b.name.to_string());
            }
            match self.trajectories.get_mut(b.name.as_ref()) {
                Some((pts, _)) => pts.push(v3(b.position)),
                None => {
                    self.trajectories.insert(b.name.to_string(), (vec![v3(b.position)], b.kind.color()));
                }
            }
        }
        for (name, v) in &frame.scalars {
            let path = match self.scalar_paths.get(name.as_ref()) {
                Some(p) => p,
                None => {
                    self.scalar_paths.insert(name.to_string(), format!("metrics/{}", part(name)));
                    &self.scalar_paths[name.as_ref()]
                }
            };
            rec.log(path.as_str(), &rerun::Scalars::single(*v))?;
        }
        Ok(())
    }

    fn end_episode(&mut self, episode: u64, step: u64, time_s: f64) -> Result<()> {
        self.set_time(episode, step, time_s)?;
        let rec = self.rec()?;
        for (name, (pts, c)) in &self.trajectories {
            rec.log(
                format!("world/trajectories/episode_{episode:06}/{}", part(name)),
                &rerun::LineStrips3D::new([pts.clone()]).with_colors([color(*c)]),
            )?;
        }
        rec.log("log/episodes", &rerun::TextLog::new(format!("episode {episode} ends at step {step}")))?;
        self.trajectories.clear();
        Ok(())
    }

    fn episode_metrics(&mut self, episode: u64, step: u64, values: &[(String, f64)]) -> Result<()> {
        let rec = self.rec()?;
        // Episodes that are not logged in full have no place on the recording clock.
        rec.disable_timeline("sim_time");
        rec.set_time_sequence("step", step as i64);
        rec.set_time_sequence("episode", episode as i64);
        for (name, v) in values {
            if v.is_finite() {
                rec.log(format!("metrics/episodes/{}", part(name)), &rerun::Scalars::single(*v))?;
            }
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        if let Some(rec) = self.rec.take() {
            rec.flush_blocking().map_err(|e| anyhow::anyhow!("cannot finish the Rerun recording: {e}"))?;
        }
        Ok(())
    }
}

impl Drop for RerunSink {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
