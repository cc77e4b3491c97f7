//! The desired paths of the path-following task: polylines of waypoints (section 4.1.1,
//! Fig. 4.1), the three training shapes of Fig. 4.3 with their size drawn per episode, and
//! two evaluation paths never seen in training (like Figs. 4.7 and 4.8).
//!
//! A path is flown segment by segment: the cross-track error is the signed distance to the
//! line through the current segment (the "path tangential line" of eq. 4.5), and the
//! segment advances once the aircraft passes the perpendicular through its end.

use std::f64::consts::{PI, TAU};

use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::error::{Result, RlError};

/// The sizes the training paths are drawn from, per episode (Fig. 4.3 gives the shapes,
/// not the sizes; these make each mission 40-60 s of flight at 25 m/s).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainingPaths {
    /// Circle radius range (m). Default [100, 200].
    pub circle_radius_m: [f64; 2],
    /// Rectangle side range (m), each side drawn separately. Default [200, 400].
    pub rectangle_side_m: [f64; 2],
    /// Sine amplitude range (m). Default [30, 100].
    pub sine_amplitude_m: [f64; 2],
    /// Sine wavelength range (m). Default [300, 600].
    pub sine_wavelength_m: [f64; 2],
    /// Wavelengths of a sine mission. Default 2.
    pub sine_periods: f64,
}

impl Default for TrainingPaths {
    fn default() -> Self {
        Self {
            circle_radius_m: [100.0, 200.0],
            rectangle_side_m: [200.0, 400.0],
            sine_amplitude_m: [30.0, 100.0],
            sine_wavelength_m: [300.0, 600.0],
            sine_periods: 2.0,
        }
    }
}

impl TrainingPaths {
    /// Checks that every range is ordered and positive.
    pub fn validate(&self) -> Result<()> {
        for (key, r) in [
            ("circle_radius_m", self.circle_radius_m),
            ("rectangle_side_m", self.rectangle_side_m),
            ("sine_amplitude_m", self.sine_amplitude_m),
            ("sine_wavelength_m", self.sine_wavelength_m),
        ] {
            if !(r[0] > 0.0 && r[0] <= r[1] && r[1].is_finite()) {
                return Err(RlError::InvalidConfig {
                    key: format!("paths.{key}"),
                    value: format!("{r:?}"),
                    accepted: "[low, high] with 0 < low <= high".into(),
                });
            }
        }
        if !(self.sine_periods > 0.0 && self.sine_periods <= 20.0) {
            return Err(RlError::InvalidConfig {
                key: "paths.sine_periods".into(),
                value: self.sine_periods.to_string(),
                accepted: "a number in (0, 20]".into(),
            });
        }
        Ok(())
    }
}

/// A desired path: waypoints `[north, east]` (m), flown in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// The waypoints.
    pub waypoints: Vec<[f64; 2]>,
}

/// Where the aircraft is relative to a segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tracking {
    /// Signed cross-track error (m), positive when the aircraft is left of the segment's
    /// direction.
    pub cross_track_m: f64,
    /// Direction of the segment (rad, from north toward east).
    pub heading_rad: f64,
    /// Distance to the segment's end waypoint (m).
    pub to_next_m: f64,
    /// Distance flown along the segment from its start (m; negative before it).
    pub along_m: f64,
    /// The segment's length (m).
    pub length_m: f64,
}

impl Path {
    /// A path through `points`, with extra waypoints on every leg longer than `spacing_m`
    /// so that consecutive waypoints are at most `spacing_m` apart.
    pub fn densified(points: &[[f64; 2]], spacing_m: f64) -> Self {
        let mut waypoints = vec![points[0]];
        for w in points.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            if len < 1e-9 {
                continue;
            }
            let n = (len / spacing_m).ceil().max(1.0) as usize;
            for k in 1..=n {
                let f = k as f64 / n as f64;
                waypoints.push([a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]);
            }
        }
        Self { waypoints }
    }

    /// Segments (one fewer than waypoints).
    pub fn segments(&self) -> usize {
        self.waypoints.len().saturating_sub(1)
    }

    /// Total length (m).
    pub fn length_m(&self) -> f64 {
        self.waypoints.windows(2).map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt()).sum()
    }

    /// The aircraft at `p` relative to segment `k`.
    pub fn track(&self, k: usize, p: [f64; 2]) -> Tracking {
        let (a, b) = (self.waypoints[k], self.waypoints[k + 1]);
        let (dn, de) = (b[0] - a[0], b[1] - a[1]);
        let length_m = (dn * dn + de * de).sqrt();
        let (tn, te) = (dn / length_m, de / length_m);
        let (rn, re) = (p[0] - a[0], p[1] - a[1]);
        let along_m = rn * tn + re * te;
        // Seen from above with north up, the left normal of (tn, te) is (te, -tn).
        let cross_track_m = rn * te - re * tn;
        Tracking {
            cross_track_m,
            heading_rad: te.atan2(tn),
            to_next_m: ((p[0] - b[0]).powi(2) + (p[1] - b[1]).powi(2)).sqrt(),
            along_m,
            length_m,
        }
    }

    /// The same path rotated by `angle` (rad) about its first waypoint and moved so that
    /// it starts at the origin.
    pub fn rotated(&self, angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        let o = self.waypoints[0];
        let waypoints = self
            .waypoints
            .iter()
            .map(|w| {
                let (n, e) = (w[0] - o[0], w[1] - o[1]);
                [c * n - s * e, s * n + c * e]
            })
            .collect();
        Self { waypoints }
    }

    /// A circle of radius `r` starting at the origin heading north, turning right
    /// (clockwise from above) or left.
    pub fn circle(r: f64, right: bool, spacing_m: f64) -> Self {
        let side = if right { 1.0 } else { -1.0 };
        let n = ((TAU * r) / spacing_m).ceil().max(8.0) as usize;
        let pts: Vec<[f64; 2]> = (0..=n)
            .map(|k| {
                let t = TAU * k as f64 / n as f64;
                [r * t.sin(), side * r * (1.0 - t.cos())]
            })
            .collect();
        Self::densified(&pts, spacing_m)
    }

    /// A rectangle `a` by `b` (m) starting at a corner heading north, turning right or left.
    pub fn rectangle(a: f64, b: f64, right: bool, spacing_m: f64) -> Self {
        let side = if right { 1.0 } else { -1.0 };
        let pts = [[0.0, 0.0], [a, 0.0], [a, side * b], [0.0, side * b], [0.0, 0.0]];
        Self::densified(&pts, spacing_m)
    }

    /// `periods` wavelengths of a sine (`phase` 0) or cosine (`phase` pi/2) of amplitude `amp`
    /// along north, starting at the origin.
    pub fn sine(amp: f64, wavelength: f64, periods: f64, phase: f64, spacing_m: f64) -> Self {
        let total = periods * wavelength;
        let n = (total / (0.5 * spacing_m)).ceil() as usize;
        let pts: Vec<[f64; 2]> = (0..=n)
            .map(|k| {
                let x = total * k as f64 / n as f64;
                [x, amp * ((TAU * x / wavelength + phase).sin() - phase.sin())]
            })
            .collect();
        Self::densified(&pts, spacing_m)
    }

    /// The three training missions of one episode (Fig. 4.3): a circle, a rectangle and a
    /// sine or cosine, sizes and turning direction drawn from `sizes`, each rotated by a
    /// random heading.
    pub fn training_missions(sizes: &TrainingPaths, spacing_m: f64, rng: &mut impl rand::Rng) -> [Path; 3] {
        let mut draw = |r: [f64; 2]| if r[0] == r[1] { r[0] } else { rng.random_range(r[0]..r[1]) };
        let radius = draw(sizes.circle_radius_m);
        let (a, b) = (draw(sizes.rectangle_side_m), draw(sizes.rectangle_side_m));
        let (amp, wl) = (draw(sizes.sine_amplitude_m), draw(sizes.sine_wavelength_m));
        let right: [bool; 2] = [rng.random(), rng.random()];
        let phase = if rng.random::<bool>() { 0.0 } else { 0.5 * PI };
        let headings: [f64; 3] = [rng.random_range(-PI..PI), rng.random_range(-PI..PI), rng.random_range(-PI..PI)];
        [
            Path::circle(radius, right[0], spacing_m).rotated(headings[0]),
            Path::rectangle(a, b, right[1], spacing_m).rotated(headings[1]),
            Path::sine(amp, wl, sizes.sine_periods, phase, spacing_m).rotated(headings[2]),
        ]
    }

    /// The first evaluation path (like Fig. 4.7): a smooth S-curve never seen in training:
    /// a left arc of 250 m radius through 120 deg, a right arc of 180 m through 150 deg,
    /// then 200 m straight.
    pub fn curve(spacing_m: f64) -> Self {
        let mut pts = vec![[0.0, 0.0]];
        let (mut n, mut e, mut h) = (0.0f64, 0.0f64, 0.0f64);
        let mut arc = |radius: f64, turn: f64, pts: &mut Vec<[f64; 2]>| {
            let steps = ((radius * turn.abs()) / (0.5 * spacing_m)).ceil() as usize;
            let dh = turn / steps as f64;
            let ds = radius * turn.abs() / steps as f64;
            for _ in 0..steps {
                h += 0.5 * dh;
                n += ds * h.cos();
                e += ds * h.sin();
                h += 0.5 * dh;
                pts.push([n, e]);
            }
        };
        arc(250.0, -120f64.to_radians(), &mut pts);
        arc(180.0, 150f64.to_radians(), &mut pts);
        let last = *pts.last().expect("arcs add points");
        pts.push([last[0] + 200.0 * h.cos(), last[1] + 200.0 * h.sin()]);
        Self::densified(&pts, spacing_m)
    }

    /// The second evaluation path (like Fig. 4.8), harder: a figure eight (lemniscate of
    /// Gerono, 300 m half-width) whose curvature changes sign twice a lap and whose tightest
    /// turn (about 75 m radius) is sharper than any training circle.
    pub fn complex(spacing_m: f64) -> Self {
        let (a, n) = (300.0, 400usize);
        let pts: Vec<[f64; 2]> = (0..=n)
            .map(|k| {
                let t = TAU * k as f64 / n as f64;
                [a * t.sin(), a * t.sin() * t.cos()]
            })
            .collect();
        Self::densified(&pts, spacing_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_track_sign_and_segment_geometry() {
        let p = Path::densified(&[[0.0, 0.0], [100.0, 0.0]], 25.0);
        assert_eq!(p.segments(), 4);
        // Heading north, a point to the west (negative east) is on the left.
        let t = p.track(0, [10.0, -5.0]);
        assert!((t.cross_track_m - 5.0).abs() < 1e-12, "{t:?}");
        assert!((t.along_m - 10.0).abs() < 1e-12);
        assert!(t.heading_rad.abs() < 1e-12);
        assert!((t.to_next_m - (15f64.powi(2) + 25.0).sqrt()).abs() < 1e-12);
        assert!(p.track(0, [10.0, 5.0]).cross_track_m < 0.0);
    }

    #[test]
    fn shapes_have_their_lengths_and_spacing() {
        let c = Path::circle(150.0, true, 20.0);
        assert!((c.length_m() - TAU * 150.0).abs() / (TAU * 150.0) < 2e-3, "{}", c.length_m());
        let r = Path::rectangle(200.0, 300.0, false, 20.0);
        assert!((r.length_m() - 1000.0).abs() < 1e-9);
        for path in [&c, &r, &Path::sine(50.0, 400.0, 2.0, 0.0, 20.0), &Path::curve(20.0), &Path::complex(20.0)] {
            for w in path.waypoints.windows(2) {
                let d = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
                assert!(d <= 20.0 + 1e-9 && d > 0.0, "spacing {d}");
            }
        }
        // A rotation keeps the length and the start.
        let rot = r.rotated(1.0);
        assert!((rot.length_m() - 1000.0).abs() < 1e-9);
        assert_eq!(rot.waypoints[0], [0.0, 0.0]);
    }

    #[test]
    fn circles_start_heading_north_and_close() {
        for right in [true, false] {
            let c = Path::circle(100.0, right, 10.0);
            let t = c.track(0, c.waypoints[0]);
            assert!(t.heading_rad.abs() < 0.1, "{}", t.heading_rad);
            let last = *c.waypoints.last().unwrap();
            assert!(last[0].abs() < 1e-9 && last[1].abs() < 1e-9);
            let east = c.waypoints[c.waypoints.len() / 4][1];
            assert_eq!(east > 0.0, right);
        }
    }
}
