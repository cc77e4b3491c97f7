//! What a recording's viewers are told to show, once its telemetry is known: the task's
//! plots of what was logged ([`uav_rl::layout`]), the learning-curve plots of the episode
//! figures, and a camera that frames everything the 3-D scene held.
//!
//! The [`super::Recorder`] gathers it while it logs (the names of the scalars, the extent
//! of the bodies and shapes) and hands it to every sink after the first logged step and
//! again before the files close: the Rerun
//! sink writes it as the recording's blueprint, the MCAP sink as a Foxglove layout file
//! beside `log.mcap`.

use uav_rl::layout::{Layout, Plot, episode_plots};
use uav_rl::telemetry::{Frame, Geometry, Shape};

/// Colours of the series of one plot, in order (Tableau 10): a state and its reference, a
/// command and the surface's position, never share one.
pub const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// The axis-aligned box around everything a recording's 3-D scene held, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    /// The lowest corner.
    pub min: [f64; 3],
    /// The highest corner.
    pub max: [f64; 3],
}

impl Extent {
    fn around(p: [f64; 3]) -> Self {
        Self { min: p, max: p }
    }

    fn add(&mut self, p: [f64; 3]) {
        for (k, v) in p.into_iter().enumerate() {
            self.min[k] = self.min[k].min(v);
            self.max[k] = self.max[k].max(v);
        }
    }

    /// Its centre, m.
    pub fn center(&self) -> [f64; 3] {
        std::array::from_fn(|k| 0.5 * (self.min[k] + self.max[k]))
    }

    /// Half its diagonal, m, at least 1 m (a hovering vehicle still gets a view of its
    /// surroundings).
    pub fn radius(&self) -> f64 {
        let d2: f64 = (0..3).map(|k| (self.max[k] - self.min[k]).powi(2)).sum();
        (0.5 * d2.sqrt()).max(1.0)
    }
}

/// Grows an optional extent by a point, ignoring non-finite ones (a diverged state must not
/// send the camera to infinity).
fn grow(extent: &mut Option<Extent>, p: [f64; 3]) {
    if p.iter().all(|v| v.is_finite()) {
        match extent {
            Some(e) => e.add(p),
            None => *extent = Some(Extent::around(p)),
        }
    }
}

/// Where a 3-D view's eye goes to frame an extent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The point looked at: the extent's centre, m.
    pub target: [f64; 3],
    /// The eye, m.
    pub eye: [f64; 3],
    /// From the eye to the target, m.
    pub distance: f64,
    /// Elevation of the eye above the target's horizontal plane, deg.
    pub elevation_deg: f64,
    /// Azimuth of the eye, counter-clockwise from east, deg.
    pub azimuth_deg: f64,
}

/// The eye looks from the south-west and 35 deg above the horizon, at 3 times the extent's
/// radius: the whole sphere around the extent fits in a field of view of 38 deg, narrower
/// than the viewers' default in either direction of a 3-D view that is taller than wide.
const ELEVATION_DEG: f64 = 35.0;
const AZIMUTH_DEG: f64 = 235.0;
const DISTANCE_PER_RADIUS: f64 = 3.0;

impl Camera {
    /// The camera that frames `extent`.
    pub fn framing(extent: &Extent) -> Self {
        let target = extent.center();
        let distance = DISTANCE_PER_RADIUS * extent.radius();
        let (el, az) = (ELEVATION_DEG.to_radians(), AZIMUTH_DEG.to_radians());
        let eye = [
            target[0] + distance * el.cos() * az.cos(),
            target[1] + distance * el.cos() * az.sin(),
            target[2] + distance * el.sin(),
        ];
        Self { target, eye, distance, elevation_deg: ELEVATION_DEG, azimuth_deg: AZIMUTH_DEG }
    }
}

/// Everything the viewers are told: see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedLayout {
    /// Plots of the per-step scalars, in reading order.
    pub plots: Vec<Plot>,
    /// Plots of the per-episode figures (learning curves).
    pub episode_plots: Vec<Plot>,
    /// The camera of the 3-D view, when anything was drawn in it.
    pub camera: Option<Camera>,
}

/// What the recorder has seen so far.
#[derive(Debug, Default)]
pub struct LayoutTracker {
    /// The task's declaration, from its first logged episode.
    pub declared: Option<Layout>,
    extent: Option<Extent>,
    step_names: Vec<String>,
    episode_names: Vec<String>,
}

impl LayoutTracker {
    /// An episode's static scene.
    pub fn scene(&mut self, geometry: &Geometry) {
        for item in &geometry.items {
            match &item.shape {
                Shape::Box { center, half_extents: h } => {
                    grow(&mut self.extent, std::array::from_fn(|k| center[k] - h[k]));
                    grow(&mut self.extent, std::array::from_fn(|k| center[k] + h[k]));
                }
                Shape::Sphere { center, radius: r } => self.round(*center, *r, *r),
                Shape::Cylinder { center, radius: r, half_height: hz } => self.round(*center, *r, *hz),
                Shape::Path { points, .. } | Shape::Points { points, .. } => {
                    points.iter().for_each(|&p| grow(&mut self.extent, p));
                }
            }
        }
    }

    /// A shape of horizontal radius `r` and half-height `hz` around `center`.
    fn round(&mut self, center: [f64; 3], r: f64, hz: f64) {
        grow(&mut self.extent, [center[0] - r, center[1] - r, center[2] - hz]);
        grow(&mut self.extent, [center[0] + r, center[1] + r, center[2] + hz]);
    }

    /// One logged step. Cheap when the scalars are those of the step before, which is every
    /// step but the first of a task.
    pub fn frame(&mut self, frame: &Frame) {
        for b in &frame.bodies {
            grow(&mut self.extent, b.position);
        }
        let same = frame.scalars.len() <= self.step_names.len()
            && frame.scalars.iter().zip(&self.step_names).all(|((n, _), known)| n == known);
        if !same {
            for (n, _) in &frame.scalars {
                if !self.step_names.iter().any(|k| k == n) {
                    self.step_names.push(n.to_string());
                }
            }
        }
    }

    /// One episode's figures. A figure without a value (NaN: a formation never formed has
    /// no time to formation) is not logged, so it is not plotted until it has one.
    pub fn episode(&mut self, values: &[(String, f64)]) {
        for (n, _) in values.iter().filter(|(_, v)| v.is_finite()) {
            if !self.episode_names.contains(n) {
                self.episode_names.push(n.clone());
            }
        }
    }

    /// The layout of what was seen.
    pub fn resolve(&self) -> ResolvedLayout {
        let steps: Vec<&str> =
            self.step_names.iter().map(String::as_str).filter(|n| *n != super::EPISODE_TIME).collect();
        let episodes: Vec<&str> = self.episode_names.iter().map(String::as_str).collect();
        ResolvedLayout {
            plots: self.declared.clone().unwrap_or_default().resolve(&steps),
            episode_plots: episode_plots(&episodes),
            camera: self.extent.as_ref().map(Camera::framing),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uav_rl::telemetry::{Body, BodyKind};

    #[test]
    fn the_camera_frames_every_body_and_shape() {
        let mut t = LayoutTracker::default();
        let mut g = Geometry::default();
        g.push("box", Shape::Box { center: [10.0, 0.0, 0.0], half_extents: [1.0, 1.0, 1.0] }, [0; 4]);
        t.scene(&g);
        let mut f = Frame::default();
        f.bodies.push(Body::new("uav", BodyKind::Uav, [-11.0, 0.0, 0.0], 0.5));
        f.bodies.push(Body::new("lost", BodyKind::Uav, [f64::NAN, 0.0, 0.0], 0.5));
        t.frame(&f);
        let c = t.resolve().camera.unwrap();
        assert_eq!(c.target, [0.0, 0.0, 0.0]);
        // 11 m from the centre on x, 1 m on y and z: the diagonal's half.
        let r = (22.0f64.powi(2) + 4.0 + 4.0).sqrt() / 2.0;
        assert!((c.distance - DISTANCE_PER_RADIUS * r).abs() < 1e-9);
        let d: f64 = (0..3).map(|k| (c.eye[k] - c.target[k]).powi(2)).sum::<f64>().sqrt();
        assert!((d - c.distance).abs() < 1e-9);
        // Above the scene, looking down at it.
        assert!(c.eye[2] > 0.0);
    }

    #[test]
    fn names_are_gathered_once_in_the_order_first_seen() {
        let mut t = LayoutTracker::default();
        let mut f = Frame::default();
        f.scalar("a_m", 1.0);
        f.scalar(super::super::EPISODE_TIME, 0.0);
        t.frame(&f);
        t.frame(&f);
        f.scalar("b_rad", 2.0);
        t.frame(&f);
        t.episode(&[("return".into(), 1.0), ("length".into(), 2.0)]);
        t.episode(&[("return".into(), 1.0), ("critic_loss".into(), 2.0), ("never_m".into(), f64::NAN)]);
        let r = t.resolve();
        // No declaration: by unit; the episode clock is the time axis, not a plot.
        assert_eq!(r.plots, vec![Plot::new("values", "m", ["a_m"]), Plot::new("values", "rad", ["b_rad"])]);
        let titles: Vec<_> = r.episode_plots.iter().map(|p| p.title.to_string()).collect();
        assert_eq!(titles, ["return", "episode length", "losses"]);
        assert!(r.camera.is_none());
    }
}
