//! The PID landing controller of TILT's step 1 (Algorithm 5): the demonstrator the actor
//! is cloned from.
//!
//! It is a function of the observation alone (the nine numbers of eq. 4.56, de-normalised),
//! so that a memoryless actor can represent it exactly:
//!
//! - horizontally, a PD law on the error to the deck centre and the velocity relative to
//!   the deck, `a_xy = kp e_xy − kd v_xy`, which tracks a deck moving at constant velocity
//!   without a steady lag (the relative velocity is zero there);
//! - vertically, a velocity loop `a_z = kv (v_z,des − v_z)` whose descent speed is gated by
//!   the horizontal error: full `descent_speed_m_s` within `align_radius_m`, none beyond
//!   `gate_radius_m` (hold altitude until aligned), linear between, and slowed to
//!   `touchdown_speed_m_s` over the last `flare_height_m` above the deck.
//!
//! The integral gain is zero: an integrator is a state the observation does not carry, so a
//! memoryless actor could not clone it. Gains (our choice; the thesis gives none): kp 4 s⁻²
//! and kd 3 s⁻¹ put the horizontal closed loop at ωn = 2 rad/s, ζ = 0.75, slow against the
//! cascade's attitude loop (9 s⁻¹); kv 6 s⁻¹. The vertical gain sets how far the sink rate
//! runs away on a vehicle whose hover thrust the cascade underestimates (the "real" model
//! needs 1.55 m/s² of the 2 m/s² command just to hover): the steady sink error is that
//! shortfall over kv. At kv 3 the expert touched the "real" deck at 0.76 m/s (80 centre,
//! 20 platform, 0 failures of 100 shuttle trials), and its clone failed 51 of them (7 when
//! cloned on drawn vehicles); at kv 6 it touches down at 0.60 m/s (91/9/0), its clone
//! (drawn vehicles) at 0.56 m/s (91/9/0).
//! At 10 Hz with the "real" model's one-decision delay the loop's poles stay at |z| = 0.77.

use serde::{Deserialize, Serialize};

use crate::tasks::landing::LandingConfig;

/// Gains of the PID landing controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExpertConfig {
    /// Horizontal proportional gain (1/s²). Default 4.
    pub kp_xy: f64,
    /// Horizontal derivative gain, on the relative velocity (1/s). Default 3.
    pub kd_xy: f64,
    /// Integral gain (1/s³). Default 0 (see the module docs).
    pub ki_xy: f64,
    /// Vertical velocity gain (1/s). Default 6.
    pub kv_z: f64,
    /// Descent speed when aligned (m/s). Default 0.5.
    pub descent_speed_m_s: f64,
    /// Descent speed over the last `flare_height_m` (m/s). Default 0.3.
    pub touchdown_speed_m_s: f64,
    /// Height above the deck where the flare starts (m). Default 0.3.
    pub flare_height_m: f64,
    /// Horizontal error within which the descent is at full speed (m). Default 0.05.
    pub align_radius_m: f64,
    /// Horizontal error beyond which the altitude is held (m). Default 0.2.
    pub gate_radius_m: f64,
}

impl Default for ExpertConfig {
    fn default() -> Self {
        Self {
            kp_xy: 4.0,
            kd_xy: 3.0,
            ki_xy: 0.0,
            kv_z: 6.0,
            descent_speed_m_s: 0.5,
            touchdown_speed_m_s: 0.3,
            flare_height_m: 0.3,
            align_radius_m: 0.05,
            gate_radius_m: 0.2,
        }
    }
}

/// The expert, bound to the observation scales of a landing config.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidExpert {
    /// Its gains.
    pub config: ExpertConfig,
    velocity_scale: f64,
    error_scale: f64,
    bounds: [f64; 3],
    integral: [f64; 2],
    dt: f64,
}

impl PidExpert {
    /// The expert for observations of a task with `task`'s scales.
    pub fn new(config: ExpertConfig, task: &LandingConfig) -> Self {
        Self {
            config,
            velocity_scale: task.velocity_scale_m_s,
            error_scale: task.error_scale_m,
            bounds: task.accel_bounds(),
            integral: [0.0; 2],
            dt: task.decision_dt_s,
        }
    }

    /// Clears the integral (a new episode).
    pub fn reset(&mut self) {
        self.integral = [0.0; 2];
    }

    /// The normalised action in `[-1, 1]³` for a normalised observation.
    pub fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        let c = &self.config;
        let v = [3, 4, 5].map(|i| f64::from(obs[i]) * self.velocity_scale);
        let e = [6, 7, 8].map(|i| f64::from(obs[i]) * self.error_scale);
        let mut a = [0.0; 3];
        for i in 0..2 {
            self.integral[i] += e[i] * self.dt;
            a[i] = c.kp_xy * e[i] - c.kd_xy * v[i] + c.ki_xy * self.integral[i];
        }
        let horizontal = e[0].hypot(e[1]);
        let gate = ((c.gate_radius_m - horizontal) / (c.gate_radius_m - c.align_radius_m)).clamp(0.0, 1.0);
        let height = -e[2];
        let speed = if height < c.flare_height_m { c.touchdown_speed_m_s } else { c.descent_speed_m_s };
        a[2] = c.kv_z * (-gate * speed - v[2]);
        for i in 0..3 {
            action[i] = (a[i] / self.bounds[i]).clamp(-1.0, 1.0) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, ResetOptions};
    use crate::tasks::landing::{Landing, LandingClass, ModelKind, MotionChoice};

    fn trials(motion: MotionChoice, model: ModelKind, n: u64) -> [usize; 3] {
        let cfg = LandingConfig { motion, model, ..LandingConfig::default() };
        let mut env = Landing::new(cfg.clone(), 0).unwrap();
        let mut expert = PidExpert::new(ExpertConfig::default(), &cfg);
        let mut counts = [0; 3];
        let (mut obs, mut action) = ([0.0f32; 9], [0.0f32; 3]);
        for seed in 0..n {
            env.reset(Some(seed), &ResetOptions::default(), &mut obs).unwrap();
            expert.reset();
            loop {
                expert.act(&obs, &mut action);
                if env.step(&action, &mut obs).done() {
                    break;
                }
            }
            let class = LandingClass::from_code(env.episode_info().metrics[0]);
            counts[class.code() as usize] += 1;
        }
        counts
    }

    #[test]
    fn the_expert_lands_at_the_centre_on_the_sim_model() {
        for motion in [MotionChoice::Shuttle, MotionChoice::Circle] {
            let [centre, platform, failure] = trials(motion, ModelKind::Sim, 50);
            assert!(centre > 45, "{motion:?}: centre {centre}, platform {platform}, failure {failure}");
        }
    }
}
