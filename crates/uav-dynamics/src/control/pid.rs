//! A discrete PID controller with output limits and conditional-integration anti-windup.

use serde::{Deserialize, Serialize};

use crate::error::{Result, check_range};

/// Gains and limits of a [`Pid`]. Units follow the loop it closes: `kp` is output units per
/// error unit, `ki` per error unit-second, `kd` per error unit per second.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// Proportional gain. Default 1.
    pub kp: f64,
    /// Integral gain. Default 0.
    pub ki: f64,
    /// Derivative gain. Default 0.
    pub kd: f64,
    /// Symmetric output limit (output units); the output is clamped to `[-limit, limit]`.
    /// Default infinity (no limit).
    pub output_limit: f64,
    /// Limit on the magnitude of the integral term's contribution (output units).
    /// Default infinity.
    pub integral_limit: f64,
}

impl Default for PidConfig {
    fn default() -> Self {
        Self { kp: 1.0, ki: 0.0, kd: 0.0, output_limit: f64::INFINITY, integral_limit: f64::INFINITY }
    }
}

impl PidConfig {
    /// A config with the given gains and no limits.
    pub const fn gains(kp: f64, ki: f64, kd: f64) -> Self {
        Self { kp, ki, kd, output_limit: f64::INFINITY, integral_limit: f64::INFINITY }
    }

    /// The same gains with a symmetric output limit.
    pub const fn limited(self, output_limit: f64) -> Self {
        Self { output_limit, ..self }
    }

    /// Checks that gains are finite and limits positive.
    pub fn validate(&self) -> Result<()> {
        for (k, v) in [("kp", self.kp), ("ki", self.ki), ("kd", self.kd)] {
            check_range(k, v, f64::MIN, f64::MAX, "a finite number")?;
        }
        for (k, v) in [("output_limit", self.output_limit), ("integral_limit", self.integral_limit)] {
            if v.is_nan() || v <= 0.0 {
                return Err(crate::DynamicsError::InvalidParameter {
                    key: k,
                    value: v.to_string(),
                    accepted: "a number > 0 (inf for no limit)",
                });
            }
        }
        Ok(())
    }
}

/// A PID controller. The derivative acts on the error rate given by the caller when it is
/// known exactly (a measured rate avoids the derivative kick of a step reference), and on
/// the backward difference of the error otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pid {
    /// The gains and limits.
    pub config: PidConfig,
    integral: f64,
    prev_error: Option<f64>,
}

impl Pid {
    /// A controller at rest.
    pub fn new(config: PidConfig) -> Self {
        Self { config, integral: 0.0, prev_error: None }
    }

    /// Clears the integral and the derivative memory.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.prev_error = None;
    }

    /// The accumulated integral of the error (error units times seconds).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// One update with the error and the step `dt` (s); the derivative is the backward
    /// difference of the error (zero on the first call).
    pub fn update(&mut self, error: f64, dt: f64) -> f64 {
        let rate = match self.prev_error {
            Some(prev) if dt > 0.0 => (error - prev) / dt,
            _ => 0.0,
        };
        self.update_with_rate(error, rate, dt)
    }

    /// One update with the error, its time derivative, and the step `dt` (s).
    pub fn update_with_rate(&mut self, error: f64, error_rate: f64, dt: f64) -> f64 {
        let c = &self.config;
        self.prev_error = Some(error);
        let candidate = self.integral + error * dt;
        let i_term = |integral: f64| {
            let t = c.ki * integral;
            t.clamp(-c.integral_limit, c.integral_limit)
        };
        let unsat = c.kp * error + i_term(candidate) + c.kd * error_rate;
        let out = unsat.clamp(-c.output_limit, c.output_limit);
        // Conditional integration: keep integrating only while the output is not saturated
        // or the error drives it back out of saturation.
        if out == unsat || (unsat > out && error < 0.0) || (unsat < out && error > 0.0) {
            self.integral = candidate;
            if c.ki != 0.0 {
                let max_int = c.integral_limit / c.ki.abs();
                self.integral = self.integral.clamp(-max_int, max_int);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportional_only() {
        let mut pid = Pid::new(PidConfig::gains(2.0, 0.0, 0.0));
        assert_eq!(pid.update(1.5, 0.01), 3.0);
    }

    #[test]
    fn integral_accumulates_and_resets() {
        let mut pid = Pid::new(PidConfig::gains(0.0, 1.0, 0.0));
        for _ in 0..100 {
            pid.update(1.0, 0.01);
        }
        assert!((pid.integral() - 1.0).abs() < 1e-12);
        pid.reset();
        assert_eq!(pid.integral(), 0.0);
    }

    #[test]
    fn output_is_limited_and_integral_does_not_wind_up() {
        let mut pid = Pid::new(PidConfig::gains(1.0, 10.0, 0.0).limited(1.0));
        for _ in 0..1000 {
            assert!(pid.update(5.0, 0.01).abs() <= 1.0);
        }
        // Saturated from the first step: the integral stayed (nearly) empty.
        assert!(pid.integral() < 0.02, "{}", pid.integral());
    }

    #[test]
    fn closes_a_first_order_loop_without_steady_state_error() {
        // Plant y' = -y + u with PI control tracks a step exactly.
        let mut pid = Pid::new(PidConfig::gains(2.0, 3.0, 0.0));
        let mut y = 0.0;
        let dt = 0.001;
        for _ in 0..20_000 {
            let u = pid.update(1.0 - y, dt);
            y += (-y + u) * dt;
        }
        assert!((y - 1.0).abs() < 1e-6, "{y}");
    }

    #[test]
    fn validate_rejects_bad_limits() {
        assert!(PidConfig::gains(1.0, 0.0, 0.0).limited(0.0).validate().is_err());
        assert!(PidConfig::gains(f64::NAN, 0.0, 0.0).validate().is_err());
        assert!(PidConfig::default().validate().is_ok());
    }
}
