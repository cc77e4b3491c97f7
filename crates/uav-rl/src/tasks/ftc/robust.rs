//! The robust terms of the fault-tolerant SAC controller (eqs. 5.19–5.23).
//!
//! Each compares how much a reference moved over the last step with how much its measured
//! counterpart moved, `Ω = (x^d_t - x^d_{t-1}) / (x_{m,t} - x_{m,t-1})`, and maps the ratio
//! through `η(Ω) = e^Ω - (Ω - 1)²`. `η` is strictly increasing (`η' = e^Ω - 2(Ω - 1) > 0`),
//! `η(0) = 0` (a held reference), `η(1) = e` (the measurement moves as the reference does);
//! a faulty actuator that slows the response makes `Ω` grow and `η` with it, which is the
//! "extra knowledge of system status" the text describes.
//!
//! # The guard
//!
//! The printed ratio divides by the measured change, which is zero whenever the aircraft
//! holds its value (at trim, at the start of every episode, with a stuck surface) and
//! arbitrarily small near it, while `e^Ω` overflows for `Ω` beyond about 709. Two guards,
//! both departures from the printed formula:
//!
//! 1. the measured change is replaced by `sign(Δx_m) max(|Δx_m|, ε)` with `ε` the change of
//!    a slow drift over one step (`min_*_rate` times the step; a zero change counts as
//!    positive). A held reference (`Δx^d = 0`) still gives exactly `Ω = 0`;
//! 2. `Ω` is clipped to `[-omega_limit, omega_limit]` (default 3: a response three times
//!    slower than its reference, or reversed, already says all the ratio can say), so
//!    `|η| <= η(omega_limit) = e³ - 4 ≈ 16.09` (the other end, `η(-3) = e⁻³ - 16 ≈ -15.95`,
//!    is smaller in magnitude). [`eta_bound`] gives that bound, which also normalises the
//!    term in the observation.
//!
//! `η_a = τ1 η(Ω_φ) + τ2 η_r` (5.22) with `τ1 ≫ τ2`; the thesis gives no values: 1 and 0.1.

use serde::{Deserialize, Serialize};

use crate::error::{Result, RlError};

/// Settings of the robust terms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobustConfig {
    /// Clip of `Ω` (dimensionless, symmetric). Default 3 (see the module notes).
    pub omega_limit: f64,
    /// Smallest altitude change counted per second (m/s): the guard `ε` of `Ω_h` is this
    /// times the step. Default 0.05.
    pub min_altitude_rate_m_s: f64,
    /// Smallest heading or bank change counted per second (deg/s), the guard of `Ω_ψ` and
    /// `Ω_φ`. Default 0.05.
    pub min_angle_rate_deg_s: f64,
    /// `τ1` of eq. 5.22. Default 1.
    pub tau1: f64,
    /// `τ2` of eq. 5.22 (`τ1 ≫ τ2`). Default 0.1.
    pub tau2: f64,
}

impl Default for RobustConfig {
    fn default() -> Self {
        Self { omega_limit: 3.0, min_altitude_rate_m_s: 0.05, min_angle_rate_deg_s: 0.05, tau1: 1.0, tau2: 0.1 }
    }
}

impl RobustConfig {
    /// Checks every value, naming the key at fault.
    pub fn validate(&self) -> Result<()> {
        for (k, v, hi) in [
            ("omega_limit", self.omega_limit, 20.0),
            ("min_altitude_rate_m_s", self.min_altitude_rate_m_s, 1e3),
            ("min_angle_rate_deg_s", self.min_angle_rate_deg_s, 1e3),
        ] {
            if !(v > 0.0 && v <= hi) {
                return Err(RlError::InvalidConfig {
                    key: format!("ftc.robust.{k}"),
                    value: v.to_string(),
                    accepted: format!("a number in (0, {hi}]"),
                });
            }
        }
        for (k, v) in [("tau1", self.tau1), ("tau2", self.tau2)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RlError::InvalidConfig {
                    key: format!("ftc.robust.{k}"),
                    value: v.to_string(),
                    accepted: "a finite number >= 0".into(),
                });
            }
        }
        Ok(())
    }

    /// The bound of `|η_a|`: `(τ1 + τ2)` times [`eta_bound`].
    pub fn eta_a_bound(&self) -> f64 {
        (self.tau1 + self.tau2) * eta_bound(self.omega_limit)
    }
}

/// `Ω` of eqs. 5.20/5.23 with the guard of the module notes: the reference change over the
/// guarded measured change, clipped to `±limit`.
#[inline]
pub fn omega(d_ref: f64, d_meas: f64, min_change: f64, limit: f64) -> f64 {
    let guarded = min_change.max(d_meas.abs()).copysign(if d_meas == 0.0 { 1.0 } else { d_meas });
    (d_ref / guarded).clamp(-limit, limit)
}

/// `η(Ω) = e^Ω - (Ω - 1)²` (eqs. 5.19, 5.22).
#[inline]
pub fn eta(omega: f64) -> f64 {
    omega.exp() - (omega - 1.0).powi(2)
}

/// The largest `|η|` over `|Ω| <= limit`.
pub fn eta_bound(limit: f64) -> f64 {
    eta(limit).abs().max(eta(-limit).abs())
}

/// The robust terms of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RobustTerms {
    /// `Ω_h` (lon) or `Ω_ψ` (lat).
    pub omega_a: f64,
    /// `Ω_φ` (lat); 0 for lon.
    pub omega_b: f64,
    /// `η_e` (lon) or `η_r` (lat).
    pub eta_a: f64,
    /// `η_a` (lat, eq. 5.22); 0 for lon.
    pub eta_b: f64,
}

impl RobustTerms {
    /// `Ω_h` and `η_e` (eqs. 5.19–5.20) from the altitude reference and measurement changes
    /// over a step of `dt` seconds.
    pub fn lon(c: &RobustConfig, d_h_ref: f64, d_h: f64, dt: f64) -> Self {
        let w = omega(d_h_ref, d_h, c.min_altitude_rate_m_s * dt, c.omega_limit);
        Self { omega_a: w, omega_b: 0.0, eta_a: eta(w), eta_b: 0.0 }
    }

    /// `Ω_ψ`, `Ω_φ`, `η_r` and `η_a` (eqs. 5.22–5.23); heading changes already wrapped.
    pub fn lat(c: &RobustConfig, d_psi_ref: f64, d_psi: f64, d_phi_ref: f64, d_phi: f64, dt: f64) -> Self {
        let eps = c.min_angle_rate_deg_s.to_radians() * dt;
        let w_psi = omega(d_psi_ref, d_psi, eps, c.omega_limit);
        let w_phi = omega(d_phi_ref, d_phi, eps, c.omega_limit);
        let eta_r = eta(w_psi);
        Self { omega_a: w_psi, omega_b: w_phi, eta_a: eta_r, eta_b: c.tau1 * eta(w_phi) + c.tau2 * eta_r }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eta_has_the_values_the_text_implies() {
        assert_eq!(eta(0.0), 0.0);
        assert!((eta(1.0) - std::f64::consts::E).abs() < 1e-15);
        assert!((eta(3.0) - (3f64.exp() - 4.0)).abs() < 1e-12);
        assert!((eta_bound(3.0) - 16.085536923187668).abs() < 1e-12);
        // Strictly increasing.
        let mut prev = f64::NEG_INFINITY;
        for k in -300..=300 {
            let v = eta(k as f64 * 0.01);
            assert!(v > prev);
            prev = v;
        }
    }

    #[test]
    fn the_guard_keeps_omega_finite_where_the_measurement_holds_still() {
        let (eps, lim) = (0.0025, 3.0);
        // The printed ratio: 0.05 / 0 is infinite; guarded it is clipped.
        assert_eq!(omega(0.05, 0.0, eps, lim), 3.0);
        assert_eq!(omega(-0.05, 0.0, eps, lim), -3.0);
        assert_eq!(omega(0.05, -0.0, eps, lim), 3.0);
        // Below eps the measured change counts as eps with its sign.
        assert!((omega(0.001, -0.0001, eps, lim) + 0.4).abs() < 1e-12);
        // A held reference is exactly zero, whatever the measurement does.
        assert_eq!(omega(0.0, 0.0, eps, lim), 0.0);
        assert_eq!(omega(0.0, 1e-30, eps, lim), 0.0);
        // Unguarded values pass through.
        assert!((omega(0.05, 0.1, eps, lim) - 0.5).abs() < 1e-12);
        assert_eq!(omega(0.1, 0.1, eps, lim), 1.0);
        for &(r, m) in &[(1e6, 1e-300), (-1e6, 1e-300), (f64::MAX, f64::MIN_POSITIVE)] {
            let w = omega(r, m, eps, lim);
            assert!(w.abs() <= lim && eta(w).abs() <= eta_bound(lim), "{r} {m}: {w}");
        }
    }

    #[test]
    fn lateral_terms_combine_as_eq_5_22() {
        let c = RobustConfig::default();
        let dt = 0.05;
        let t = RobustTerms::lat(&c, 0.002, 0.001, 0.004, 0.004, dt);
        assert_eq!(t.omega_a, 2.0);
        assert_eq!(t.omega_b, 1.0);
        assert_eq!(t.eta_a, eta(2.0));
        assert!((t.eta_b - (eta(1.0) + 0.1 * eta(2.0))).abs() < 1e-15);
        assert!(t.eta_b.abs() <= c.eta_a_bound());
        let l = RobustTerms::lon(&c, 0.05, 0.0, dt);
        assert_eq!((l.omega_a, l.eta_a), (3.0, eta(3.0)));
    }
}
