//! The MCAP sink: a file Foxglove opens, JSON-encoded, in zstd-compressed chunks.
//!
//! | topic | schema | when |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | every logged step: `world -> <body>` per body |
//! | `/scene` | `foxglove.SceneUpdate` | each logged episode's first step: static shapes, one marker per body |
//! | `/trajectory/<body>` | `foxglove.PosesInFrame` | each logged episode's end: the body's whole path |
//! | `/metrics` | `uav.Scalars` | every logged step: the task's scalars, `episode`, `step` |
//! | `/train/episodes` | `uav.EpisodeMetrics` | every episode: return, length, success, task metrics |
//!
//! Beside the file, `<stem>.foxglove-layout.json` is written when the first step is logged
//! and again when the recording closes: a Foxglove layout of the same views as the Rerun
//! blueprint ([`super::foxglove_layout`]).
//!
//! A metadata record `uav.run` holds the task, algorithm, seed, version and resolved
//! config. Message log times are the recording clock (see [`super`]) in nanoseconds.
//!
//! A process that dies mid-run leaves the chunks written so far but no summary; `mcap
//! recover` (Foxglove's CLI) rebuilds one. A finished file has its summary, chunk indexes
//! and CRCs.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::{Context, Result, RunError};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use serde_json::json;
use uav_rl::telemetry::{Frame, Geometry};

use super::foxglove::{self, push_number, push_string};
use super::layout::ResolvedLayout;
use super::{EpisodeStart, RunMeta, Sink, foxglove_layout};

/// A body's poses over a logged episode: position and orientation `[x, y, z, w]`.
type Poses = Vec<([f64; 3], [f64; 4])>;

/// Bytes of messages per chunk before it is compressed and written.
const CHUNK_BYTES: u64 = 1 << 20;

/// Writes one MCAP file.
pub struct McapSink {
    writer: Option<Writer<BufWriter<File>>>,
    tf: u16,
    scene: u16,
    metrics: u16,
    episodes: u16,
    poses_schema: u16,
    trajectory_channels: BTreeMap<String, u16>,
    sequence: u32,
    buf: String,
    /// The geometry of the episode that has begun, drawn with its first frame's bodies.
    pending_scene: Option<Geometry>,
    trajectories: BTreeMap<String, Poses>,
    last_time_ns: u64,
    path: PathBuf,
    training: bool,
}

impl std::fmt::Debug for McapSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapSink").field("messages", &self.sequence).finish()
    }
}

fn ns(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e9).round() as u64
}

impl McapSink {
    /// Creates `path` and writes the header, the channels and the run's metadata.
    pub fn create(path: &Path, meta: &RunMeta) -> Result<Self> {
        let file = File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .library(format!("uav {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))?;
        let none = BTreeMap::new();
        let schema = |w: &mut Writer<BufWriter<File>>, name: &str| {
            w.add_schema(name, "jsonschema", foxglove::schema(name).as_bytes())
        };
        let tf_schema = schema(&mut w, foxglove::FRAME_TRANSFORMS)?;
        let scene_schema = schema(&mut w, foxglove::SCENE_UPDATE)?;
        let poses_schema = schema(&mut w, foxglove::POSES_IN_FRAME)?;
        let scalars = json!({
            "title": "uav.Scalars", "type": "object",
            "description": "One step's named scalars (reward terms, errors, actions, faults); NaN is null",
            "properties": { "episode": { "type": "integer" }, "step": { "type": "integer" } },
            "additionalProperties": { "type": ["number", "null"] }
        });
        let episode = json!({
            "title": "uav.EpisodeMetrics", "type": "object",
            "description": "One episode's return, length, success and task metrics",
            "properties": { "episode": { "type": "integer" }, "step": { "type": "integer" } },
            "additionalProperties": { "type": ["number", "null"] }
        });
        let scalars_schema = w.add_schema("uav.Scalars", "jsonschema", scalars.to_string().as_bytes())?;
        let episode_schema = w.add_schema("uav.EpisodeMetrics", "jsonschema", episode.to_string().as_bytes())?;
        let tf = w.add_channel(tf_schema, "/tf", "json", &none)?;
        let scene = w.add_channel(scene_schema, "/scene", "json", &none)?;
        let metrics = w.add_channel(scalars_schema, "/metrics", "json", &none)?;
        let episodes = w.add_channel(episode_schema, "/train/episodes", "json", &none)?;
        let entries = BTreeMap::from([
            ("task".to_string(), meta.task.clone()),
            ("algo".to_string(), meta.algo.clone()),
            ("seed".to_string(), meta.seed.to_string()),
            ("kind".to_string(), meta.kind.clone()),
            ("version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
            ("config".to_string(), meta.config_toml.clone()),
        ]);
        w.write_metadata(&Metadata { name: "uav.run".into(), metadata: entries })?;
        Ok(Self {
            writer: Some(w),
            tf,
            scene,
            metrics,
            episodes,
            poses_schema,
            trajectory_channels: BTreeMap::new(),
            sequence: 0,
            buf: String::new(),
            pending_scene: None,
            trajectories: BTreeMap::new(),
            last_time_ns: 0,
            path: path.to_path_buf(),
            training: meta.training(),
        })
    }

    fn write(&mut self, channel_id: u16, time_ns: u64, data: &[u8]) -> Result<()> {
        self.sequence += 1;
        let header = MessageHeader { channel_id, sequence: self.sequence, log_time: time_ns, publish_time: time_ns };
        self.writer
            .as_mut()
            .ok_or_else(|| RunError::failed("the MCAP file is already closed"))?
            .write_to_known_channel(&header, data)?;
        Ok(())
    }

    fn write_buf(&mut self, channel_id: u16, time_ns: u64) -> Result<()> {
        let data = std::mem::take(&mut self.buf);
        let r = self.write(channel_id, time_ns, data.as_bytes());
        self.buf = data;
        r
    }
}

impl Sink for McapSink {
    fn begin_episode(&mut self, start: &EpisodeStart<'_>) -> Result<()> {
        self.pending_scene = Some(start.geometry.clone());
        self.trajectories.clear();
        Ok(())
    }

    fn frame(&mut self, episode: u64, step: u64, time_s: f64, frame: &Frame) -> Result<()> {
        let t = ns(time_s);
        self.last_time_ns = t;
        if let Some(g) = self.pending_scene.take() {
            let scene = foxglove::scene_update(time_s, &g, &frame.bodies);
            self.write(self.scene, t, scene.as_bytes())?;
        }
        if !frame.bodies.is_empty() {
            self.buf.clear();
            foxglove::frame_transforms(&mut self.buf, time_s, &frame.bodies);
            self.write_buf(self.tf, t)?;
            for b in &frame.bodies {
                match self.trajectories.get_mut(b.name.as_ref()) {
                    Some(v) => v.push((b.position, b.orientation)),
                    None => {
                        self.trajectories.insert(b.name.to_string(), vec![(b.position, b.orientation)]);
                    }
                }
            }
        }
        self.buf.clear();
        self.buf.push_str(&format!("{{\"episode\":{episode},\"step\":{step}"));
        for (name, v) in &frame.scalars {
            self.buf.push(',');
            push_string(&mut self.buf, name);
            self.buf.push(':');
            push_number(&mut self.buf, *v);
        }
        self.buf.push('}');
        self.write_buf(self.metrics, t)
    }

    fn end_episode(&mut self, _episode: u64, _step: u64, time_s: f64) -> Result<()> {
        let t = ns(time_s);
        for (name, poses) in std::mem::take(&mut self.trajectories) {
            let id = match self.trajectory_channels.get(&name) {
                Some(&id) => id,
                None => {
                    let w = self.writer.as_mut().ok_or_else(|| RunError::failed("the MCAP file is already closed"))?;
                    let id =
                        w.add_channel(self.poses_schema, &format!("/trajectory/{name}"), "json", &BTreeMap::new())?;
                    self.trajectory_channels.insert(name.clone(), id);
                    id
                }
            };
            let msg = foxglove::poses_in_frame(time_s, &poses);
            self.write(id, t, msg.as_bytes())?;
        }
        Ok(())
    }

    fn episode_metrics(&mut self, episode: u64, step: u64, values: &[(String, f64)]) -> Result<()> {
        self.buf.clear();
        self.buf.push_str(&format!("{{\"episode\":{episode},\"step\":{step}"));
        for (name, v) in values {
            self.buf.push(',');
            push_string(&mut self.buf, name);
            self.buf.push(':');
            push_number(&mut self.buf, *v);
        }
        self.buf.push('}');
        // Stamped with the last logged frame's time, so the stream stays ordered in time.
        let t = self.last_time_ns;
        self.write_buf(self.episodes, t)
    }

    fn layout(&mut self, layout: &ResolvedLayout) -> Result<()> {
        let path = foxglove_layout::path_for(&self.path);
        let trajectories: Vec<&str> = self.trajectory_channels.keys().map(String::as_str).collect();
        let text = serde_json::to_string_pretty(&foxglove_layout::layout_json(layout, &trajectories, self.training))
            .map_err(|e| RunError::failed(format!("cannot write {}: {e}", path.display())))?;
        std::fs::write(&path, text + "\n").with_context(|| format!("cannot write {}", path.display()))
    }

    fn finish(&mut self) -> Result<()> {
        if let Some(mut w) = self.writer.take() {
            w.finish()?;
            let mut inner = w.into_inner();
            std::io::Write::flush(&mut inner)?;
        }
        Ok(())
    }
}

impl Drop for McapSink {
    fn drop(&mut self) {
        // An error path that skipped `finish` still leaves a readable, indexed file.
        let _ = self.finish();
    }
}
