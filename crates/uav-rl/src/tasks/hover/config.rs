//! The hover task's settings: the vehicle, the controller under the agent, where waypoints
//! are drawn, when one counts as reached, and the reward's weights.

use serde::{Deserialize, Serialize};
use uav_dynamics::control::quadrotor_cascade::{PositionLoopConfig, QuadrotorCascadeConfig};
use uav_dynamics::models::quadrotor_params::QuadrotorParams;
use uav_dynamics::wind::gauss_markov::GaussMarkovConfig;

use crate::error::{Result, RlError};

/// The reward of one decision (see the module documentation of [`super`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HoverReward {
    /// Weight of the progress towards the waypoint, per `error_scale_m` of distance
    /// closed (1/decision). Default 30.
    pub progress: f64,
    /// Cost of each decision before the last waypoint, so that arriving sooner pays.
    /// Default 0.05.
    pub time: f64,
    /// Weight of the speed, per `velocity_scale_m_s`, once within `near_m` of the waypoint
    /// (1/decision): far away, speed is how the vehicle gets there. Default 0.5.
    pub speed_near: f64,
    /// Distance within which speed is penalised (m). Default 1.
    pub near_m: f64,
    /// Weight of the squared normalised action (1/decision). Default 0.01: at 0.05 one
    /// full command cost more than the progress it buys in its own decision, and the
    /// first policies learned to stay put.
    pub action: f64,
    /// Bonus for reaching a waypoint. Default 10.
    pub reach_bonus: f64,
    /// Penalty for hitting the ground or leaving the arena (the episode ends). Default 50.
    pub crash_penalty: f64,
}

impl Default for HoverReward {
    fn default() -> Self {
        Self {
            progress: 30.0,
            time: 0.05,
            speed_near: 0.5,
            near_m: 1.0,
            action: 0.01,
            reach_bonus: 10.0,
            crash_penalty: 50.0,
        }
    }
}

/// The hover/waypoint task's settings. Units in the names; defaults in each field's line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HoverConfig {
    /// The vehicle (section 2.1's model). Default: the project's quadrotor.
    pub quadrotor: QuadrotorParams,
    /// The flown vehicle's mass over `quadrotor.mass_kg`, the mass the controller is built
    /// for (a payload the controller does not know of). Default 1.
    pub mass_scale: f64,
    /// The inner loops that turn the agent's accelerations into rotor speeds.
    pub cascade: QuadrotorCascadeConfig,
    /// The outer loop of the PID baseline (`uav eval RUN --baseline pid`). Default: the
    /// cascade's loop with an integral on the vertical axis (ki 2 1/s³, limit 3.5 m/s²):
    /// without it the loop settles below each waypoint under a payload (0.5 m low with 30 %
    /// more mass) and never
    /// reaches a waypoint, and a baseline that a one-line change fixes is no baseline.
    pub position_loop: PositionLoopConfig,
    /// Gusts, if any (none by default; the `gusty` scenario turns them on).
    pub wind: Option<GaussMarkovConfig>,
    /// Integration step (s). Default 1/240, the landing task's.
    pub physics_dt_s: f64,
    /// Time between the agent's decisions (s), a multiple of `physics_dt_s`. Default 0.05.
    pub decision_dt_s: f64,
    /// Waypoints per episode; the episode ends, a success, at the last one. Default 3.
    pub waypoints: u32,
    /// Waypoints are drawn uniformly over the disc of this radius around the origin, where
    /// the vehicle starts (m). Default 4.
    pub waypoint_radius_m: f64,
    /// Lowest waypoint altitude (m). Default 1.5.
    pub min_altitude_m: f64,
    /// Highest waypoint altitude (m). Default 5.
    pub max_altitude_m: f64,
    /// The vehicle starts at rest at this altitude above the origin (m). Default 3.
    pub start_altitude_m: f64,
    /// A waypoint is reached within this distance (m). Default 0.3.
    pub reach_radius_m: f64,
    /// ... and below this speed (m/s), so that flying through it does not count. Default 0.5.
    pub reach_speed_m_s: f64,
    /// Largest horizontal acceleration command (m/s²). Default 3, the PID loop's limit.
    pub max_accel_xy_m_s2: f64,
    /// Largest vertical acceleration command (m/s²). Default 4.
    pub max_accel_z_m_s2: f64,
    /// Below this altitude the vehicle has hit the ground (m). Default 0.2.
    pub ground_m: f64,
    /// The arena: farther than this from the origin horizontally is out (m). Default 20.
    pub arena_radius_m: f64,
    /// ... and higher than this (m). Default 10.
    pub ceiling_m: f64,
    /// The episode is cut after this much time (s). Default 30.
    pub time_limit_s: f64,
    /// Scale of the waypoint error in the observation (m). Default 5.
    pub error_scale_m: f64,
    /// Scale of the velocity in the observation (m/s). Default 3.
    pub velocity_scale_m_s: f64,
    /// The reward's weights.
    pub reward: HoverReward,
}

impl Default for HoverConfig {
    fn default() -> Self {
        Self {
            quadrotor: QuadrotorParams::default(),
            mass_scale: 1.0,
            cascade: QuadrotorCascadeConfig::default(),
            position_loop: {
                let mut p = PositionLoopConfig::default();
                p.vertical.ki = 2.0;
                p.vertical.integral_limit = 3.5;
                p
            },
            wind: None,
            physics_dt_s: 1.0 / 240.0,
            decision_dt_s: 0.05,
            waypoints: 3,
            waypoint_radius_m: 4.0,
            min_altitude_m: 1.5,
            max_altitude_m: 5.0,
            start_altitude_m: 3.0,
            reach_radius_m: 0.3,
            reach_speed_m_s: 0.5,
            max_accel_xy_m_s2: 3.0,
            max_accel_z_m_s2: 4.0,
            ground_m: 0.2,
            arena_radius_m: 20.0,
            ceiling_m: 10.0,
            time_limit_s: 30.0,
            error_scale_m: 5.0,
            velocity_scale_m_s: 3.0,
            reward: HoverReward::default(),
        }
    }
}

/// Most waypoints an episode may have: each is a few seconds of flight, and the count sizes
/// nothing but this bound keeps a typo from making episodes that never end.
pub const MAX_WAYPOINTS: u32 = 1_000;

impl HoverConfig {
    /// The acceleration bounds `[x, y, z]` (m/s²) an action of 1 means.
    pub fn accel_bounds(&self) -> [f64; 3] {
        [self.max_accel_xy_m_s2, self.max_accel_xy_m_s2, self.max_accel_z_m_s2]
    }

    /// The vehicle that flies: the nominal one with its mass scaled by `mass_scale`.
    pub fn vehicle(&self) -> QuadrotorParams {
        QuadrotorParams { mass_kg: self.quadrotor.mass_kg * self.mass_scale, ..self.quadrotor }
    }

    /// Decisions per episode before the time limit.
    pub fn max_decisions(&self) -> u32 {
        (self.time_limit_s / self.decision_dt_s).ceil() as u32
    }

    /// Checks every value; the error names the key.
    pub fn validate(&self) -> Result<()> {
        let dynamics = |key: &str, e: uav_dynamics::DynamicsError| RlError::InvalidConfig {
            key: key.into(),
            value: "see message".into(),
            accepted: e.to_string(),
        };
        self.quadrotor.validate().map_err(|e| dynamics("quadrotor", e))?;
        self.cascade.validate().map_err(|e| dynamics("cascade", e))?;
        self.position_loop.validate().map_err(|e| dynamics("position_loop", e))?;
        if let Some(w) = &self.wind {
            w.validate().map_err(|e| dynamics("wind", e))?;
        }
        let bad = |key: &str, v: String, accepted: &str| {
            Err(RlError::InvalidConfig { key: key.into(), value: v, accepted: accepted.into() })
        };
        for (key, v) in [
            ("physics_dt_s", self.physics_dt_s),
            ("decision_dt_s", self.decision_dt_s),
            ("waypoint_radius_m", self.waypoint_radius_m),
            ("min_altitude_m", self.min_altitude_m),
            ("start_altitude_m", self.start_altitude_m),
            ("reach_radius_m", self.reach_radius_m),
            ("reach_speed_m_s", self.reach_speed_m_s),
            ("max_accel_xy_m_s2", self.max_accel_xy_m_s2),
            ("max_accel_z_m_s2", self.max_accel_z_m_s2),
            ("ground_m", self.ground_m),
            ("arena_radius_m", self.arena_radius_m),
            ("ceiling_m", self.ceiling_m),
            ("time_limit_s", self.time_limit_s),
            ("error_scale_m", self.error_scale_m),
            ("velocity_scale_m_s", self.velocity_scale_m_s),
            ("reward.near_m", self.reward.near_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, v.to_string(), "a finite number > 0");
            }
        }
        for (key, v) in [
            ("reward.progress", self.reward.progress),
            ("reward.time", self.reward.time),
            ("reward.speed_near", self.reward.speed_near),
            ("reward.action", self.reward.action),
            ("reward.reach_bonus", self.reward.reach_bonus),
            ("reward.crash_penalty", self.reward.crash_penalty),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(key, v.to_string(), "a finite number >= 0");
            }
        }
        let substeps = self.decision_dt_s / self.physics_dt_s;
        if (substeps - substeps.round()).abs() > 1e-6 || substeps.round() < 1.0 || substeps > 10_000.0 {
            return bad(
                "decision_dt_s",
                self.decision_dt_s.to_string(),
                "a multiple of physics_dt_s, 1 to 10,000 physics steps",
            );
        }
        if !(self.mass_scale.is_finite() && (0.5..=2.0).contains(&self.mass_scale)) {
            return bad("mass_scale", self.mass_scale.to_string(), "a number in [0.5, 2]");
        }
        self.vehicle().validate().map_err(|e| dynamics("mass_scale", e))?;
        if self.waypoints == 0 || self.waypoints > MAX_WAYPOINTS {
            return bad("waypoints", self.waypoints.to_string(), "1 to 1,000");
        }
        if !(self.max_altitude_m.is_finite() && self.max_altitude_m >= self.min_altitude_m) {
            return bad("max_altitude_m", self.max_altitude_m.to_string(), "a finite number >= min_altitude_m");
        }
        if self.ground_m >= self.min_altitude_m.min(self.start_altitude_m) {
            return bad("ground_m", self.ground_m.to_string(), "below min_altitude_m and start_altitude_m");
        }
        if self.ceiling_m <= self.max_altitude_m.max(self.start_altitude_m) {
            return bad("ceiling_m", self.ceiling_m.to_string(), "above max_altitude_m and start_altitude_m");
        }
        if self.arena_radius_m <= self.waypoint_radius_m {
            return bad("arena_radius_m", self.arena_radius_m.to_string(), "larger than waypoint_radius_m");
        }
        if self.max_decisions() > 1_000_000 {
            return bad("time_limit_s", self.time_limit_s.to_string(), "at most 1,000,000 decisions");
        }
        Ok(())
    }
}
