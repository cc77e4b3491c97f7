//! Settings of the fault-tolerant control tasks `ftc-lon` and `ftc-lat`: one config for both,
//! so that the two agents of one controller are trained and evaluated on the same aircraft,
//! references and faults.

use serde::{Deserialize, Serialize};
use uav_dynamics::control::ftc_pid::FtcPidConfig;
use uav_dynamics::models::fixed_wing_linear::{FixedWingLatConfig, FixedWingLonConfig};

use super::faults::FaultConfig;
use super::observation::ObservationConfig;
use super::reference::ReferenceConfig;
use super::reward::RewardConfig;
use super::robust::RobustConfig;
use crate::error::{Result, RlError};

/// Settings of both fault-tolerant control tasks. Values the thesis gives are its own; the
/// rest are documented choices.
///
/// The defaults are the tuned setting (preset `tuned`); [`FtcConfig::thesis`] is the
/// thesis-literal one (preset `thesis`), which differs in five choices the thesis leaves
/// open, each kept because it helped over three or more seeds (the README's ablation
/// tables): the agents act every 4th step of the model (`action_repeat`, 5 Hz instead of
/// 20 Hz), the observation divides the tracking errors by 5° and 5 m instead of 20° and
/// 20 m (`observation.angle_error_deg`, `observation.altitude_error_m`), the longitudinal
/// agent also sees the altitude reference's rate (`observation.climb_rate_reference`), the
/// bank error weighs 0.1 instead of 1 beside the heading error's 1 (`reward.mu[3]`), and
/// half of 1,000 training episodes are healthy instead of half of 200
/// (`faults.healthy_episodes`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FtcConfig {
    /// The longitudinal model (step 0.05 s, elevator ±25° at 60°/s, throttle ±1 at 0.5/s).
    pub lon: FixedWingLonConfig,
    /// The lateral model (step 0.05 s, aileron ±25°, rudder ±30°, both 60°/s).
    pub lat: FixedWingLatConfig,
    /// Steps per episode. Default 1,000, the thesis's (5.3.1): 50 s at the 0.05 s step.
    pub episode_steps: u32,
    /// Include the robust terms `η` (5.19–5.23) in the observation and the reward. Default
    /// true; false is the ablation.
    pub robust_terms: bool,
    /// The range of surface commands the actions `[-1, 1]` span, as a multiple of each
    /// surface's position limit. Default 1.25: the policy can ask for more than a surface
    /// gives, which is what the penalty of eq. 5.25 ("generated actions beyond this limit")
    /// needs in order to mean anything; with a range equal to the limit it could never act.
    pub command_range: f64,
    /// Steps of the model an agent's action is held for: the agent acts at
    /// `1 / (action_repeat · dt)`. Default 4 (every 0.2 s; the thesis-literal setting is 1,
    /// every 0.05 s step). The reward of an agent's step is the mean over the steps it spans,
    /// so its scale does not depend on the repeat. The thesis gives the model's step, not the
    /// agents' rate; at 20 Hz the discount 0.98 looks 2.5 s ahead, less than the aircraft
    /// takes to correct a heading error by banking (about 0.9°/s at 20° of bank).
    pub action_repeat: u32,
    /// Proportional gain of the throttle's speed loop (throttle per m/s). Default 0.3, the
    /// PID baseline's (`FtcPidConfig::speed`): the throttle is held by that speed loop for
    /// every controller (see `uav_dynamics::control::ftc_pid` for why it cannot be fixed).
    pub speed_kp: f64,
    /// Integral gain of the speed loop (throttle per m·s). Default 0.1, the baseline's.
    pub speed_ki: f64,
    /// The references.
    pub reference: ReferenceConfig,
    /// The faults and the two training phases.
    pub faults: FaultConfig,
    /// The robust terms' guard and weights.
    pub robust: RobustConfig,
    /// The reward.
    pub reward: RewardConfig,
    /// The observation's scales.
    pub observation: ObservationConfig,
    /// Recovery band of the altitude error (m): the recovery time is how long after the
    /// fault time the error last leaves this band. Default 2 (10 % of the largest reference).
    pub recovery_band_altitude_m: f64,
    /// Recovery band of the heading error (deg). Default 2.
    pub recovery_band_angle_deg: f64,
    /// Recovery band of the bank error (deg). Default 4: the healthy PID baseline flies the
    /// evaluation profile's coordinated turn about 2.2° steeper than `φ^d` (its heading loop
    /// adds bank to catch up), so a 2° band would count steady turning as unrecovered.
    pub recovery_band_bank_deg: f64,
    /// The "late" RMSE covers the errors from this long after the fault time to the end (s):
    /// the tracking after the transient. Default 20.
    pub late_after_s: f64,
}

impl Default for FtcConfig {
    fn default() -> Self {
        let pid = FtcPidConfig::default();
        Self {
            lon: FixedWingLonConfig::default(),
            lat: FixedWingLatConfig::default(),
            episode_steps: 1_000,
            robust_terms: true,
            command_range: 1.25,
            action_repeat: 4,
            speed_kp: pid.speed.kp,
            speed_ki: pid.speed.ki,
            reference: ReferenceConfig::default(),
            faults: FaultConfig::default(),
            robust: RobustConfig::default(),
            reward: RewardConfig::default(),
            observation: ObservationConfig::default(),
            recovery_band_altitude_m: 2.0,
            recovery_band_angle_deg: 2.0,
            recovery_band_bank_deg: 4.0,
            late_after_s: 20.0,
        }
    }
}

impl FtcConfig {
    /// The thesis-literal setting (preset `thesis`): the defaults with the agents acting at
    /// every step, the observation's error scales at 20° and 20 m, its bank, roll-rate,
    /// pitch and climb-rate scales at 45°, 30 deg/s, 20° and 20 m/s and without the altitude
    /// reference's rate (5.18 as printed), every error weight 1 and 100 healthy episodes
    /// (of the preset's 200).
    pub fn thesis() -> Self {
        let mut c = Self { action_repeat: 1, ..Self::default() };
        c.observation.angle_error_deg = 20.0;
        c.observation.altitude_error_m = 20.0;
        c.observation.angle_deg = 45.0;
        c.observation.roll_rate_deg_s = 30.0;
        c.observation.pitch_deg = 20.0;
        c.observation.climb_rate_m_s = 20.0;
        c.observation.climb_rate_reference = false;
        c.reward.mu[3] = 1.0;
        c.faults.healthy_episodes = 100;
        c
    }

    /// Checks every value, naming the key at fault (as `ftc.KEY`).
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, v: String, accepted: &str| {
            Err(RlError::InvalidConfig { key: format!("ftc.{key}"), value: v, accepted: accepted.into() })
        };
        self.lon.validate()?;
        self.lat.validate()?;
        if self.lon.dt_s != self.lat.dt_s {
            return bad("lat.dt_s", self.lat.dt_s.to_string(), "the same step as lon.dt_s (one clock for both agents)");
        }
        if self.episode_steps == 0 {
            return bad("episode_steps", "0".into(), "an integer >= 1");
        }
        if !(self.command_range >= 1.0 && self.command_range <= 10.0) {
            return bad("command_range", self.command_range.to_string(), "a number in [1, 10]");
        }
        if !(1..=100).contains(&self.action_repeat) {
            return bad("action_repeat", self.action_repeat.to_string(), "an integer in [1, 100]");
        }
        for (k, v) in [("speed_kp", self.speed_kp), ("speed_ki", self.speed_ki)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(k, v.to_string(), "a finite gain >= 0");
            }
        }
        for (k, v) in [
            ("recovery_band_altitude_m", self.recovery_band_altitude_m),
            ("recovery_band_angle_deg", self.recovery_band_angle_deg),
            ("recovery_band_bank_deg", self.recovery_band_bank_deg),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(k, v.to_string(), "a finite number > 0");
            }
        }
        if !(self.late_after_s.is_finite() && self.late_after_s >= 0.0) {
            return bad("late_after_s", self.late_after_s.to_string(), "a time >= 0 s");
        }
        self.reference.validate()?;
        self.faults.validate()?;
        self.robust.validate()?;
        self.reward.validate()?;
        self.observation.validate()
    }

    /// The step (s).
    pub fn dt_s(&self) -> f64 {
        self.lon.dt_s
    }

    /// An episode's duration (s).
    pub fn duration_s(&self) -> f64 {
        f64::from(self.episode_steps) * self.dt_s()
    }
}
