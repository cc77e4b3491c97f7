//! The path-following task's settings: the config section `[path_following]` and its
//! evaluation scenarios.

use serde::{Deserialize, Serialize};
use uav_dynamics::control::yaw_loop::YawLoopConfig;
use uav_dynamics::models::fixed_wing_lateral::FixedWingLateralConfig;

use super::paths::TrainingPaths;
use crate::error::{Result, RlError};

/// Which missions an episode flies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Scenario {
    /// The three training missions of Fig. 4.3 (the default).
    #[default]
    Training,
    /// The evaluation S-curve (like Fig. 4.7), one mission.
    Curve,
    /// The evaluation figure eight (like Fig. 4.8), one mission.
    Complex,
}

impl Scenario {
    /// Every scenario's name.
    pub const NAMES: [&'static str; 3] = ["training", "curve", "complex"];

    /// The scenario called `name`.
    pub fn by_name(name: &str) -> Result<Self> {
        match name {
            "training" => Ok(Scenario::Training),
            "curve" => Ok(Scenario::Curve),
            "complex" => Ok(Scenario::Complex),
            other => Err(RlError::InvalidConfig {
                key: "scenario".into(),
                value: format!("{other:?}"),
                accepted: Self::NAMES.join(", "),
            }),
        }
    }
}

/// Settings of the path-following task. Values the thesis gives are its own; the rest are
/// documented choices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathFollowingConfig {
    /// The aircraft (speed 25 m/s, step 0.01 s, deflections ±25°); its wind fields are
    /// overwritten per mission by the drawn crosswind.
    pub model: FixedWingLateralConfig,
    /// The PID yaw loop (its ±30° command limit is section 4.1.1's).
    pub yaw_loop: YawLoopConfig,
    /// Which missions an episode flies. Default training.
    pub scenario: Scenario,
    /// Sizes of the training paths.
    pub paths: TrainingPaths,
    /// Time between decisions (s). Default 0.1: the thesis's 10 Hz.
    pub decision_dt_s: f64,
    /// Largest distance between consecutive waypoints (m). Default 25: one second of
    /// flight, so that `D_n` is a short-range cue.
    pub waypoint_spacing_m: f64,
    /// Cross-track bound (m): beyond it the episode fails; also the normalisation of `ε`.
    /// Default 50 m, two and a half initial offsets.
    pub max_cross_track_m: f64,
    /// Initial cross-track offset, drawn uniformly in `±` this (m). Default 20.
    pub initial_offset_m: f64,
    /// Initial heading error, drawn uniformly in `±` this (deg). Default 30.
    pub initial_heading_error_deg: f64,
    /// Crosswind speed, drawn uniformly in `[0, max]` with a uniform direction (m/s).
    /// Default 3, about 12% of the airspeed.
    pub max_wind_m_s: f64,
    /// Rudder trim error, drawn uniformly in `±` this (deg): a steady sideslip the yaw loop's
    /// proportional sideslip channel leaves. Default 1.
    pub max_rudder_trim_deg: f64,
    /// `B_pf = 1` when `|ε|` is below this (m) ... Default 1.
    pub on_path_m: f64,
    /// ... and `|χ_d|` below this (deg). Default 3.
    pub on_course_deg: f64,
    /// An effective episode keeps its mean `|ε|` at or below this (m). Default 5: the
    /// steady offset a proportional law on this observation keeps in the strongest drawn
    /// crosswind (a 7° crab angle) is about 4.6 m.
    pub effective_mean_cross_track_m: f64,
    /// Reward subtracted when the cross-track bound is left. Default 20: more than the
    /// shaping can win back by recovering from the bound (about 14).
    pub failure_penalty: f64,
    /// A mission's time limit as a multiple of its length flown at airspeed. Default 2.
    pub time_limit_factor: f64,
    /// Number of yaw commands DQN chooses from, evenly spaced over `[-30°, 30°]`; 0 makes
    /// the action continuous. Default 0.
    pub dqn_actions: usize,
}

impl Default for PathFollowingConfig {
    fn default() -> Self {
        Self {
            model: FixedWingLateralConfig::default(),
            yaw_loop: YawLoopConfig::default(),
            scenario: Scenario::Training,
            paths: TrainingPaths::default(),
            decision_dt_s: 0.1,
            waypoint_spacing_m: 25.0,
            max_cross_track_m: 50.0,
            initial_offset_m: 20.0,
            initial_heading_error_deg: 30.0,
            max_wind_m_s: 3.0,
            max_rudder_trim_deg: 1.0,
            on_path_m: 1.0,
            on_course_deg: 3.0,
            effective_mean_cross_track_m: 5.0,
            failure_penalty: 20.0,
            time_limit_factor: 2.0,
            dqn_actions: 0,
        }
    }
}

impl PathFollowingConfig {
    /// Checks every value, naming the key at fault.
    pub fn validate(&self) -> Result<()> {
        self.model.validate()?;
        self.yaw_loop.validate()?;
        self.paths.validate()?;
        let bad = |key: &str, v: f64, accepted: &str| {
            Err(RlError::InvalidConfig { key: key.into(), value: v.to_string(), accepted: accepted.into() })
        };
        let substeps = self.decision_dt_s / self.model.dt_s;
        if !(self.decision_dt_s > 0.0 && (substeps - substeps.round()).abs() < 1e-9 && substeps.round() >= 1.0) {
            return bad("decision_dt_s", self.decision_dt_s, "a positive multiple of model.dt_s");
        }
        for (key, v) in [
            ("waypoint_spacing_m", self.waypoint_spacing_m),
            ("max_cross_track_m", self.max_cross_track_m),
            ("on_path_m", self.on_path_m),
            ("on_course_deg", self.on_course_deg),
            ("time_limit_factor", self.time_limit_factor),
            ("effective_mean_cross_track_m", self.effective_mean_cross_track_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, v, "a finite number > 0");
            }
        }
        for (key, v) in [
            ("initial_offset_m", self.initial_offset_m),
            ("initial_heading_error_deg", self.initial_heading_error_deg),
            ("max_wind_m_s", self.max_wind_m_s),
            ("max_rudder_trim_deg", self.max_rudder_trim_deg),
            ("failure_penalty", self.failure_penalty),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(key, v, "a finite number >= 0");
            }
        }
        if self.initial_offset_m >= self.max_cross_track_m {
            return bad("initial_offset_m", self.initial_offset_m, "less than max_cross_track_m");
        }
        if self.dqn_actions == 1 {
            return bad("dqn_actions", 1.0, "0 (continuous) or at least 2");
        }
        Ok(())
    }
}
