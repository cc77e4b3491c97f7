//! The classical controller beside the learned one: the cascade's PID position loop
//! ([`PositionController`]) holding each waypoint as its setpoint.

use uav_dynamics::control::quadrotor_cascade::{PositionController, Setpoint};

use super::{Hover, HoverConfig};
use crate::env::{Env, StepOutcome};
use crate::error::{Result, RlError};
use crate::task::Baseline;

/// The PID position loop flying the hover task through the agent's own action interface:
/// its acceleration command, normalised by the task's bounds, is the action. It reads the
/// true position and velocity (no estimator), which is the best a PID can be given.
#[derive(Debug, Clone)]
pub struct PidBaseline {
    controller: PositionController,
    dt: f64,
}

impl PidBaseline {
    /// The loop configured by `config.position_loop`.
    pub fn new(config: &HoverConfig) -> Result<Self> {
        let controller = PositionController::new(config.position_loop).map_err(|e| RlError::InvalidConfig {
            key: "position_loop".into(),
            value: "see message".into(),
            accepted: e.to_string(),
        })?;
        Ok(Self { controller, dt: config.decision_dt_s })
    }
}

impl Baseline<Hover> for PidBaseline {
    fn reset(&mut self, _env: &Hover) {
        self.controller.reset();
    }

    fn step(&mut self, env: &mut Hover, obs: &mut [f32]) -> StepOutcome {
        let setpoint = Setpoint::hover(env.waypoint(), 0.0);
        let a = self.controller.update(env.quadrotor(), &setpoint, self.dt);
        let b = env.config().accel_bounds();
        // NED north, east, down to the action's east, north, up.
        let enu = [a.y, a.x, -a.z];
        let action: [f32; 3] = [0, 1, 2].map(|i| (enu[i] / b[i]).clamp(-1.0, 1.0) as f32);
        env.step(&action, obs)
    }
}
