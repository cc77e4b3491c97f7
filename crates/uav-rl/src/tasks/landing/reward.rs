//! The landing reward, eqs. (4.58)–(4.63), with the guards its divisions need.
//!
//! `R = r_d + r_v + r_p + r_b`:
//!
//! - distance (4.58–4.59): `r_d = −ω1 (dis_t − dis_{t−1})`, `dis` the 3-D distance from the
//!   UAV to the deck centre;
//! - velocity (4.60): `r_v = ω2 Σ_i 1/(Δv_i)² + ω3 Σ_i v_i/e_i` over the three axes;
//! - penalty (4.61): `−10 dis_t` when the UAV reaches the deck's height (`e_z ≈ 0`);
//! - bonus (4.62): `+100` when it reaches it with `dis_t ≈ 0`.
//!
//! Departures from the printed formulas, and why:
//!
//! - Eq. (4.60) divides by `(Δv_i)²`, zero whenever an axis's velocity does not change
//!   between two decisions (at rest, at the start), and by `e_i`, zero whenever the UAV is
//!   exactly over the centre on that axis. Both terms are guarded: the smoothness term is
//!   `1 / max((Δv_i)², δ_v²)` (so it saturates at `1/δ_v²` for changes below
//!   `smooth_floor_m_s`), and the closing term is `v_i e_i / (e_i² + δ_e²)`, which equals
//!   `v_i / e_i` for `|e_i| ≫ δ_e = ratio_floor_m` and goes smoothly through zero instead of
//!   changing sign through infinity. With the guards the per-step reward is bounded, which
//!   the critics' regression needs.
//! - `v` is the UAV's velocity relative to the deck and `e` points from the UAV to the deck
//!   centre, so `v_i e_i > 0` means closing in on axis `i`: the reading under which a
//!   positive ω3 rewards the approach. (With `e = UAV − deck` the term would reward flying
//!   away.)
//! - "`e_z ≈ 0`" is the touchdown event: the step in which the UAV reaches the deck's
//!   height, over the deck or not. "`dis_t ≈ 0`" is a centre landing (horizontal error below
//!   the centre threshold) at a sink rate the vehicle survives. Leaving the capture volume
//!   ends the episode with the same `−10 dis_t` penalty.
//! - Added: every failed end (touching down beside the deck, crashing onto it faster than
//!   the crash speed, leaving the capture volume) also costs `failure_penalty`. With the
//!   printed terms alone a dive onto the deck costs about −3 and collects the distance
//!   reward early, so under the thesis's discount (0.98) it was worth about as much as a
//!   slow precise landing, and TD3 learned to dive; the thesis's "punish terrible
//!   operations" covers it.
//! - The thesis gives ω1–ω3 no values. Defaults: ω1 = 10 (the distance term then totals
//!   about 10 × the initial distance, 15–25, a fraction of the bonus); ω2 = 1e-4 with
//!   δ_v = 0.1 m/s, so the smoothness term is at most 0.03 per step and at most 18 over the
//!   300 steps of the time limit, less than the bonus, so hovering never pays better than
//!   landing; ω3 = 0.05 with δ_e = 0.1 m, at most 0.125 per axis and step at 0.5 m/s.

use serde::{Deserialize, Serialize};

use crate::error::{Result, RlError};

/// Weights and guards of the reward.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// ω1 of eq. (4.58) (1/m). Default 10.
    pub w_distance: f64,
    /// ω2 of eq. (4.60) (m²/s²). Default 1e-4.
    pub w_smooth: f64,
    /// ω3 of eq. (4.60) (m·s/m, i.e. s). Default 0.05.
    pub w_closing: f64,
    /// δ_v: velocity changes below this count as this (m/s). Default 0.1.
    pub smooth_floor_m_s: f64,
    /// δ_e: the closing ratio's softening length (m). Default 0.1.
    pub ratio_floor_m: f64,
    /// Gain of the touchdown penalty (4.61) (1/m). Default 10, the thesis's.
    pub penalty_gain: f64,
    /// The centre-landing bonus (4.62). Default 100, the thesis's.
    pub bonus: f64,
    /// Cost of a failed end (see the module docs). Default 50: half the bonus, more than
    /// anything the distance and velocity terms collect in an episode.
    pub failure_penalty: f64,
    /// The bonus is paid only for a centre landing sinking at most this fast relative to
    /// the deck (m/s). Default 1.0, the crash speed (`landing.crash_speed_m_s`'s default):
    /// "`dis_t ≈ 0`" at a rate the vehicle survives.
    pub bonus_sink_m_s: f64,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            w_distance: 10.0,
            w_smooth: 1e-4,
            w_closing: 0.05,
            smooth_floor_m_s: 0.1,
            ratio_floor_m: 0.1,
            penalty_gain: 10.0,
            bonus: 100.0,
            failure_penalty: 50.0,
            bonus_sink_m_s: 1.0,
        }
    }
}

impl RewardConfig {
    /// Checks every value, naming the key.
    pub fn validate(&self) -> Result<()> {
        for (key, v) in [
            ("reward.w_distance", self.w_distance),
            ("reward.w_smooth", self.w_smooth),
            ("reward.w_closing", self.w_closing),
            ("reward.penalty_gain", self.penalty_gain),
            ("reward.bonus", self.bonus),
            ("reward.failure_penalty", self.failure_penalty),
            ("reward.bonus_sink_m_s", self.bonus_sink_m_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RlError::InvalidConfig {
                    key: key.into(),
                    value: v.to_string(),
                    accepted: "a finite number >= 0".into(),
                });
            }
        }
        for (key, v) in
            [("reward.smooth_floor_m_s", self.smooth_floor_m_s), ("reward.ratio_floor_m", self.ratio_floor_m)]
        {
            if !(v.is_finite() && v > 0.0) {
                return Err(RlError::InvalidConfig {
                    key: key.into(),
                    value: v.to_string(),
                    accepted: "a finite number > 0 (it guards a division)".into(),
                });
            }
        }
        Ok(())
    }
}

/// How a step ended, as far as the reward is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepEvent {
    /// Still flying.
    Flying,
    /// Reached the deck's height; `centre` when it earns the bonus.
    Touchdown {
        /// A centre landing at a survivable sink rate.
        centre: bool,
        /// Beside the deck or too fast: a failure.
        failed: bool,
    },
    /// Left the capture volume.
    OutOfBounds,
}

/// The four terms of one step and their sum.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardTerms {
    /// `r_d` (4.58).
    pub distance: f64,
    /// The smoothness half of `r_v` (4.60).
    pub smooth: f64,
    /// The closing half of `r_v` (4.60).
    pub closing: f64,
    /// `r_p` (4.61).
    pub penalty: f64,
    /// `r_b` (4.62).
    pub bonus: f64,
}

impl RewardTerms {
    /// `R_land` (4.63).
    pub fn total(&self) -> f64 {
        self.distance + self.smooth + self.closing + self.penalty + self.bonus
    }
}

/// The guarded `1/(Δv)²` of one axis.
pub fn smooth_term(dv: f64, floor: f64) -> f64 {
    1.0 / (dv * dv).max(floor * floor)
}

/// The guarded `v/e` of one axis.
pub fn closing_term(v: f64, e: f64, floor: f64) -> f64 {
    v * e / (e * e + floor * floor)
}

/// What the reward of one step is computed from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepMotion {
    /// Distance to the deck centre now (m).
    pub dis: f64,
    /// Distance to the deck centre at the previous decision (m).
    pub dis_prev: f64,
    /// Velocity relative to the deck now (m/s).
    pub v: [f64; 3],
    /// Velocity relative to the deck at the previous decision (m/s).
    pub v_prev: [f64; 3],
    /// Deck centre minus UAV (m).
    pub e: [f64; 3],
    /// The horizontal distance the touchdown penalty uses (m).
    pub horizontal: f64,
}

/// The reward of one step.
pub fn reward(c: &RewardConfig, m: &StepMotion, event: StepEvent) -> RewardTerms {
    let StepMotion { dis, dis_prev, v, v_prev, e, horizontal } = *m;
    let mut t = RewardTerms { distance: -c.w_distance * (dis - dis_prev), ..RewardTerms::default() };
    for i in 0..3 {
        t.smooth += c.w_smooth * smooth_term(v[i] - v_prev[i], c.smooth_floor_m_s);
        t.closing += c.w_closing * closing_term(v[i], e[i], c.ratio_floor_m);
    }
    match event {
        StepEvent::Flying => {}
        StepEvent::Touchdown { centre, failed } => {
            t.penalty = -c.penalty_gain * horizontal;
            if failed {
                t.penalty -= c.failure_penalty;
            }
            if centre {
                t.bonus = c.bonus;
            }
        }
        StepEvent::OutOfBounds => t.penalty = -c.penalty_gain * dis - c.failure_penalty,
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[allow(clippy::too_many_arguments)]
    fn at(
        c: &RewardConfig,
        dis: f64,
        dis_prev: f64,
        v: [f64; 3],
        v_prev: [f64; 3],
        e: [f64; 3],
        horizontal: f64,
        event: StepEvent,
    ) -> RewardTerms {
        reward(c, &StepMotion { dis, dis_prev, v, v_prev, e, horizontal }, event)
    }

    #[test]
    fn guards_keep_the_velocity_terms_finite_and_bounded() {
        let c = RewardConfig::default();
        // No velocity change at all (hover, first step): the floor, not infinity.
        assert!((smooth_term(0.0, c.smooth_floor_m_s) - 100.0).abs() < 1e-9);
        assert_eq!(smooth_term(1e-300, c.smooth_floor_m_s), smooth_term(0.0, c.smooth_floor_m_s));
        assert!((smooth_term(0.5, c.smooth_floor_m_s) - 4.0).abs() < 1e-12);
        // Exactly over the centre on an axis: zero, not a division by zero.
        assert_eq!(closing_term(0.4, 0.0, c.ratio_floor_m), 0.0);
        // Far from the centre the guarded ratio is the printed v/e.
        let far = closing_term(0.4, 2.0, c.ratio_floor_m);
        assert!((far - 0.2).abs() < 0.2 * 0.003, "{far}");
        // The closing ratio never exceeds |v| / (2 δ_e).
        for k in -100..=100 {
            let e = k as f64 * 0.003;
            assert!(closing_term(0.5, e, 0.1).abs() <= 0.5 / 0.2 + 1e-12);
        }
        // Closing in (v along e) is rewarded, flying away is not.
        assert!(closing_term(0.3, 1.0, 0.1) > 0.0 && closing_term(-0.3, 1.0, 0.1) < 0.0);
        let r = at(&c, 1.0, 1.0, [0.0; 3], [0.0; 3], [0.0; 3], 0.0, StepEvent::Flying);
        assert!(r.total().is_finite());
        assert!((r.smooth - 3.0 * 1e-4 * 100.0).abs() < 1e-12);
    }

    #[test]
    fn penalty_and_bonus_only_at_touchdown() {
        let c = RewardConfig::default();
        let r = at(&c, 1.2, 1.25, [0.0; 3], [0.0; 3], [0.0; 3], 0.05, StepEvent::Flying);
        assert_eq!((r.penalty, r.bonus), (0.0, 0.0));
        assert!((r.distance - 0.5).abs() < 1e-12);
        let r =
            at(&c, 0.05, 0.1, [0.0; 3], [0.0; 3], [0.0; 3], 0.05, StepEvent::Touchdown { centre: true, failed: false });
        assert!((r.penalty + 0.5).abs() < 1e-12 && r.bonus == 100.0);
        let r = at(
            &c,
            0.25,
            0.3,
            [0.0; 3],
            [0.0; 3],
            [0.0; 3],
            0.25,
            StepEvent::Touchdown { centre: false, failed: false },
        );
        assert!((r.penalty + 2.5).abs() < 1e-12 && r.bonus == 0.0);
        // Beside the deck or too fast: the failure penalty on top.
        let r =
            at(&c, 0.4, 0.5, [0.0; 3], [0.0; 3], [0.0; 3], 0.4, StepEvent::Touchdown { centre: false, failed: true });
        assert!((r.penalty + 4.0 + 50.0).abs() < 1e-12 && r.bonus == 0.0);
        let r = at(&c, 4.0, 3.9, [0.0; 3], [0.0; 3], [0.0; 3], 4.0, StepEvent::OutOfBounds);
        assert!((r.penalty + 40.0 + 50.0).abs() < 1e-12);
    }

    #[test]
    fn bad_guards_are_refused() {
        let c = RewardConfig { smooth_floor_m_s: 0.0, ..RewardConfig::default() };
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("reward.smooth_floor_m_s"), "{e}");
    }
}
