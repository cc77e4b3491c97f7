//! Randomised vehicles for training (domain randomisation): each episode on the nominal
//! ("sim") model draws its own vehicle, lag, delay, gusts and sensor noise, so that a
//! policy polished in simulation has met the kind of mismatch the "real" model has
//! ([`RealModelConfig`]) before it meets the "real" model itself.
//!
//! Why: a policy polished on the one nominal vehicle learns that a zero vertical command
//! holds altitude, because on that vehicle it does. On the "real" model (10 % heavier, 5 %
//! less thrust) a zero command sinks at 1.34 m/s², and the polished policy, which never
//! needed to answer a sink rate with thrust, fell onto the deck at 1.5 m/s in every trial.
//! Drawn vehicles make the sink rate something the policy must answer.
//!
//! The ranges are the uncertainties a vehicle of this kind has (mass with and without a
//! battery, guards and markers; worn or new propellers; motor response; a guard's drag; the
//! radio link's latency), not fitted to the "real" model: the "real" model's values lie
//! inside them, its disturbances at the middle of theirs. The evaluation scenarios
//! (`shuttle`, `circle-real`, …) and the transfer stage fly without it.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Result, RlError};
use crate::tasks::landing::real::RealModelConfig;

/// The ranges an episode's vehicle is drawn from (each uniform), the `[landing.randomize]`
/// section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomizeConfig {
    /// Draw a vehicle per episode on the nominal model. Default false (the nominal vehicle:
    /// what the gym environment and every evaluation fly); the landing preset turns it on
    /// for training.
    pub enabled: bool,
    /// Mass relative to the nominal, `[low, high]`. Default `[0.95, 1.12]`.
    pub mass_factor: [f64; 2],
    /// Thrust coefficient relative to the nominal. Default `[0.95, 1.05]`. With the mass's
    /// range the heaviest, weakest vehicle still climbs at 0.2 m/s² on the largest vertical
    /// command (`validate` requires that every drawn vehicle can hover).
    pub thrust_factor: [f64; 2],
    /// Motor time constant relative to the nominal. Default `[0.8, 2.0]`.
    pub motor_lag_factor: [f64; 2],
    /// Linear drag relative to the nominal. Default `[0.8, 2.0]`.
    pub drag_factor: [f64; 2],
    /// Largest control delay (decisions); each episode draws 0 to this many, equally likely.
    /// Default 1.
    pub max_delay_steps: usize,
    /// Gust strength and sensor noise as a multiple of the "real" model's (`landing.real`),
    /// `[low, high]`. Default `[0, 2]`.
    pub disturbance_scale: [f64; 2],
}

impl Default for RandomizeConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            mass_factor: [0.95, 1.12],
            thrust_factor: [0.95, 1.05],
            motor_lag_factor: [0.8, 2.0],
            drag_factor: [0.8, 2.0],
            max_delay_steps: 1,
            disturbance_scale: [0.0, 2.0],
        }
    }
}

impl RandomizeConfig {
    /// Checks every range, naming the key; `max_accel_z_m_s2` and `gravity_m_s2` bound the
    /// weakest vehicle, which must still be able to hover.
    pub fn validate(&self, max_accel_z_m_s2: f64, gravity_m_s2: f64) -> Result<()> {
        let bad = |key: &str, value: String, accepted: &str| {
            Err(RlError::InvalidConfig { key: format!("randomize.{key}"), value, accepted: accepted.into() })
        };
        for (key, [lo, hi]) in [
            ("mass_factor", self.mass_factor),
            ("thrust_factor", self.thrust_factor),
            ("motor_lag_factor", self.motor_lag_factor),
            ("drag_factor", self.drag_factor),
        ] {
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi && hi <= 10.0) {
                return bad(key, format!("[{lo}, {hi}]"), "[low, high] with 0 < low <= high <= 10");
            }
        }
        let [lo, hi] = self.disturbance_scale;
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo <= hi && hi <= 100.0) {
            return bad("disturbance_scale", format!("[{lo}, {hi}]"), "[low, high] with 0 <= low <= high <= 100");
        }
        if self.max_delay_steps > 20 {
            return bad("max_delay_steps", self.max_delay_steps.to_string(), "an integer in 0..=20");
        }
        // The cascade commands the nominal vehicle's thrust for g + a_z; the weakest drawn
        // vehicle gets thrust_low / mass_high of it.
        let ratio = self.thrust_factor[0] / self.mass_factor[1];
        let least = gravity_m_s2 / (gravity_m_s2 + max_accel_z_m_s2);
        if self.enabled && ratio <= least {
            return bad(
                "thrust_factor",
                format!(
                    "{:?} with mass_factor {:?} (weakest vehicle {ratio:.3})",
                    self.thrust_factor, self.mass_factor
                ),
                &format!(
                    "ranges whose weakest vehicle, thrust_factor low / mass_factor high, exceeds {least:.3} (g / (g + max_accel_z_m_s2)), so that it can hover"
                ),
            );
        }
        Ok(())
    }

    /// An episode's vehicle: factors and disturbances drawn from the ranges, the
    /// disturbances' shapes (correlation times) from `real`.
    pub fn draw(&self, real: &RealModelConfig, rng: &mut ChaCha8Rng) -> RealModelConfig {
        let mut u = |[lo, hi]: [f64; 2]| if hi > lo { rng.random_range(lo..=hi) } else { lo };
        let mass_factor = u(self.mass_factor);
        let thrust_factor = u(self.thrust_factor);
        let motor_lag_factor = u(self.motor_lag_factor);
        let drag_factor = u(self.drag_factor);
        let scale = u(self.disturbance_scale);
        let control_delay_steps = rng.random_range(0..=self.max_delay_steps);
        let mut wind = real.wind;
        wind.mean_mps = wind.mean_mps.map(|m| m * scale);
        wind.sigma_mps = wind.sigma_mps.map(|s| s * scale);
        RealModelConfig {
            mass_factor,
            thrust_factor,
            motor_lag_factor,
            drag_factor,
            wind,
            position_noise_m: real.position_noise_m * scale,
            velocity_noise_m_s: real.velocity_noise_m_s * scale,
            control_delay_steps,
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    #[test]
    fn draws_stay_inside_the_ranges_and_cover_them() {
        let r = RandomizeConfig { enabled: true, ..RandomizeConfig::default() };
        r.validate(2.0, 9.81).unwrap();
        let real = RealModelConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let draws: Vec<_> = (0..2_000).map(|_| r.draw(&real, &mut rng)).collect();
        let span = |f: &dyn Fn(&RealModelConfig) -> f64| {
            draws.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
        };
        for (range, (lo, hi)) in [
            (r.mass_factor, span(&|d| d.mass_factor)),
            (r.thrust_factor, span(&|d| d.thrust_factor)),
            (r.motor_lag_factor, span(&|d| d.motor_lag_factor)),
            (r.drag_factor, span(&|d| d.drag_factor)),
        ] {
            assert!(lo >= range[0] && hi <= range[1], "{lo} {hi} outside {range:?}");
            assert!(lo < range[0] + 0.01 * (range[1] - range[0]) && hi > range[1] - 0.01 * (range[1] - range[0]));
        }
        let delays: Vec<usize> = draws.iter().map(|d| d.control_delay_steps).collect();
        assert!(delays.contains(&0) && delays.contains(&1) && delays.iter().all(|&d| d <= 1));
        let (lo, hi) = span(&|d| d.velocity_noise_m_s / real.velocity_noise_m_s);
        assert!(lo < 0.02 && hi > 1.98 && hi <= 2.0, "{lo} {hi}");
        // The wind keeps the real model's shape and scales with the sensor noise.
        for d in &draws {
            let s = d.velocity_noise_m_s / real.velocity_noise_m_s;
            assert!((d.wind.sigma_mps[0] - s * real.wind.sigma_mps[0]).abs() < 1e-12);
            assert_eq!(d.wind.tau_s, real.wind.tau_s);
        }
        // The "real" model is one of the vehicles it draws.
        assert!(r.mass_factor[0] <= real.mass_factor && real.mass_factor <= r.mass_factor[1]);
        assert!(r.thrust_factor[0] <= real.thrust_factor && real.thrust_factor <= r.thrust_factor[1]);
    }

    #[test]
    fn a_range_whose_weakest_vehicle_cannot_hover_is_refused() {
        let r = RandomizeConfig { enabled: true, mass_factor: [1.0, 1.3], ..RandomizeConfig::default() };
        let e = r.validate(2.0, 9.81).unwrap_err().to_string();
        assert!(e.contains("randomize.thrust_factor") && e.contains("hover"), "{e}");
        let r = RandomizeConfig { drag_factor: [2.0, 1.0], ..RandomizeConfig::default() };
        assert!(r.validate(2.0, 9.81).unwrap_err().to_string().contains("randomize.drag_factor"));
    }
}
