//! The reward of the fault-tolerant controllers (eqs. 5.24–5.28):
//! `R = r_act + r_penalty + r_bonus`, with
//!
//! - lon (5.27): `r_act = -μ1 (|E_h| + 1)² - μ2 η_e + μ3 B(q)`,
//! - lat (5.28): `r_act = -μ4 (|E_φ| + 1)² - μ5 (|E_ψ| + 1)² - μ6 η_a - μ7 η_r + μ8 B(p) + μ9 B(r)`,
//! - `r_penalty = -100` when a command lies beyond its actuator's position limit (5.25),
//! - `r_bonus = +10` when every tracked error of the agent is within its band (5.26).
//!
//! Departures from the printed formulas, and why:
//!
//! - **Rates.** The printed lon reward has `1/p²` and the lat one `1/q²` and `1/r²`, but the
//!   text lists the motions with `p` and `q` swapped throughout section 5.2 (lon
//!   `[p, θ, α, ...]`, lat `[q, r, φ, ψ, ...]`), while the models (5.30, 5.34) have the pitch
//!   rate `q` in the longitudinal and the roll rate `p` in the lateral state. Each agent's
//!   term is taken on the rate its model has: `B(q)` for lon, `B(p)` and `B(r)` for lat.
//! - **Bounded inverse squares.** `1/x²` is unbounded at `x = 0`, exactly where a steady
//!   aircraft sits, so one step of level flight would outweigh any error. The term is
//!   `B(x) = x0² / (x² + x0²)`: it equals `x0² / x²` to within 1 % for `|x| > 10 x0` (so
//!   `μ B` is the printed `μ' / x²` with `μ' = μ x0²` away from zero), lies in `(0, 1]` and
//!   peaks at 1 for `x = 0`. `x0` is a rate floor per axis (default 1 deg/s pitch, 2 deg/s
//!   roll, 0.5 deg/s yaw: about the rates of the references' smooth changes).
//! - **Error units.** `(|E| + 1)²` is printed on raw errors; with metres and radians the
//!   altitude term would dwarf the angle terms by four orders of magnitude. Errors are
//!   divided by a scale (default 5 m, 5 deg) and clipped at `error_clip` (default 4 scales)
//!   so that one badly lost channel costs at most `μ (error_clip + 1)²` a step.
//! - `η` is bounded by the guard of [`super::robust`], so every term is bounded; see
//!   [`RewardConfig::bounds`].
//! - Without the robust terms (the ablation) the `η` terms are left out of the reward as
//!   well as the observation.
//!
//! The thesis gives no weights. Defaults: every error weight 1 but the bank's, every `η`
//! weight 0.1 (so that `η`, at most about 16, shifts a step's reward by at most 1.6, less
//! than the error term's range), every rate weight 0.5. The bank error weighs 0.1 (`μ4`; 1
//! in the thesis-literal setting): the references give a heading and a bank that disagree
//! whenever the heading steps while the bank reference is level, and the aircraft can only
//! correct its heading by banking; with equal weights the learnt controller held the bank
//! and kept the heading error.

use serde::{Deserialize, Serialize};

use crate::error::{Result, RlError};

/// Weights and shapes of the reward.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// `μ1..μ9` of eqs. 5.27–5.28, in the printed order. Default
    /// `[1, 0.1, 0.5, 0.1, 1, 0.1, 0.1, 0.5, 0.5]` (thesis-literal setting: `μ4 = 1`).
    pub mu: [f64; 9],
    /// Altitude error scale of `|E_h|` (m). Default 5.
    pub altitude_error_scale_m: f64,
    /// Angle error scale of `|E_φ|`, `|E_ψ|` (deg). Default 5.
    pub angle_error_scale_deg: f64,
    /// Clip of a scaled error. Default 4.
    pub error_clip: f64,
    /// Rate floor `x0` of `B(q)` (deg/s). Default 1.
    pub pitch_rate_floor_deg_s: f64,
    /// Rate floor of `B(p)` (deg/s). Default 2.
    pub roll_rate_floor_deg_s: f64,
    /// Rate floor of `B(r)` (deg/s). Default 0.5.
    pub yaw_rate_floor_deg_s: f64,
    /// Magnitude of the penalty beyond an actuator limit (eq. 5.25). Default 100.
    pub penalty: f64,
    /// The bonus near zero error (eq. 5.26). Default 10.
    pub bonus: f64,
    /// Altitude band of the bonus (m): "≈ 0". Default 1.
    pub bonus_altitude_m: f64,
    /// Angle band of the bonus (deg), for both `E_ψ` and `E_φ`. Default 1.
    pub bonus_angle_deg: f64,
    /// The factor the learner sees the reward (5.24) multiplied by. Default 1 (the printed
    /// reward); the terms logged per step stay unscaled.
    pub scale: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            mu: [1.0, 0.1, 0.5, 0.1, 1.0, 0.1, 0.1, 0.5, 0.5],
            altitude_error_scale_m: 5.0,
            angle_error_scale_deg: 5.0,
            error_clip: 4.0,
            pitch_rate_floor_deg_s: 1.0,
            roll_rate_floor_deg_s: 2.0,
            yaw_rate_floor_deg_s: 0.5,
            penalty: 100.0,
            bonus: 10.0,
            bonus_altitude_m: 1.0,
            bonus_angle_deg: 1.0,
            scale: 1.0,
        }
    }
}

/// The terms of one step's reward.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RewardTerms {
    /// The error terms `-μ (|E| + 1)²`, summed.
    pub error: f64,
    /// The robust terms `-μ η`, summed.
    pub eta: f64,
    /// The bounded rate terms `μ B(x)`, summed.
    pub rate: f64,
    /// `r_penalty`.
    pub penalty: f64,
    /// `r_bonus`.
    pub bonus: f64,
}

impl RewardTerms {
    /// `R_total` (eq. 5.24).
    pub fn total(&self) -> f64 {
        self.error + self.eta + self.rate + self.penalty + self.bonus
    }
}

/// `B(x) = x0² / (x² + x0²)`, the bounded `1/x²` of the module notes.
#[inline]
pub fn bounded_inverse_square(x: f64, floor: f64) -> f64 {
    let f2 = floor * floor;
    f2 / (x * x + f2)
}

impl RewardConfig {
    /// Checks every value, naming the key at fault.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, v: f64, accepted: &str| {
            Err(RlError::InvalidConfig {
                key: format!("ftc.reward.{key}"),
                value: v.to_string(),
                accepted: accepted.into(),
            })
        };
        for (i, m) in self.mu.iter().enumerate() {
            if !(m.is_finite() && *m >= 0.0) {
                return bad(&format!("mu[{i}]"), *m, "a finite weight >= 0");
            }
        }
        for (k, v) in [
            ("altitude_error_scale_m", self.altitude_error_scale_m),
            ("angle_error_scale_deg", self.angle_error_scale_deg),
            ("error_clip", self.error_clip),
            ("pitch_rate_floor_deg_s", self.pitch_rate_floor_deg_s),
            ("roll_rate_floor_deg_s", self.roll_rate_floor_deg_s),
            ("yaw_rate_floor_deg_s", self.yaw_rate_floor_deg_s),
            ("bonus_altitude_m", self.bonus_altitude_m),
            ("bonus_angle_deg", self.bonus_angle_deg),
            ("scale", self.scale),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(k, v, "a finite number > 0");
            }
        }
        for (k, v) in [("penalty", self.penalty), ("bonus", self.bonus)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(k, v, "a finite number >= 0");
            }
        }
        Ok(())
    }

    fn error_term(&self, mu: f64, e: f64, scale: f64) -> f64 {
        let s = (e.abs() / scale).min(self.error_clip);
        -mu * (s + 1.0).powi(2)
    }

    /// The longitudinal reward: altitude error (m), `η_e` (0 without robust terms), pitch
    /// rate (rad/s), whether a command was beyond its limit.
    pub fn lon(&self, e_h: f64, eta_e: f64, q: f64, beyond: bool) -> RewardTerms {
        let m = &self.mu;
        RewardTerms {
            error: self.error_term(m[0], e_h, self.altitude_error_scale_m),
            eta: -m[1] * eta_e,
            rate: m[2] * bounded_inverse_square(q, self.pitch_rate_floor_deg_s.to_radians()),
            penalty: if beyond { -self.penalty } else { 0.0 },
            bonus: if e_h.abs() < self.bonus_altitude_m { self.bonus } else { 0.0 },
        }
    }

    /// The lateral reward: roll and heading errors (rad), `η_a` and `η_r` (0 without robust
    /// terms), roll and yaw rates (rad/s), whether a command was beyond its limit.
    #[allow(clippy::too_many_arguments)]
    pub fn lat(&self, e_phi: f64, e_psi: f64, eta_a: f64, eta_r: f64, p: f64, r: f64, beyond: bool) -> RewardTerms {
        let m = &self.mu;
        let scale = self.angle_error_scale_deg.to_radians();
        let band = self.bonus_angle_deg.to_radians();
        RewardTerms {
            error: self.error_term(m[3], e_phi, scale) + self.error_term(m[4], e_psi, scale),
            eta: -m[5] * eta_a - m[6] * eta_r,
            rate: m[7] * bounded_inverse_square(p, self.roll_rate_floor_deg_s.to_radians())
                + m[8] * bounded_inverse_square(r, self.yaw_rate_floor_deg_s.to_radians()),
            penalty: if beyond { -self.penalty } else { 0.0 },
            bonus: if e_phi.abs() < band && e_psi.abs() < band { self.bonus } else { 0.0 },
        }
    }

    /// The range `[low, high]` of one step's lon and lat rewards, given the bounds of
    /// `|η_e|`, `|η_r|` (`eta`) and `|η_a|` (`eta_a`).
    pub fn bounds(&self, eta: f64, eta_a: f64) -> ([f64; 2], [f64; 2]) {
        let m = &self.mu;
        let worst = (self.error_clip + 1.0).powi(2);
        let lon = [-m[0] * worst - m[1] * eta - self.penalty, -m[0] + m[1] * eta + m[2] + self.bonus];
        let lat = [
            -(m[3] + m[4]) * worst - m[5] * eta_a - m[6] * eta - self.penalty,
            -(m[3] + m[4]) + m[5] * eta_a + m[6] * eta + m[7] + m[8] + self.bonus,
        ];
        (lon, lat)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::ftc::robust::{RobustConfig, eta_bound};

    #[test]
    fn the_bounded_inverse_square_matches_one_over_x_squared_away_from_zero() {
        let f = 0.02;
        assert_eq!(bounded_inverse_square(0.0, f), 1.0);
        for &x in &[0.2, 1.0, 10.0] {
            let printed = f * f / (x * x);
            assert!((bounded_inverse_square(x, f) / printed - 1.0).abs() < 0.01, "{x}");
        }
        assert!(bounded_inverse_square(f64::MAX, f) >= 0.0);
    }

    #[test]
    fn every_reward_lies_within_its_bounds_and_the_extremes_are_reached() {
        let c = RewardConfig::default();
        let rc = RobustConfig::default();
        let (e, ea) = (eta_bound(rc.omega_limit), rc.eta_a_bound());
        let (lon_b, lat_b) = c.bounds(e, ea);
        assert!((lon_b[0] - (-25.0 - 1.6085536923187668 - 100.0)).abs() < 1e-9, "{lon_b:?}");
        let mut n = 0;
        for &err in &[0.0, 0.3, 2.0, 50.0, 1e9, -1e9] {
            for &eta in &[-e, 0.0, 1.0, e] {
                for &rate in &[0.0, 0.01, 5.0, 1e12] {
                    for &beyond in &[false, true] {
                        let lo = c.lon(err, eta, rate, beyond).total();
                        assert!(lo >= lon_b[0] - 1e-9 && lo <= lon_b[1] + 1e-9, "{lo} {lon_b:?}");
                        let la = c.lat(err, err, eta.min(ea).max(-ea), eta, rate, rate, beyond).total();
                        assert!(la >= lat_b[0] - 1e-9 && la <= lat_b[1] + 1e-9, "{la} {lat_b:?}");
                        n += 1;
                    }
                }
            }
        }
        assert_eq!(n, 192);
        // Perfect tracking at rest is the top of the range (minus eta's share).
        let top = c.lon(0.0, 0.0, 0.0, false);
        assert_eq!(top.total(), -1.0 + 0.5 + 10.0);
        assert_eq!(c.lon(0.0, 0.0, 0.0, true).penalty, -100.0);
        assert_eq!(c.lat(0.01, 0.0, 0.0, 0.0, 0.0, 0.0, false).bonus, 10.0);
        assert_eq!(c.lat(0.02, 0.0, 0.0, 0.0, 0.0, 0.0, false).bonus, 0.0);
    }
}
