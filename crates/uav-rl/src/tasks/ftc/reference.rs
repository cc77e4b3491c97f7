//! The references `D_ref = [ψ^d, φ^d, h^d]` (section 5.2.1): steps and smooth changes of the
//! heading and the altitude, and the bank angle of the coordinated turn the heading asks for.
//!
//! The thesis shows its references only as plotted lines (Figs. 5.3–5.6) and gives neither
//! their shapes nor their sizes. Here each of `ψ^d` and `h^d` is a sequence of changes
//! from zero: a change is either a step or a raised-cosine transition (continuous rate,
//! zero at both ends). `φ^d` is not drawn on its own: it is the bank of the coordinated
//! turn at the heading reference's rate, `tan φ^d = U0 ψ^d' / g`, so that the three
//! references are consistent (zero during steps and holds, where the heading is reached
//! by a transient the controller chooses). This is also what the PID baseline's
//! feedforward expects (see `uav_dynamics::control::ftc_pid`).

use std::f64::consts::PI;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use uav_dynamics::control::ftc_pid::FtcReference;
use uav_dynamics::models::fixed_wing_linear::{GRAVITY_M_S2, LAT_TRIM_SPEED_M_S};

use crate::error::{Result, RlError};

/// One change of a reference channel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Change {
    /// When it starts (s).
    pub start_s: f64,
    /// How long the raised-cosine transition lasts (s); 0 for a step.
    pub duration_s: f64,
    /// The value after the change (rad for the heading, m for the altitude).
    pub to: f64,
}

/// A reference channel: changes in time order, each starting after the previous ended.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Channel {
    /// The changes, from an initial value of zero.
    pub changes: Vec<Change>,
}

impl Channel {
    /// The value and its rate at time `t` (s).
    pub fn at(&self, t: f64) -> (f64, f64) {
        let mut v = 0.0;
        for c in &self.changes {
            if t < c.start_s {
                break;
            }
            if c.duration_s <= 0.0 || t >= c.start_s + c.duration_s {
                v = c.to;
                continue;
            }
            let tau = (t - c.start_s) / c.duration_s;
            let d = c.to - v;
            return (v + 0.5 * d * (1.0 - (PI * tau).cos()), 0.5 * d * PI * (PI * tau).sin() / c.duration_s);
        }
        (v, 0.0)
    }
}

/// Which references an episode tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProfileKind {
    /// Drawn per episode (training; the default).
    #[default]
    Random,
    /// The fixed evaluation profile of [`Profile::evaluation`] (Figs. 5.3–5.6 style).
    Evaluation,
}

/// How references are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReferenceConfig {
    /// Random or the fixed evaluation profile. Default random.
    pub profile: ProfileKind,
    /// Changes per channel and episode, one per equal window of the episode. Default 2.
    pub changes: usize,
    /// Largest altitude reference (m, either sign, from trim). Default 20: the size of the
    /// PID baseline's tuning step.
    pub max_altitude_m: f64,
    /// Largest heading reference (deg, either sign). Default 15.
    pub max_heading_deg: f64,
    /// Largest bank of a smooth heading change (deg). Default 20: the amplitude of a smooth
    /// heading change is shrunk until its coordinated bank stays within this.
    pub max_bank_deg: f64,
    /// Shortest smooth change (s). Default 8.
    pub min_smooth_s: f64,
    /// Longest smooth change (s). Default 20.
    pub max_smooth_s: f64,
    /// Share of changes that are steps (the rest are smooth). Default 0.5.
    pub step_share: f64,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        Self {
            profile: ProfileKind::Random,
            changes: 2,
            max_altitude_m: 20.0,
            max_heading_deg: 15.0,
            max_bank_deg: 20.0,
            min_smooth_s: 8.0,
            max_smooth_s: 20.0,
            step_share: 0.5,
        }
    }
}

impl ReferenceConfig {
    /// Checks every value, naming the key at fault.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, v: f64, accepted: &str| {
            Err(RlError::InvalidConfig {
                key: format!("ftc.reference.{key}"),
                value: v.to_string(),
                accepted: accepted.into(),
            })
        };
        if self.changes == 0 || self.changes > 20 {
            return bad("changes", self.changes as f64, "an integer in 1..=20");
        }
        for (k, v) in [("max_altitude_m", self.max_altitude_m), ("max_heading_deg", self.max_heading_deg)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(k, v, "a finite number >= 0");
            }
        }
        if !(self.max_bank_deg > 0.0 && self.max_bank_deg < 80.0) {
            return bad("max_bank_deg", self.max_bank_deg, "an angle in (0, 80) deg");
        }
        if !(self.min_smooth_s > 0.0 && self.min_smooth_s.is_finite()) {
            return bad("min_smooth_s", self.min_smooth_s, "a finite number > 0");
        }
        if !(self.max_smooth_s >= self.min_smooth_s && self.max_smooth_s.is_finite()) {
            return bad("max_smooth_s", self.max_smooth_s, "a finite number >= min_smooth_s");
        }
        if !(0.0..=1.0).contains(&self.step_share) {
            return bad("step_share", self.step_share, "a fraction in [0, 1]");
        }
        Ok(())
    }

    /// The largest heading rate (rad/s) whose coordinated bank is `max_bank_deg`.
    pub fn max_heading_rate_rad_s(&self) -> f64 {
        GRAVITY_M_S2 * self.max_bank_deg.to_radians().tan() / LAT_TRIM_SPEED_M_S
    }
}

/// The references of one episode.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Profile {
    /// `ψ^d` (rad).
    pub heading: Channel,
    /// `h^d` (m, up, from trim).
    pub altitude: Channel,
}

impl Profile {
    /// The evaluation profile, fixed so that every controller and fault sees the same
    /// references: an altitude step to +10 m at 1 s and a smooth change to −10 m from 25 s
    /// over 15 s; a heading step to +5° at 1 s and a smooth change to −5° from 18 s over
    /// 20 s (its coordinated bank peaks at 18.2°). Steps come well before the faults at
    /// 10 s, and the smooth changes end 10 s before the end of the episode, so the errors
    /// after 10 s are what the faults and the smooth tracking leave, and the end shows
    /// whether the controller settled.
    pub fn evaluation() -> Self {
        let d = f64::to_radians;
        Self {
            heading: Channel {
                changes: vec![
                    Change { start_s: 1.0, duration_s: 0.0, to: d(5.0) },
                    Change { start_s: 18.0, duration_s: 20.0, to: d(-5.0) },
                ],
            },
            altitude: Channel {
                changes: vec![
                    Change { start_s: 1.0, duration_s: 0.0, to: 10.0 },
                    Change { start_s: 25.0, duration_s: 15.0, to: -10.0 },
                ],
            },
        }
    }

    /// A random profile over an episode of `duration_s`: one change per window of
    /// `duration_s / changes`, starting in the window's first 5–40 %, a step or a smooth
    /// change that ends within the window, to a level drawn uniformly within the limits.
    pub fn random(c: &ReferenceConfig, duration_s: f64, rng: &mut ChaCha8Rng) -> Self {
        let window = duration_s / c.changes as f64;
        let mut draw = |max: f64, max_rate: Option<f64>| {
            let mut changes = Vec::with_capacity(c.changes);
            let mut level = 0.0;
            for k in 0..c.changes {
                let start = (k as f64 + rng.random_range(0.05..0.4)) * window;
                let mut to = max * rng.random_range(-1.0..=1.0);
                let step = rng.random_range(0.0..1.0) < c.step_share;
                let room = (k as f64 + 1.0) * window - start;
                let duration =
                    if step { 0.0 } else { rng.random_range(c.min_smooth_s..=c.max_smooth_s).min(room).max(1e-3) };
                if let (false, Some(rate)) = (step, max_rate) {
                    // A raised cosine of amplitude A over T peaks at A π / (2 T).
                    let largest = 2.0 * rate * duration / PI;
                    to = level + (to - level).clamp(-largest, largest);
                }
                changes.push(Change { start_s: start, duration_s: duration, to });
                level = to;
            }
            Channel { changes }
        };
        let heading = draw(c.max_heading_deg.to_radians(), Some(c.max_heading_rate_rad_s()));
        let altitude = draw(c.max_altitude_m, None);
        Self { heading, altitude }
    }

    /// The references at time `t` (s).
    pub fn at(&self, t: f64) -> FtcReference {
        let (psi, psi_rate) = self.heading.at(t);
        let (h, h_rate) = self.altitude.at(t);
        FtcReference {
            psi_rad: psi,
            psi_rate_rad_s: psi_rate,
            phi_rad: (LAT_TRIM_SPEED_M_S * psi_rate / GRAVITY_M_S2).atan(),
            altitude_m: h,
            climb_rate_m_s: h_rate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn smooth_changes_are_continuous_and_their_rate_is_the_derivative() {
        let ch = Channel {
            changes: vec![
                Change { start_s: 1.0, duration_s: 0.0, to: 2.0 },
                Change { start_s: 5.0, duration_s: 10.0, to: -4.0 },
            ],
        };
        assert_eq!(ch.at(0.5), (0.0, 0.0));
        assert_eq!(ch.at(1.0), (2.0, 0.0));
        assert_eq!(ch.at(5.0).0, 2.0);
        assert!((ch.at(10.0).0 + 1.0).abs() < 1e-12, "midpoint is halfway");
        assert_eq!(ch.at(15.0), (-4.0, 0.0));
        for &t in &[5.5, 7.3, 12.0, 14.9] {
            let h = 1e-6;
            let numeric = (ch.at(t + h).0 - ch.at(t - h).0) / (2.0 * h);
            assert!((numeric - ch.at(t).1).abs() < 1e-6, "t {t}: {numeric} vs {}", ch.at(t).1);
        }
    }

    #[test]
    fn the_bank_reference_is_the_coordinated_turn_and_stays_within_its_limit() {
        let c = ReferenceConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut largest: f64 = 0.0;
        for _ in 0..200 {
            let p = Profile::random(&c, 50.0, &mut rng);
            for k in 0..1000 {
                let r = p.at(k as f64 * 0.05);
                assert!(r.psi_rad.abs() <= c.max_heading_deg.to_radians() + 1e-12);
                assert!(r.altitude_m.abs() <= c.max_altitude_m + 1e-12);
                let turn = GRAVITY_M_S2 * r.phi_rad.tan() / LAT_TRIM_SPEED_M_S;
                assert!((turn - r.psi_rate_rad_s).abs() < 1e-12);
                largest = largest.max(r.phi_rad.abs());
            }
        }
        assert!(largest <= c.max_bank_deg.to_radians() + 1e-9 && largest > 0.5 * c.max_bank_deg.to_radians());
        let e = Profile::evaluation();
        let peak = (0..1000).map(|k| e.at(k as f64 * 0.05).phi_rad.abs()).fold(0.0, f64::max).to_degrees();
        assert!((peak - 18.24).abs() < 0.01, "{peak}");
    }
}
