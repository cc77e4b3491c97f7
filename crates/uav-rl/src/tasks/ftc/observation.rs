//! The observations of the two agents (eqs. 5.18 and 5.21), each entry divided by a scale and
//! clipped to `[-1, 1]` (the normalisation section 5.2.2 asks for).
//!
//! - lon: `h^d, h, q, E_h, η_e` (5.18), then `θ, h'` and, in the tuned setting, `h^d'`;
//! - lat: `ψ^d, φ^d, ψ, φ, p, r, E_ψ, E_φ, η_a, η_r` (5.21), then `β`.
//!
//! Departures from the printed sets, and why:
//!
//! - `D_ref` and `D_mr` are printed whole in both sets, but the two models are decoupled
//!   (5.29–5.36: no lateral state enters the longitudinal equations and the reverse), so the
//!   other channel's references and measurements carry no information about an agent's own
//!   plant; the text itself forbids redundancy in the state ("any redundancy in the state space
//!   is not acceptable"). Each agent sees its own channels: lon `h`, lat `ψ, φ`.
//! - Rates: the printed lon set has `p` and the lat set `q, r`, with `p` and `q` swapped as
//!   in the rest of section 5.2 (see [`super::reward`]); lon sees the pitch rate `q`, lat the
//!   roll rate `p` and the yaw rate `r`.
//! - The printed sets leave states of the plant out (lon: `θ`, `w`, `Δu`; lat: `v`) although
//!   the text asks that a state lead "to one position in the environment" (Markov). Without
//!   `θ` and the climb rate an altitude controller has no damping information but `q`, and
//!   the lon model is open-loop unstable. lon also sees `θ` and the climb rate `h'`
//!   (equivalently `w`), lat the sideslip `β`; `Δu` is held by the speed loop.
//! - The tuned setting's lon agent also sees the altitude reference's rate `h^d'`
//!   ([`ObservationConfig::climb_rate_reference`]), which the PID baseline feeds forward.
//! - Without the robust terms (the ablation) the `η` entries are left out: lon has 6 entries
//!   (7 with `h^d'`), lat 9.

use serde::{Deserialize, Serialize};

use crate::error::{Result, RlError};

/// The scales the observation divides by.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObservationConfig {
    /// Altitude and altitude reference (m). Default 50.
    pub altitude_m: f64,
    /// Altitude error (m). Default 5 (20 in the thesis-literal setting): a scale of the
    /// errors a tracking controller must resolve, so that one metre moves the input by 0.2.
    pub altitude_error_m: f64,
    /// Climb rate and the altitude reference's rate (m/s). Default 60 (20 in the
    /// thesis-literal setting): as for the bank below, the clip hid the state past it, and on
    /// a drawn 35 m altitude step the longitudinal agent pitched up to 70° and climbed at
    /// 200 m/s while its inputs read 20° and 20 m/s (see the README's FTC section).
    pub climb_rate_m_s: f64,
    /// Pitch angle (deg). Default 60 (20 in the thesis-literal setting), for the same reason.
    pub pitch_deg: f64,
    /// Pitch rate (deg/s). Default 20.
    pub pitch_rate_deg_s: f64,
    /// Heading, bank and their references (deg). Default 90 (45 in the thesis-literal
    /// setting). Every entry is clipped to `[-1, 1]`, so beyond this the agent cannot tell one
    /// bank from another: with 45° a hard turn past 45° left it blind to how far it had
    /// rolled, and on drawn references the lateral agent rolled over in some episodes without
    /// a fault (see the README's FTC section for the measured effect).
    pub angle_deg: f64,
    /// Heading and bank errors (deg). Default 5 (20 in the thesis-literal setting): with 20°
    /// a 1° error moved the input by 0.05 and the learnt heading hold kept a steady error
    /// of 1-2°.
    pub angle_error_deg: f64,
    /// Roll rate (deg/s). Default 60 (30 in the thesis-literal setting): the roll rates of
    /// the steep turns on drawn references exceed 30 deg/s, where the clipped entry hid them.
    pub roll_rate_deg_s: f64,
    /// Yaw rate (deg/s). Default 10.
    pub yaw_rate_deg_s: f64,
    /// Sideslip (deg). Default 10.
    pub sideslip_deg: f64,
    /// lon also sees the altitude reference's rate `h^d'` (divided by `climb_rate_m_s`).
    /// Default true (false in the thesis-literal setting). Not in (5.18): the references'
    /// generator is part of the environment, and without its rate the observation is not
    /// Markov on a ramp, so the learnt hold lags every ramp by the error that commands its
    /// climb rate (2.2 m behind the evaluation's descent); the PID baseline feeds the same
    /// rate forward. Measured (seeds 0-4, `uav train ftc-lon --seed S`, `uav eval RUN
    /// --fault F`, altitude RMSE from 30 s on): see the README's FTC section. The lat agent
    /// needs no such entry: its `φ^d` is the bank of the coordinated turn at the heading
    /// reference's rate, which carries that rate.
    pub climb_rate_reference: bool,
}

impl Default for ObservationConfig {
    fn default() -> Self {
        Self {
            altitude_m: 50.0,
            altitude_error_m: 5.0,
            climb_rate_m_s: 60.0,
            pitch_deg: 60.0,
            pitch_rate_deg_s: 20.0,
            angle_deg: 90.0,
            angle_error_deg: 5.0,
            roll_rate_deg_s: 60.0,
            yaw_rate_deg_s: 10.0,
            sideslip_deg: 10.0,
            climb_rate_reference: true,
        }
    }
}

impl ObservationConfig {
    /// Checks every scale, naming the key at fault.
    pub fn validate(&self) -> Result<()> {
        for (k, v) in [
            ("altitude_m", self.altitude_m),
            ("altitude_error_m", self.altitude_error_m),
            ("climb_rate_m_s", self.climb_rate_m_s),
            ("pitch_deg", self.pitch_deg),
            ("pitch_rate_deg_s", self.pitch_rate_deg_s),
            ("angle_deg", self.angle_deg),
            ("angle_error_deg", self.angle_error_deg),
            ("roll_rate_deg_s", self.roll_rate_deg_s),
            ("yaw_rate_deg_s", self.yaw_rate_deg_s),
            ("sideslip_deg", self.sideslip_deg),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(RlError::InvalidConfig {
                    key: format!("ftc.observation.{k}"),
                    value: v.to_string(),
                    accepted: "a finite scale > 0".into(),
                });
            }
        }
        Ok(())
    }
}

/// `v / scale` clipped to `[-1, 1]`; a non-finite value reads as the nearest bound (NaN as 0),
/// so the observation always lies in its space.
#[inline]
pub fn norm(v: f64, scale: f64) -> f32 {
    let x = v / scale;
    if x.is_nan() { 0.0 } else { x.clamp(-1.0, 1.0) as f32 }
}

/// Writes the entries that are present (`Some`) to the front of `out`, in order: the
/// optional ones drop out without a gap.
fn write_entries<const N: usize>(out: &mut [f32], entries: [Option<f32>; N]) {
    let mut slots = out.iter_mut();
    for v in entries.into_iter().flatten() {
        match slots.next() {
            Some(slot) => *slot = v,
            None => panic!("an observation buffer shorter than the observation"),
        }
    }
}

/// What the longitudinal agent observes, in physical units (m, rad, rad/s, m/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LonObservation {
    /// `h^d` (m).
    pub h_ref: f64,
    /// `h` (m).
    pub h: f64,
    /// Pitch rate `q` (rad/s).
    pub q: f64,
    /// `E_h = h^d - h` (m).
    pub e_h: f64,
    /// `η_e`.
    pub eta_e: f64,
    /// `Δθ` (rad).
    pub theta: f64,
    /// `h'` (m/s).
    pub climb: f64,
    /// `h^d'` (m/s), observed when [`ObservationConfig::climb_rate_reference`] is on.
    pub climb_ref: f64,
}

impl LonObservation {
    /// Entries with and without the robust term, with and without `h^d'`.
    pub fn dim(robust: bool, c: &ObservationConfig) -> usize {
        6 + usize::from(robust) + usize::from(c.climb_rate_reference)
    }

    /// Writes the normalised entries; `eta_bound` normalises `η_e`.
    pub fn write(&self, c: &ObservationConfig, robust: bool, eta_bound: f64, out: &mut [f32]) {
        let d = f64::to_radians;
        write_entries(
            out,
            [
                Some(norm(self.h_ref, c.altitude_m)),
                Some(norm(self.h, c.altitude_m)),
                Some(norm(self.q, d(c.pitch_rate_deg_s))),
                Some(norm(self.e_h, c.altitude_error_m)),
                robust.then(|| norm(self.eta_e, eta_bound)),
                Some(norm(self.theta, d(c.pitch_deg))),
                Some(norm(self.climb, c.climb_rate_m_s)),
                c.climb_rate_reference.then(|| norm(self.climb_ref, c.climb_rate_m_s)),
            ],
        );
    }
}

/// What the lateral agent observes, in physical units (rad, rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LatObservation {
    /// `ψ^d`.
    pub psi_ref: f64,
    /// `φ^d`.
    pub phi_ref: f64,
    /// `ψ`.
    pub psi: f64,
    /// `φ`.
    pub phi: f64,
    /// Roll rate `p`.
    pub p: f64,
    /// Yaw rate `r`.
    pub r: f64,
    /// `E_ψ = ψ^d - ψ`, wrapped.
    pub e_psi: f64,
    /// `E_φ = φ^d - φ`.
    pub e_phi: f64,
    /// `η_a`.
    pub eta_a: f64,
    /// `η_r`.
    pub eta_r: f64,
    /// Sideslip `β`.
    pub beta: f64,
}

impl LatObservation {
    /// Entries with and without the robust terms.
    pub fn dim(robust: bool) -> usize {
        if robust { 11 } else { 9 }
    }

    /// Writes the normalised entries; `eta_bound` and `eta_a_bound` normalise `η_r`, `η_a`.
    pub fn write(&self, c: &ObservationConfig, robust: bool, eta_bound: f64, eta_a_bound: f64, out: &mut [f32]) {
        let d = f64::to_radians;
        let (a, e) = (d(c.angle_deg), d(c.angle_error_deg));
        write_entries(
            out,
            [
                Some(norm(self.psi_ref, a)),
                Some(norm(self.phi_ref, a)),
                Some(norm(self.psi, a)),
                Some(norm(self.phi, a)),
                Some(norm(self.p, d(c.roll_rate_deg_s))),
                Some(norm(self.r, d(c.yaw_rate_deg_s))),
                Some(norm(self.e_psi, e)),
                Some(norm(self.e_phi, e)),
                robust.then(|| norm(self.eta_a, eta_a_bound)),
                robust.then(|| norm(self.eta_r, eta_bound)),
                Some(norm(self.beta, d(c.sideslip_deg))),
            ],
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_are_normalised_and_clipped() {
        assert_eq!(norm(10.0, 20.0), 0.5);
        assert_eq!(norm(-1e300, 1.0), -1.0);
        assert_eq!(norm(f64::INFINITY, 1.0), 1.0);
        assert_eq!(norm(f64::NAN, 1.0), 0.0);
        // The thesis-literal error scales, 20 m and 20°, keep the numbers round.
        let c = ObservationConfig {
            altitude_error_m: 20.0,
            angle_error_deg: 20.0,
            climb_rate_m_s: 20.0,
            pitch_deg: 20.0,
            climb_rate_reference: false,
            ..ObservationConfig::default()
        };
        let o = LonObservation {
            h_ref: 10.0,
            h: 5.0,
            q: 0.0,
            e_h: 5.0,
            eta_e: 16.0,
            theta: 0.0,
            climb: 40.0,
            climb_ref: -2.0,
        };
        let mut out = [9.0f32; 7];
        o.write(&c, true, 16.0, &mut out);
        assert_eq!(out, [0.2, 0.1, 0.0, 0.25, 1.0, 0.0, 1.0]);
        let mut out = [9.0f32; 7];
        o.write(&c, false, 16.0, &mut out);
        assert_eq!(&out[..6], &[0.2, 0.1, 0.0, 0.25, 0.0, 1.0]);
        let with_rate = ObservationConfig { climb_rate_reference: true, ..c };
        assert_eq!((LonObservation::dim(true, &c), LonObservation::dim(true, &with_rate)), (7, 8));
        let mut out = [9.0f32; 8];
        o.write(&with_rate, true, 16.0, &mut out);
        assert_eq!(out, [0.2, 0.1, 0.0, 0.25, 1.0, 0.0, 1.0, -0.1]);
        let l = LatObservation { eta_a: -17.6, eta_r: 8.0, ..Default::default() };
        let mut out = [9.0f32; 11];
        l.write(&c, true, 16.0, 17.6, &mut out);
        assert_eq!(&out[8..10], &[-1.0, 0.5]);
    }
}
