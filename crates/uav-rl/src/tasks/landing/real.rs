//! The "real" model: a deliberately mismatched stand-in for the QDrone flight tests of
//! section 4.3 (step 3 of Algorithm 5). It is **not** hardware: it is the simulation with
//! the differences a policy trained on the nominal model meets on a real vehicle, chosen so
//! that they are of the kind and size the thesis names ("model uncertainties and sensor
//! inaccuracy"):
//!
//! - the vehicle is heavier than the controller believes (battery, guards, markers) and its
//!   motors give less thrust per RPM² (worn propellers, voltage sag), so the cascade's hover
//!   thrust is short of the weight and a constant acceleration command is needed to hold
//!   altitude;
//! - the motors respond more slowly and the air drags more (propeller guards);
//! - gusts of the indoor arena (fans, the platform's own wake): Gauss–Markov wind;
//! - the motion-capture system measures position with noise and velocity (differentiated
//!   position) with more noise;
//! - the action reaches the vehicle one decision late (radio link and autopilot latency).
//!
//! The cascade and the policy keep the nominal parameters; only the simulated vehicle, its
//! air and its sensors change.

use serde::{Deserialize, Serialize};
use uav_dynamics::models::quadrotor_params::QuadrotorParams;
use uav_dynamics::wind::gauss_markov::{GaussMarkovConfig, GustStart};

use crate::error::{Result, RlError};

/// How the "real" vehicle differs from the nominal one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RealModelConfig {
    /// Mass relative to the nominal (1 = same). Default 1.10: 100 g of battery, guards and
    /// markers on the 1 kg vehicle.
    pub mass_factor: f64,
    /// Thrust coefficient `kf` relative to the nominal. Default 0.95.
    pub thrust_factor: f64,
    /// Motor time constant relative to the nominal. Default 1.5 (0.045 s instead of 0.03).
    pub motor_lag_factor: f64,
    /// Linear drag relative to the nominal. Default 1.5.
    pub drag_factor: f64,
    /// Gusts (earth frame NED, m/s). Default: no mean, σ = 0.3 m/s horizontally and
    /// 0.1 m/s vertically, correlation times 2 s and 1 s, starting stationary.
    pub wind: GaussMarkovConfig,
    /// Standard deviation of the measured position's noise, per axis (m). Default 0.005,
    /// a motion-capture figure with the markers on a vibrating frame.
    pub position_noise_m: f64,
    /// Standard deviation of the measured velocity's noise, per axis (m/s). Default 0.05
    /// (position differenced over one capture frame and filtered).
    pub velocity_noise_m_s: f64,
    /// Decisions by which the applied action lags the chosen one. Default 1 (0.1 s at the
    /// default 10 Hz: radio link plus autopilot).
    pub control_delay_steps: usize,
}

impl Default for RealModelConfig {
    fn default() -> Self {
        Self {
            mass_factor: 1.10,
            thrust_factor: 0.95,
            motor_lag_factor: 1.5,
            drag_factor: 1.5,
            wind: GaussMarkovConfig {
                mean_mps: [0.0; 3],
                sigma_mps: [0.3, 0.3, 0.1],
                tau_s: [2.0, 2.0, 1.0],
                start: GustStart::Stationary,
            },
            position_noise_m: 0.005,
            velocity_noise_m_s: 0.05,
            control_delay_steps: 1,
        }
    }
}

impl RealModelConfig {
    /// Checks every value, naming the key.
    pub fn validate(&self) -> Result<()> {
        for (key, v) in [
            ("real.mass_factor", self.mass_factor),
            ("real.thrust_factor", self.thrust_factor),
            ("real.motor_lag_factor", self.motor_lag_factor),
            ("real.drag_factor", self.drag_factor),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 10.0) {
                return Err(RlError::InvalidConfig {
                    key: key.into(),
                    value: v.to_string(),
                    accepted: "a factor in (0, 10]".into(),
                });
            }
        }
        for (key, v) in
            [("real.position_noise_m", self.position_noise_m), ("real.velocity_noise_m_s", self.velocity_noise_m_s)]
        {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RlError::InvalidConfig {
                    key: key.into(),
                    value: v.to_string(),
                    accepted: "a finite number >= 0".into(),
                });
            }
        }
        if self.control_delay_steps > 20 {
            return Err(RlError::InvalidConfig {
                key: "real.control_delay_steps".into(),
                value: self.control_delay_steps.to_string(),
                accepted: "an integer in 0..=20".into(),
            });
        }
        self.wind.validate().map_err(|e| RlError::InvalidConfig {
            key: "real.wind".into(),
            value: format!("{:?}", self.wind),
            accepted: e.to_string(),
        })
    }

    /// The simulated vehicle's parameters for nominal ones.
    pub fn vehicle(&self, nominal: &QuadrotorParams) -> QuadrotorParams {
        QuadrotorParams {
            mass_kg: nominal.mass_kg * self.mass_factor,
            kf_n_per_rpm2: nominal.kf_n_per_rpm2 * self.thrust_factor,
            km_nm_per_rpm2: nominal.km_nm_per_rpm2 * self.thrust_factor,
            motor_time_constant_s: nominal.motor_time_constant_s * self.motor_lag_factor,
            drag_xy_n_s_per_m: nominal.drag_xy_n_s_per_m * self.drag_factor,
            drag_z_n_s_per_m: nominal.drag_z_n_s_per_m * self.drag_factor,
            ..*nominal
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_real_vehicle_cannot_hover_on_the_nominal_hover_thrust() {
        let nominal = QuadrotorParams::default();
        let real = RealModelConfig::default().vehicle(&nominal);
        real.validate().unwrap();
        // At the nominal hover speed the real vehicle's thrust is 0.95/1.10 of its weight:
        // it sinks at 1.34 m/s² unless the policy asks for more.
        let thrust = 4.0 * real.kf_n_per_rpm2 * nominal.hover_rotor_speed_rpm().powi(2);
        let accel = thrust / real.mass_kg - real.gravity_m_s2;
        assert!((accel + 9.81 * (1.0 - 0.95 / 1.10)).abs() < 1e-9, "{accel}");
        assert!((real.motor_time_constant_s - 0.045).abs() < 1e-12);
        // It still has the authority to hover and climb.
        assert!(real.thrust_to_weight() > 2.5);
    }

    #[test]
    fn bad_factors_name_the_key() {
        let c = RealModelConfig { mass_factor: 0.0, ..RealModelConfig::default() };
        assert!(c.validate().unwrap_err().to_string().contains("real.mass_factor"));
    }
}
