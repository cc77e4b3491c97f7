//! The inner PID yaw loop of the path-following task (section 4.1.3, Fig. 4.2): it turns the
//! agent's yaw command `ψ_d` into the deflections `[δr, δa]` of the model of eqs. 4.18–4.21.
//!
//! The thesis says only that PID controllers achieve yaw stability. The structure here:
//!
//! - the yaw command is limited to `±max_yaw_command_deg` (30 deg, section 4.1.1);
//! - the aileron closes the heading loop, `δa = PID(ψ_d - ψ)`, with the derivative taken on
//!   the measured yaw rate (`d(ψ_d - ψ)/dt = -r` for a command held between decisions), so a
//!   new command causes no derivative kick; the error is wrapped to `(-π, π]`. This loop
//!   stabilises the open-loop unstable mode: its eigenvalue `+0.0690` is the heading
//!   integrator `ψ' = r` (mode shape almost pure `ψ`), which the `0.0706 ψ` term of the `β`
//!   row pushes from zero into the right half-plane;
//! - the rudder drives the sideslip to zero, `δr = PID(0 - β)`: turn coordination, so the
//!   course `χ = ψ + β` follows the heading.
//!
//! Default gains were tuned by simulating the zero-order-hold model at its 0.01 s step with
//! the 25 deg deflection limits: a 20 deg yaw step settles to within 2 % in about 0.3 s with
//! under 1 % overshoot, and the loop stays stable with every gain scaled by 0.1 to 10. The
//! closed-loop poles (no saturation) are `-10.99 ± 9.75i`, `-4.81 ± 2.13i` and `-0.050`; the
//! slow one belongs to the integrator and carries a tiny residue.
//!
//! The printed `B` gives each surface a roll acceleration of about 300 rad/s² per radian
//! and the model has no roll angle, so holding a heading leaves a steady roll rate (about
//! -76 deg/s at a 20 deg heading) and transients of hundreds of degrees per second in `p`.
//! Those numbers belong to the printed model; `p` does not enter the kinematics.

use nalgebra::{Vector2, Vector4};
use serde::{Deserialize, Serialize};

use crate::control::pid::{Pid, PidConfig};
use crate::error::{Result, check_range};
use crate::frames::wrap_pi;
use crate::models::fixed_wing_lateral::FixedWingLateral;

/// Gains and limits of the yaw loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct YawLoopConfig {
    /// Limit on the yaw command (deg, symmetric). Default 30 (section 4.1.1).
    pub max_yaw_command_deg: f64,
    /// Heading PID: aileron (rad) per yaw error (rad). Default kp 2, ki 0.1 /s, kd 0.2 s,
    /// output limit 25 deg (the model's default aileron limit, so that anti-windup acts
    /// where the surface saturates).
    pub yaw: PidConfig,
    /// Sideslip PID: rudder (rad) per sideslip error (rad). Default kp 2, output limit 25 deg.
    pub sideslip: PidConfig,
}

impl Default for YawLoopConfig {
    fn default() -> Self {
        let limit = 25f64.to_radians();
        Self {
            max_yaw_command_deg: 30.0,
            yaw: PidConfig::gains(2.0, 0.1, 0.2).limited(limit),
            sideslip: PidConfig::gains(2.0, 0.0, 0.0).limited(limit),
        }
    }
}

impl YawLoopConfig {
    /// Checks every value, naming the key at fault.
    pub fn validate(&self) -> Result<()> {
        check_range("max_yaw_command_deg", self.max_yaw_command_deg, 0.0, 180.0, "an angle in [0, 180] deg")?;
        self.yaw.validate()?;
        self.sideslip.validate()
    }
}

/// The yaw loop's state: two PIDs and the command limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct YawLoop {
    /// The configuration it was built from.
    pub config: YawLoopConfig,
    yaw: Pid,
    sideslip: Pid,
    max_command_rad: f64,
}

impl YawLoop {
    /// A loop at rest.
    pub fn new(config: YawLoopConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            yaw: Pid::new(config.yaw),
            sideslip: Pid::new(config.sideslip),
            max_command_rad: config.max_yaw_command_deg.to_radians(),
        })
    }

    /// Clears the integrators.
    pub fn reset(&mut self) {
        self.yaw.reset();
        self.sideslip.reset();
    }

    /// The yaw command limit (rad).
    pub fn max_yaw_command_rad(&self) -> f64 {
        self.max_command_rad
    }

    /// The command `ψ_d` after the limit (rad).
    pub fn limit_command(&self, psi_d: f64) -> f64 {
        psi_d.clamp(-self.max_command_rad, self.max_command_rad)
    }

    /// One update: the deflections `[δr, δa]` (rad) for the command `psi_d` (rad) and the
    /// measured state `[β, p, r, ψ]`, over a step `dt` (s).
    #[inline]
    pub fn update(&mut self, psi_d: f64, x: &Vector4<f64>, dt: f64) -> Vector2<f64> {
        let e = wrap_pi(self.limit_command(psi_d) - x[FixedWingLateral::PSI]);
        let da = self.yaw.update_with_rate(e, -x[FixedWingLateral::R], dt);
        let dr = self.sideslip.update(-x[FixedWingLateral::BETA], dt);
        Vector2::new(dr, da)
    }

    /// Flies `steps` model steps holding the command `psi_d`, as one decision of the agent;
    /// returns the deflections applied on the last step.
    pub fn fly(&mut self, model: &mut FixedWingLateral, psi_d: f64, steps: usize) -> Vector2<f64> {
        let dt = model.dt_s();
        let mut applied = Vector2::zeros();
        for _ in 0..steps {
            let u = self.update(psi_d, &model.state().x, dt);
            applied = model.step(&u);
        }
        applied
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::fixed_wing_lateral::FixedWingLateralConfig;

    #[test]
    fn command_is_limited_to_thirty_degrees() {
        let l = YawLoop::new(YawLoopConfig::default()).unwrap();
        assert_eq!(l.limit_command(1.0), 30f64.to_radians());
        assert_eq!(l.limit_command(-1.0), -30f64.to_radians());
        assert_eq!(l.limit_command(0.1), 0.1);
    }

    #[test]
    fn a_command_beyond_the_limit_ends_at_the_limit() {
        let mut model = FixedWingLateral::new(FixedWingLateralConfig::default()).unwrap();
        let mut l = YawLoop::new(YawLoopConfig::default()).unwrap();
        l.fly(&mut model, 1.5, 1000);
        let psi = model.state().x[FixedWingLateral::PSI];
        assert!((psi - 30f64.to_radians()).abs() < 0.02 * 30f64.to_radians(), "{}", psi.to_degrees());
    }

    #[test]
    fn bad_limit_is_rejected() {
        let c = YawLoopConfig { max_yaw_command_deg: -1.0, ..Default::default() };
        assert!(YawLoop::new(c).is_err());
    }
}
