//! The landing task's settings and the choices an episode is built from.

use serde::{Deserialize, Serialize};
use uav_dynamics::control::quadrotor_cascade::QuadrotorCascadeConfig;
use uav_dynamics::models::platform::{PlatformConfig, PlatformMotion};
use uav_dynamics::models::quadrotor_params::QuadrotorParams;

use crate::error::{Result, RlError};
use crate::tasks::landing::randomize::RandomizeConfig;
use crate::tasks::landing::real::RealModelConfig;
use crate::tasks::landing::reward::RewardConfig;

/// Which platform motions episodes use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum MotionChoice {
    /// Case 1: back and forth along a line.
    Shuttle,
    /// Case 2: around a circle.
    Circle,
    /// Each episode draws one of the two with equal odds (the default, so one policy
    /// learns both cases).
    #[default]
    Both,
}

impl MotionChoice {
    /// The names the command line accepts.
    pub const NAMES: [&'static str; 3] = ["shuttle", "circle", "both"];

    /// The choice called `name`.
    pub fn by_name(name: &str) -> Result<Self> {
        match name {
            "shuttle" => Ok(Self::Shuttle),
            "circle" => Ok(Self::Circle),
            "both" => Ok(Self::Both),
            other => Err(RlError::InvalidConfig {
                key: "platform motion".into(),
                value: format!("{other:?}"),
                accepted: Self::NAMES.join(", "),
            }),
        }
    }
}

/// Which vehicle the episode flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// The nominal model the controller is designed for (the default).
    #[default]
    Sim,
    /// The mismatched stand-in for the flight tests ([`RealModelConfig`]).
    Real,
}

impl ModelKind {
    /// The names the command line accepts.
    pub const NAMES: [&'static str; 2] = ["sim", "real"];

    /// The kind called `name`.
    pub fn by_name(name: &str) -> Result<Self> {
        match name {
            "sim" => Ok(Self::Sim),
            "real" => Ok(Self::Real),
            other => Err(RlError::InvalidConfig {
                key: "model".into(),
                value: format!("{other:?}"),
                accepted: Self::NAMES.join(", "),
            }),
        }
    }
}

/// Settings of the landing task. The thesis's values: the start (2 m, 1.5 m), the deck
/// height (0.2 m), the penalty and bonus; the rest are documented choices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LandingConfig {
    /// The nominal vehicle (the 1 kg indoor quadrotor standing in for the QDrone).
    pub quadrotor: QuadrotorParams,
    /// The cascaded controller's inner loops.
    pub cascade: QuadrotorCascadeConfig,
    /// The platform; its `motion` is set per episode from `motion`.
    pub platform: PlatformConfig,
    /// Which motions episodes use. Default both.
    pub motion: MotionChoice,
    /// Which vehicle flies. Default sim.
    pub model: ModelKind,
    /// How the "real" vehicle differs (used when `model = "real"`).
    pub real: RealModelConfig,
    /// Vehicles drawn per episode on the nominal model (domain randomisation, off by
    /// default; the landing preset trains with it).
    pub randomize: RandomizeConfig,
    /// The reward's weights and guards.
    pub reward: RewardConfig,
    /// Physics step (s). Default 1/240 (the quadrotor model's own).
    pub physics_dt_s: f64,
    /// Time between decisions (s). Default 0.1: the 10 Hz of the thesis's path-following
    /// agent (section 4.1), several motion-capture frames per decision. At 20 Hz the
    /// thesis's discount (0.98) would shrink the landing bonus of a 5 s approach to an
    /// eighth.
    pub decision_dt_s: f64,
    /// Largest horizontal start distance from the deck centre (m). Default 2, the thesis's.
    pub start_radius_m: f64,
    /// Start altitude above the ground (m). Default 1.5, the thesis's.
    pub start_altitude_m: f64,
    /// Bound of the horizontal accelerations (m/s²). Default 3 (a 17° tilt).
    pub max_accel_xy_m_s2: f64,
    /// Bound of the vertical acceleration (m/s²). Default 2.
    pub max_accel_z_m_s2: f64,
    /// A touchdown over the deck closer than this to its centre is a centre landing (m).
    /// Default 0.1: a third of the deck's half-width, within which a 450 mm vehicle's
    /// landing gear stays well inside the 0.6 m deck.
    pub centre_threshold_m: f64,
    /// A touchdown sinking faster than this relative to the deck is a crash (m/s).
    /// Default 1.0.
    pub crash_speed_m_s: f64,
    /// Episode time limit (s). Default 30 (300 decisions): three times the slowest expert
    /// landing.
    pub time_limit_s: f64,
    /// Horizontal radius of the capture volume around `platform.center_m` (m). Default 4.
    pub arena_radius_m: f64,
    /// Ceiling of the capture volume (m). Default 3.
    pub ceiling_m: f64,
    /// Position normalisation (m). Default 4 (the capture volume's radius).
    pub position_scale_m: f64,
    /// Velocity normalisation (m/s). Default 2.
    pub velocity_scale_m_s: f64,
    /// Error normalisation (m). Default 3 (the start radius plus the deck's motion during
    /// the approach).
    pub error_scale_m: f64,
}

impl Default for LandingConfig {
    fn default() -> Self {
        Self {
            quadrotor: QuadrotorParams::default(),
            cascade: QuadrotorCascadeConfig::default(),
            platform: PlatformConfig::default(),
            motion: MotionChoice::Both,
            model: ModelKind::Sim,
            real: RealModelConfig::default(),
            randomize: RandomizeConfig::default(),
            reward: RewardConfig::default(),
            physics_dt_s: 1.0 / 240.0,
            decision_dt_s: 0.1,
            start_radius_m: 2.0,
            start_altitude_m: 1.5,
            max_accel_xy_m_s2: 3.0,
            max_accel_z_m_s2: 2.0,
            centre_threshold_m: 0.1,
            crash_speed_m_s: 1.0,
            time_limit_s: 30.0,
            arena_radius_m: 4.0,
            ceiling_m: 3.0,
            position_scale_m: 4.0,
            velocity_scale_m_s: 2.0,
            error_scale_m: 3.0,
        }
    }
}

impl LandingConfig {
    /// Checks every value, naming the key.
    pub fn validate(&self) -> Result<()> {
        let dynamics = |key: &str, e: uav_dynamics::DynamicsError| RlError::InvalidConfig {
            key: key.into(),
            value: "see message".into(),
            accepted: e.to_string(),
        };
        self.quadrotor.validate().map_err(|e| dynamics("quadrotor", e))?;
        self.cascade.validate().map_err(|e| dynamics("cascade", e))?;
        for motion in [PlatformMotion::Shuttle, PlatformMotion::Circle] {
            PlatformConfig { motion, ..self.platform }.validate().map_err(|e| dynamics("platform", e))?;
        }
        self.real.validate()?;
        self.real.vehicle(&self.quadrotor).validate().map_err(|e| dynamics("real", e))?;
        self.reward.validate()?;
        self.randomize.validate(self.max_accel_z_m_s2, self.quadrotor.gravity_m_s2)?;
        if self.randomize.enabled {
            // Every parameter a draw sets scales monotonically, so the weakest and the
            // lightest corner bound every drawn vehicle.
            let r = &self.randomize;
            for (m, t, l, d) in [
                (r.mass_factor[1], r.thrust_factor[0], r.motor_lag_factor[1], r.drag_factor[1]),
                (r.mass_factor[0], r.thrust_factor[1], r.motor_lag_factor[0], r.drag_factor[0]),
            ] {
                let corner = RealModelConfig {
                    mass_factor: m,
                    thrust_factor: t,
                    motor_lag_factor: l,
                    drag_factor: d,
                    ..self.real
                };
                corner.vehicle(&self.quadrotor).validate().map_err(|e| dynamics("randomize", e))?;
            }
        }
        let bad = |key: &str, v: f64, accepted: &str| {
            Err(RlError::InvalidConfig { key: key.into(), value: v.to_string(), accepted: accepted.into() })
        };
        for (key, v) in [
            ("physics_dt_s", self.physics_dt_s),
            ("start_altitude_m", self.start_altitude_m),
            ("max_accel_xy_m_s2", self.max_accel_xy_m_s2),
            ("max_accel_z_m_s2", self.max_accel_z_m_s2),
            ("centre_threshold_m", self.centre_threshold_m),
            ("crash_speed_m_s", self.crash_speed_m_s),
            ("time_limit_s", self.time_limit_s),
            ("arena_radius_m", self.arena_radius_m),
            ("ceiling_m", self.ceiling_m),
            ("position_scale_m", self.position_scale_m),
            ("velocity_scale_m_s", self.velocity_scale_m_s),
            ("error_scale_m", self.error_scale_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, v, "a finite number > 0");
            }
        }
        if !(self.start_radius_m.is_finite() && self.start_radius_m >= 0.0) {
            return bad("start_radius_m", self.start_radius_m, "a finite number >= 0");
        }
        let substeps = self.decision_dt_s / self.physics_dt_s;
        if !(self.decision_dt_s > 0.0 && (substeps - substeps.round()).abs() < 1e-6 && substeps.round() >= 1.0) {
            return bad("decision_dt_s", self.decision_dt_s, "a positive multiple of physics_dt_s");
        }
        if self.start_altitude_m <= self.platform.height_m || self.start_altitude_m >= self.ceiling_m {
            return bad("start_altitude_m", self.start_altitude_m, "above platform.height_m and below ceiling_m");
        }
        if self.centre_threshold_m > self.platform.half_extents_m[0].min(self.platform.half_extents_m[1]) {
            return bad("centre_threshold_m", self.centre_threshold_m, "at most the deck's smaller half-extent");
        }
        Ok(())
    }

    /// The physical range of the three actions (m/s²), per axis.
    pub fn accel_bounds(&self) -> [f64; 3] {
        [self.max_accel_xy_m_s2, self.max_accel_xy_m_s2, self.max_accel_z_m_s2]
    }
}
