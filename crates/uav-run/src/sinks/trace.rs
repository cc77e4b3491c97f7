//! One episode's telemetry kept in memory, for the evaluation plots (trajectories from
//! above and in altitude, error traces).

use uav_rl::telemetry::{BodyKind, Frame, Geometry};

/// One body's samples over the episode: `(time s, position m)`.
pub type Samples = Vec<(f64, [f64; 3])>;

/// Every body's positions and every scalar of one episode, against its own clock.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    /// The episode's index.
    pub episode: u64,
    /// Its static scene.
    pub geometry: Geometry,
    /// Episode clock per frame, s.
    pub time_s: Vec<f64>,
    /// Per body: name, kind and one position per frame it appeared in (with the frame's
    /// time).
    pub bodies: Vec<(String, BodyKind, Samples)>,
    /// Per scalar: name and one value per frame.
    pub scalars: Vec<(String, Vec<(f64, f64)>)>,
}

impl Trace {
    /// An empty trace of `episode`.
    pub fn new(episode: u64, geometry: Geometry) -> Self {
        Self { episode, geometry, ..Self::default() }
    }

    /// Appends one frame at episode time `t`.
    pub fn push(&mut self, t: f64, frame: &Frame) {
        self.time_s.push(t);
        for b in &frame.bodies {
            match self.bodies.iter_mut().find(|(n, _, _)| n == b.name.as_ref()) {
                Some((_, _, v)) => v.push((t, b.position)),
                None => self.bodies.push((b.name.to_string(), b.kind, vec![(t, b.position)])),
            }
        }
        for (name, v) in &frame.scalars {
            match self.scalars.iter_mut().find(|(n, _)| n == name.as_ref()) {
                Some((_, s)) => s.push((t, *v)),
                None => self.scalars.push((name.to_string(), vec![(t, *v)])),
            }
        }
    }

    /// The scalars that measure an error (their names say `err`), for the error plot.
    pub fn error_scalars(&self) -> Vec<&(String, Vec<(f64, f64)>)> {
        self.scalars.iter().filter(|(n, _)| n.contains("err")).collect()
    }
}
