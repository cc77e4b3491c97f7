//! Auto-landing of a quadrotor on a moving ground platform (section 4.3).
//!
//! The full 6-DOF quadrotor of section 2.1 ([`Quadrotor`]) flies under the cascaded
//! controller ([`QuadrotorCascade`]), which turns the agent's bounded earth-frame
//! accelerations (4.57) into rotor speeds at 240 Hz; the agent decides at
//! `1 / decision_dt_s` Hz. The platform ([`MovingPlatform`]) shuttles along a line or drives
//! around a circle with its deck 0.2 m above the ground. An episode starts with the UAV at
//! rest 1.5 m above the ground, uniformly within 2 m horizontally of the deck centre (the
//! thesis's start), the platform at a random point of its track.
//!
//! Frames: the simulation is NED; what the agent sees and commands is in the telemetry's
//! world frame, x east, y north, z up.
//!
//! - **Observation** (4.56), 9 values in `[-1, 1]`: the UAV's position
//!   `[x / position_scale_m, y / position_scale_m, altitude / (ceiling_m / 2) − 1]`, its
//!   velocity relative to the deck over `velocity_scale_m_s`, and the error from the UAV to
//!   the deck centre over `error_scale_m`, each clipped.
//! - **Action** (4.57): `[a_x, a_y, a_z]` in `[-1, 1]`, times `max_accel_xy_m_s2` and
//!   `max_accel_z_m_s2` (gravity excluded: zero is hover).
//! - **Reward** (4.58–4.63): see [`reward`].
//! - **End**: `terminated` when the UAV reaches the deck's height or goes below it
//!   (the thesis's end of a trial) or leaves the capture volume; `truncated` at
//!   `time_limit_s`.
//!
//! Each episode is classified (Fig. 4.27) as a **centre landing** (touchdown over the deck
//! with a horizontal error below `centre_threshold_m`), a **platform landing** (over the
//! deck, farther than that) or a **failure** (beside the deck, too fast, out of the volume
//! or out of time), see [`classify`].
//!
//! Departures from the thesis, and why:
//!
//! - The velocity of (4.56) is the UAV's velocity *relative to the deck*, not over the
//!   ground. The state carries no platform velocity, so a memoryless policy given the
//!   ground velocity could not tell which way a shuttling deck moves and could not match
//!   its speed; relative to the deck the nine numbers determine the landing problem, and the
//!   PID expert (a function of the same nine numbers) can be cloned exactly.
//! - A touchdown faster than `crash_speed_m_s` is a failure: Fig. 4.27 classifies by
//!   position only, but a vehicle hitting the deck at several m/s does not "land safely".
//! - The capture volume (`arena_radius_m`, `ceiling_m`) and the time limit are ours: the
//!   thesis's flights stayed inside an OptiTrack volume, and a training episode needs an end.
//! - The heading is held at north; the thesis's action has no yaw.

pub mod expert;
pub mod real;
pub mod reward;

use std::collections::VecDeque;
use std::f64::consts::TAU;

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use uav_dynamics::control::quadrotor_cascade::{QuadrotorCascade, QuadrotorCascadeConfig};
use uav_dynamics::models::platform::{MovingPlatform, PlatformConfig, PlatformMotion};
use uav_dynamics::models::quadrotor::{Contact, Quadrotor, QuadrotorInputs, QuadrotorState};
use uav_dynamics::models::quadrotor_params::QuadrotorParams;
use uav_dynamics::wind::gauss_markov::GaussMarkovWind;

pub use expert::{ExpertConfig, PidExpert};
pub use real::RealModelConfig;
pub use reward::{RewardConfig, RewardTerms, StepEvent};

use crate::env::{Env, EpisodeInfo, ResetOptions, Space, StepOutcome};
use crate::error::{Result, RlError};
use crate::telemetry::{Body, BodyKind, Frame, Geometry, Shape, ned_to_enu};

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

/// The class of a landing trial (Fig. 4.27).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LandingClass {
    /// On the deck, within the centre threshold.
    Centre,
    /// On the deck, beyond the centre threshold.
    Platform,
    /// Anything else.
    Failure,
}

impl LandingClass {
    /// The code `episode_info` reports in its `landing_class` metric.
    pub fn code(self) -> f64 {
        match self {
            Self::Centre => 0.0,
            Self::Platform => 1.0,
            Self::Failure => 2.0,
        }
    }

    /// The class of a `landing_class` metric value.
    pub fn from_code(code: f64) -> Self {
        if code == 0.0 {
            Self::Centre
        } else if code == 1.0 {
            Self::Platform
        } else {
            Self::Failure
        }
    }
}

/// Classifies a touchdown: over the deck or not, its horizontal distance from the deck
/// centre (m) and its sink rate relative to the deck (m/s, positive down).
pub fn classify(c: &LandingConfig, over_deck: bool, horizontal_m: f64, sink_m_s: f64) -> LandingClass {
    if !over_deck || sink_m_s > c.crash_speed_m_s {
        LandingClass::Failure
    } else if horizontal_m < c.centre_threshold_m {
        LandingClass::Centre
    } else {
        LandingClass::Platform
    }
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Outcome {
    class: LandingClass,
    horizontal_m: f64,
    sink_m_s: f64,
    time_s: f64,
}

/// Names of [`Landing::info`]'s scalars (positions and accelerations in the x-east,
/// y-north, z-up frame).
pub const INFO_NAMES: [&str; 20] = [
    "r_distance",
    "r_smooth",
    "r_closing",
    "r_penalty",
    "r_bonus",
    "reward",
    "distance_m",
    "horizontal_error_m",
    "height_above_deck_m",
    "accel_cmd_x",
    "accel_cmd_y",
    "accel_cmd_z",
    "accel_applied_x",
    "accel_applied_y",
    "accel_applied_z",
    "uav_x",
    "uav_y",
    "uav_z",
    "platform_x",
    "platform_y",
];

fn blank_info() -> [(&'static str, f64); 20] {
    INFO_NAMES.map(|n| (n, 0.0))
}

/// Length of [`Landing::state`]: time, platform phase, motion, then the 16 quadrotor states.
pub const STATE_LEN: usize = 19;

/// What the agent measures at a decision (NED, m and m/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Measured {
    position: Vector3<f64>,
    /// UAV velocity relative to the deck.
    velocity: Vector3<f64>,
    /// Deck centre minus UAV.
    error: Vector3<f64>,
}

/// The landing environment.
#[derive(Debug, Clone)]
pub struct Landing {
    config: LandingConfig,
    rng: ChaCha8Rng,
    vehicle: Quadrotor,
    cascade: QuadrotorCascade,
    platform: MovingPlatform,
    wind: Option<GaussMarkovWind>,
    noise_rng: ChaCha8Rng,
    substeps: usize,
    state: QuadrotorState,
    t: f64,
    phase_s: f64,
    delay: VecDeque<[f64; 3]>,
    measured: Measured,
    prev_dis: f64,
    prev_v: [f64; 3],
    outcome: Option<Outcome>,
    info: [(&'static str, f64); 20],
    // What replays the episode for a checkpoint (see the Serialize impl).
    started: bool,
    start_rng: ChaCha8Rng,
    start_state: Option<Vec<f64>>,
    actions: Vec<[f32; 3]>,
}

impl Landing {
    /// A task with `config`, its generator seeded with `seed`.
    pub fn new(config: LandingConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let map = |e: uav_dynamics::DynamicsError| RlError::InvalidConfig {
            key: "landing".into(),
            value: "see message".into(),
            accepted: e.to_string(),
        };
        let params = match config.model {
            ModelKind::Sim => config.quadrotor,
            ModelKind::Real => config.real.vehicle(&config.quadrotor),
        };
        let vehicle = Quadrotor::new(params).map_err(map)?;
        let cascade = QuadrotorCascade::new(config.cascade, &config.quadrotor).map_err(map)?;
        let platform = MovingPlatform::new(config.platform).map_err(map)?;
        let wind = match config.model {
            ModelKind::Sim => None,
            ModelKind::Real => Some(GaussMarkovWind::new(&config.real.wind, config.physics_dt_s, 0).map_err(map)?),
        };
        let rng = ChaCha8Rng::seed_from_u64(seed);
        Ok(Self {
            substeps: (config.decision_dt_s / config.physics_dt_s).round() as usize,
            vehicle,
            cascade,
            platform,
            wind,
            noise_rng: ChaCha8Rng::seed_from_u64(0),
            state: QuadrotorState::default(),
            t: 0.0,
            phase_s: 0.0,
            delay: VecDeque::new(),
            measured: Measured::default(),
            prev_dis: 0.0,
            prev_v: [0.0; 3],
            outcome: None,
            info: blank_info(),
            started: false,
            start_rng: rng.clone(),
            start_state: None,
            actions: Vec::new(),
            rng,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LandingConfig {
        &self.config
    }

    /// The quadrotor's true state.
    pub fn quadrotor(&self) -> &QuadrotorState {
        &self.state
    }

    /// The platform of the current episode.
    pub fn platform(&self) -> &MovingPlatform {
        &self.platform
    }

    /// Simulated time since the reset (s).
    pub fn time_s(&self) -> f64 {
        self.t
    }

    /// The platform's clock: its motion is evaluated at `phase + t`.
    fn platform_time(&self) -> f64 {
        self.phase_s + self.t
    }

    fn measure(&mut self) {
        let tp = self.platform_time();
        let mut p = self.state.position;
        let mut v = self.state.velocity_earth();
        if self.config.model == ModelKind::Real {
            let (sp, sv) = (self.config.real.position_noise_m, self.config.real.velocity_noise_m_s);
            for i in 0..3 {
                let n: f64 = StandardNormal.sample(&mut self.noise_rng);
                p[i] += sp * n;
            }
            for i in 0..3 {
                let n: f64 = StandardNormal.sample(&mut self.noise_rng);
                v[i] += sv * n;
            }
        }
        self.measured =
            Measured { position: p, velocity: v - self.platform.velocity(tp), error: self.platform.position(tp) - p };
    }

    fn write_obs(&self, obs: &mut [f32]) {
        let c = &self.config;
        let m = &self.measured;
        let p = ned_to_enu(m.position.into());
        let v = ned_to_enu(m.velocity.into());
        let e = ned_to_enu(m.error.into());
        let half_ceiling = 0.5 * c.ceiling_m;
        let vals = [
            p[0] / c.position_scale_m,
            p[1] / c.position_scale_m,
            p[2] / half_ceiling - 1.0,
            v[0] / c.velocity_scale_m_s,
            v[1] / c.velocity_scale_m_s,
            v[2] / c.velocity_scale_m_s,
            e[0] / c.error_scale_m,
            e[1] / c.error_scale_m,
            e[2] / c.error_scale_m,
        ];
        for (o, v) in obs.iter_mut().zip(vals) {
            *o = (v.clamp(-1.0, 1.0)) as f32;
        }
    }

    /// The physical acceleration (x east, y north, z up; m/s²) of a normalised action.
    pub fn accel_of(&self, action: &[f32]) -> [f64; 3] {
        let b = self.config.accel_bounds();
        [0, 1, 2].map(|i| f64::from(action.get(i).copied().unwrap_or(0.0)).clamp(-1.0, 1.0) * b[i])
    }

    fn start(&mut self, exact: Option<&[f64]>) {
        let c = self.config.clone();
        let motion = match c.motion {
            MotionChoice::Shuttle => PlatformMotion::Shuttle,
            MotionChoice::Circle => PlatformMotion::Circle,
            MotionChoice::Both => {
                if self.rng.random::<bool>() {
                    PlatformMotion::Circle
                } else {
                    PlatformMotion::Shuttle
                }
            }
        };
        let u_phase: f64 = self.rng.random_range(0.0..1.0);
        let r = c.start_radius_m * self.rng.random_range(0.0f64..=1.0).sqrt();
        let bearing = self.rng.random_range(0.0..TAU);
        let wind_seed: u64 = self.rng.random();
        let noise_seed: u64 = self.rng.random();
        let motion = match exact {
            Some(x) if x[2] >= 0.5 => PlatformMotion::Circle,
            Some(_) => PlatformMotion::Shuttle,
            None => motion,
        };
        self.platform = MovingPlatform::new(PlatformConfig { motion, ..c.platform }).expect("validated");
        let period = self.platform.period_s();
        self.phase_s = if period.is_finite() { u_phase * period } else { 0.0 };
        self.t = 0.0;
        let deck = self.platform.position(self.phase_s);
        self.state = QuadrotorState::at_rest(
            Vector3::new(deck.x + r * bearing.cos(), deck.y + r * bearing.sin(), -c.start_altitude_m),
            0.0,
            self.cascade_hover_rpm(),
        );
        if let Some(x) = exact {
            self.t = x[0];
            self.phase_s = x[1];
            let mut v = nalgebra::SVector::<f64, 16>::zeros();
            v.as_mut_slice().copy_from_slice(&x[3..STATE_LEN]);
            self.state = QuadrotorState::from_vector(&v);
        }
        if let Some(w) = self.wind.as_mut() {
            w.reset(wind_seed);
        }
        self.noise_rng = ChaCha8Rng::seed_from_u64(noise_seed);
        self.cascade.reset();
        self.delay = std::iter::repeat_n([0.0; 3], c.real.control_delay_steps).collect();
        if c.model == ModelKind::Sim {
            self.delay.clear();
        }
        self.outcome = None;
        self.measure();
        self.prev_dis = self.measured.error.norm();
        self.prev_v = self.measured.velocity.into();
        self.info = blank_info();
        self.update_info(&RewardTerms::default(), 0.0, [0.0; 3], [0.0; 3]);
    }

    fn cascade_hover_rpm(&self) -> f64 {
        self.config.quadrotor.hover_rotor_speed_rpm()
    }

    fn update_info(&mut self, r: &RewardTerms, total: f64, cmd: [f64; 3], applied: [f64; 3]) {
        let tp = self.platform_time();
        let deck = self.platform.position(tp);
        let e = deck - self.state.position;
        let uav = ned_to_enu(self.state.position.into());
        let deck_enu = ned_to_enu(deck.into());
        let values = [
            r.distance,
            r.smooth,
            r.closing,
            r.penalty,
            r.bonus,
            total,
            e.norm(),
            e.xy().norm(),
            self.state.altitude_m() - self.platform.height_m(),
            cmd[0],
            cmd[1],
            cmd[2],
            applied[0],
            applied[1],
            applied[2],
            uav[0],
            uav[1],
            uav[2],
            deck_enu[0],
            deck_enu[1],
        ];
        for (slot, v) in self.info.iter_mut().zip(values) {
            slot.1 = v;
        }
    }

    /// Flies one decision with the physical command `cmd` (x east, y north, z up); returns
    /// the touchdown, if one happened.
    fn fly(&mut self, applied: [f64; 3]) -> Option<Outcome> {
        let accel_ned = Vector3::new(applied[1], applied[0], -applied[2]);
        let dt = self.config.physics_dt_s;
        let deck_h = self.platform.height_m();
        for _ in 0..self.substeps {
            let wind = self.wind.as_mut().map(|w| w.step()).unwrap_or_else(Vector3::zeros);
            let out = self.cascade.update(&self.state, &accel_ned, 0.0, dt);
            let t_next = self.platform_time() + dt;
            let surface = self.platform.surface_below(t_next, &self.state.position);
            let inputs = QuadrotorInputs { rotor_speed_cmd: out.rotor_speed_cmd, wind_earth: wind };
            let contact = self.vehicle.step(&mut self.state, &inputs, &surface, dt);
            self.t += dt;
            if self.state.altitude_m() <= deck_h + 1e-9 {
                let tp = self.platform_time();
                let over = self.platform.contains_xy(tp, &self.state.position);
                let sink = match contact {
                    Contact::Touchdown { relative_velocity } => relative_velocity.z,
                    _ => self.state.velocity_earth().z - self.platform.velocity(tp).z,
                };
                let horizontal = (self.platform.position(tp) - self.state.position).xy().norm();
                return Some(Outcome {
                    class: classify(&self.config, over, horizontal, sink),
                    horizontal_m: horizontal,
                    sink_m_s: sink,
                    time_s: self.t,
                });
            }
        }
        None
    }

    fn out_of_bounds(&self) -> bool {
        let c = &self.config;
        let centre = Vector3::new(c.platform.center_m[0], c.platform.center_m[1], 0.0);
        (self.state.position - centre).xy().norm() > c.arena_radius_m || self.state.altitude_m() > c.ceiling_m
    }

    fn replay_from(config: LandingConfig, snap: Snapshot) -> Result<Self> {
        let mut env = Landing::new(config, 0)?;
        env.rng = snap.start_rng;
        if snap.started {
            let mut obs = [0.0f32; 9];
            env.reset(None, &ResetOptions { state: snap.start_state }, &mut obs)?;
            for a in &snap.actions {
                env.step(a, &mut obs);
            }
        }
        Ok(env)
    }
}

impl Env for Landing {
    fn observation_space(&self) -> Space {
        Space::uniform_box(9, -1.0, 1.0)
    }

    fn action_space(&self) -> Space {
        Space::uniform_box(3, -1.0, 1.0)
    }

    /// `options.state`, when given, has [`Landing::state`]'s layout: time (s), platform
    /// phase (s), motion (0 shuttle, 1 circle) and the 16 quadrotor states (NED).
    fn reset(&mut self, seed: Option<u64>, options: &ResetOptions, obs: &mut [f32]) -> Result<()> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        if let Some(st) = &options.state
            && (st.len() != STATE_LEN || !st.iter().all(|v| v.is_finite()))
        {
            return Err(RlError::InvalidState(format!(
                "Landing takes [time_s, platform_phase_s, motion (0 shuttle, 1 circle), 16 quadrotor states] ({STATE_LEN} finite values), got {} values",
                st.len()
            )));
        }
        self.started = true;
        self.start_rng = self.rng.clone();
        self.start_state = options.state.clone();
        self.actions.clear();
        self.start(options.state.as_deref());
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome {
        let a = [0, 1, 2].map(|i| action.get(i).copied().unwrap_or(0.0));
        self.actions.push(a);
        let cmd = self.accel_of(&a);
        // The queue holds the delayed commands (empty: no delay, the sim model).
        let applied = if self.delay.is_empty() {
            cmd
        } else {
            self.delay.push_back(cmd);
            self.delay.pop_front().unwrap_or([0.0; 3])
        };
        let touchdown = self.fly(applied);
        self.measure();
        let m = self.measured;
        let dis = m.error.norm();
        let v: [f64; 3] = ned_to_enu(m.velocity.into());
        let e: [f64; 3] = ned_to_enu(m.error.into());
        let (mut terminated, mut truncated) = (false, false);
        let event = if let Some(o) = touchdown {
            terminated = true;
            self.outcome = Some(o);
            StepEvent::Touchdown { centre: o.class == LandingClass::Centre, failed: o.class == LandingClass::Failure }
        } else if self.out_of_bounds() {
            terminated = true;
            StepEvent::OutOfBounds
        } else {
            StepEvent::Flying
        };
        let horizontal = touchdown.map(|o| o.horizontal_m).unwrap_or_else(|| m.error.xy().norm());
        let motion = reward::StepMotion { dis, dis_prev: self.prev_dis, v, v_prev: self.prev_v, e, horizontal };
        let terms = reward::reward(&self.config.reward, &motion, event);
        let total = terms.total();
        self.prev_dis = dis;
        self.prev_v = v;
        if !terminated && self.t >= self.config.time_limit_s - 1e-9 {
            truncated = true;
        }
        if (terminated || truncated) && self.outcome.is_none() {
            let tp = self.platform_time();
            self.outcome = Some(Outcome {
                class: LandingClass::Failure,
                horizontal_m: (self.platform.position(tp) - self.state.position).xy().norm(),
                sink_m_s: self.state.velocity_earth().z,
                time_s: self.t,
            });
        }
        self.update_info(&terms, total, cmd, applied);
        self.write_obs(obs);
        StepOutcome { reward: total, terminated, truncated }
    }

    fn state(&self) -> Vec<f64> {
        let motion = match self.platform.config().motion {
            PlatformMotion::Shuttle => 0.0,
            PlatformMotion::Circle => 1.0,
        };
        let mut s = vec![self.t, self.phase_s, motion];
        s.extend_from_slice(self.state.to_vector().as_slice());
        s
    }

    fn info(&self) -> &[(&'static str, f64)] {
        &self.info
    }

    fn episode_metric_names(&self) -> Vec<&'static str> {
        vec![
            "landing_class",
            "centre_landing",
            "platform_landing",
            "touchdown_horizontal_error_m",
            "touchdown_sink_speed_m_s",
            "landing_time_s",
        ]
    }

    fn episode_info(&self) -> EpisodeInfo {
        let o = self.outcome.unwrap_or(Outcome {
            class: LandingClass::Failure,
            horizontal_m: f64::NAN,
            sink_m_s: f64::NAN,
            time_s: self.t,
        });
        EpisodeInfo {
            success: Some(o.class != LandingClass::Failure),
            metrics: vec![
                o.class.code(),
                f64::from(u8::from(o.class == LandingClass::Centre)),
                f64::from(u8::from(o.class == LandingClass::Platform)),
                o.horizontal_m,
                o.sink_m_s,
                o.time_s,
            ],
        }
    }

    fn geometry(&self) -> Geometry {
        let mut g = Geometry::default();
        let p = &self.platform;
        let h = p.height_m();
        let (points, closed) = match p.config().motion {
            PlatformMotion::Circle => {
                let n = 96;
                let period = p.period_s();
                let pts = (0..n)
                    .map(|k| {
                        let t = if period.is_finite() { period * k as f64 / n as f64 } else { 0.0 };
                        ned_to_enu(p.position(t).into())
                    })
                    .collect();
                (pts, true)
            }
            PlatformMotion::Shuttle => {
                let c = p.config();
                let (s, co) = c.heading_rad.sin_cos();
                let end = |k: f64| {
                    ned_to_enu([c.center_m[0] + k * c.half_length_m * co, c.center_m[1] + k * c.half_length_m * s, -h])
                };
                (vec![end(-1.0), end(1.0)], false)
            }
        };
        g.push("platform_track", Shape::Path { points, closed }, BodyKind::Platform.color());
        let c = &self.config;
        g.push(
            "capture_volume",
            Shape::Cylinder {
                center: [c.platform.center_m[1], c.platform.center_m[0], 0.5 * c.ceiling_m],
                radius: c.arena_radius_m,
                half_height: 0.5 * c.ceiling_m,
            },
            [128, 128, 128, 64],
        );
        g
    }

    fn telemetry(&self, frame: &mut Frame) {
        let s = &self.state;
        let tp = self.platform_time();
        let p = &self.platform;
        let arm = self.config.quadrotor.arm_length_m;
        frame.sim_time = Some(self.t);
        frame.bodies.push(
            Body::new("uav", BodyKind::Uav, ned_to_enu(s.position.into()), arm)
                .with_half_size([arm, arm, 0.05])
                .with_ned_attitude(s.attitude.x, s.attitude.y, s.attitude.z)
                .with_velocity(ned_to_enu(s.velocity_earth().into())),
        );
        let he = p.config().half_extents_m;
        frame.bodies.push(
            Body::new("platform", BodyKind::Platform, ned_to_enu(p.position(tp).into()), he[0])
                .with_half_size([he[0], he[1], 0.02])
                .with_ned_attitude(0.0, 0.0, p.yaw(tp))
                .with_velocity(ned_to_enu(p.velocity(tp).into())),
        );
        frame.scalars_from(&self.info);
    }

    fn physical_action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let b = self.config.accel_bounds().map(|v| v as f32);
        (b.iter().map(|v| -v).collect(), b.to_vec())
    }
}

/// What a checkpoint stores of the environment: its config, the generator as it was at the
/// episode's reset and the actions since. Loading rebuilds the models and replays the
/// episode, which reproduces every state (controller integrals, gusts, sensor noise) bit
/// for bit, since the simulation is deterministic.
#[derive(Serialize, Deserialize)]
struct Snapshot {
    started: bool,
    start_rng: ChaCha8Rng,
    start_state: Option<Vec<f64>>,
    actions: Vec<[f32; 3]>,
}

impl Serialize for Landing {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        // The current generator is a function of the start one and the actions (replay
        // redraws the same numbers), so it is not stored separately.
        let snap = Snapshot {
            started: self.started,
            start_rng: if self.started { self.start_rng.clone() } else { self.rng.clone() },
            start_state: self.start_state.clone(),
            actions: self.actions.clone(),
        };
        (&self.config, snap).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Landing {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let (config, snap): (LandingConfig, Snapshot) = Deserialize::deserialize(d)?;
        Landing::replay_from(config, snap).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::telemetry::quaternion_from_euler;

    fn env(motion: MotionChoice, model: ModelKind) -> Landing {
        Landing::new(LandingConfig { motion, model, ..LandingConfig::default() }, 0).unwrap()
    }

    #[test]
    fn observations_stay_in_the_box_even_under_wild_actions() {
        for model in [ModelKind::Sim, ModelKind::Real] {
            let mut e = env(MotionChoice::Both, model);
            let space = e.observation_space();
            let mut obs = [0.0f32; 9];
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            for ep in 0..20 {
                e.reset(Some(ep), &ResetOptions::default(), &mut obs).unwrap();
                assert!(space.contains(&obs), "{obs:?}");
                for _ in 0..2000 {
                    let a = [0, 1, 2].map(|_| rng.random_range(-1.0f32..=1.0));
                    let out = e.step(&a, &mut obs);
                    assert!(space.contains(&obs), "{obs:?}");
                    assert!(out.reward.is_finite());
                    if out.done() {
                        break;
                    }
                }
            }
        }
    }

    #[test]
    fn start_is_the_thesis_start() {
        let mut e = env(MotionChoice::Both, ModelKind::Sim);
        let mut obs = [0.0f32; 9];
        for seed in 0..200 {
            e.reset(Some(seed), &ResetOptions::default(), &mut obs).unwrap();
            let deck = e.platform.position(e.phase_s);
            let q = e.quadrotor();
            assert!((q.position - deck).xy().norm() <= 2.0 + 1e-12);
            assert_eq!(q.altitude_m(), 1.5);
            assert_eq!(q.velocity_body, Vector3::zeros());
        }
    }

    #[test]
    fn classification_follows_fig_4_27() {
        let c = LandingConfig::default();
        assert_eq!(classify(&c, true, 0.05, 0.4), LandingClass::Centre);
        assert_eq!(classify(&c, true, 0.0999, 0.4), LandingClass::Centre);
        assert_eq!(classify(&c, true, 0.1, 0.4), LandingClass::Platform);
        assert_eq!(classify(&c, true, 0.25, 0.4), LandingClass::Platform);
        assert_eq!(classify(&c, false, 0.35, 0.4), LandingClass::Failure);
        // Too fast is a crash even at the centre.
        assert_eq!(classify(&c, true, 0.01, 1.5), LandingClass::Failure);
        for k in [LandingClass::Centre, LandingClass::Platform, LandingClass::Failure] {
            assert_eq!(LandingClass::from_code(k.code()), k);
        }
    }

    #[test]
    fn doing_nothing_sinks_beside_or_onto_the_deck_and_ends_the_episode() {
        // The real vehicle cannot hold altitude on the nominal hover thrust: with zero
        // commands it comes down and the episode terminates with a classification.
        let mut e = env(MotionChoice::Shuttle, ModelKind::Real);
        let mut obs = [0.0f32; 9];
        e.reset(Some(3), &ResetOptions::default(), &mut obs).unwrap();
        let mut n = 0;
        loop {
            n += 1;
            let out = e.step(&[0.0; 3], &mut obs);
            if out.done() {
                assert!(out.terminated, "it should come down within the time limit");
                break;
            }
        }
        let info = e.episode_info();
        assert_eq!(info.metrics.len(), e.episode_metric_names().len());
        // 1.3 m at about 1.3 m/s² takes about 1.4 s (14 decisions), plus the motor lag.
        assert!((10..30).contains(&n), "{n} decisions");
        // On the sim model zero commands hover: the time limit truncates.
        let mut e = env(MotionChoice::Circle, ModelKind::Sim);
        e.reset(Some(3), &ResetOptions::default(), &mut obs).unwrap();
        let mut last = None;
        for _ in 0..1000 {
            let out = e.step(&[0.0; 3], &mut obs);
            if out.done() {
                last = Some(out);
                break;
            }
        }
        let out = last.unwrap();
        assert!(out.truncated && !out.terminated, "{out:?}");
        assert!((e.quadrotor().altitude_m() - 1.5).abs() < 0.01);
        assert_eq!(e.episode_info().success, Some(false));
    }

    #[test]
    fn same_seed_same_bits_and_checkpoints_replay_the_episode() {
        for model in [ModelKind::Sim, ModelKind::Real] {
            let mut a = env(MotionChoice::Both, model);
            let mut obs = [0.0f32; 9];
            a.reset(Some(11), &ResetOptions::default(), &mut obs).unwrap();
            for k in 0..40 {
                a.step(&[0.3 * (k as f32 * 0.1).sin(), -0.2, -0.1], &mut obs);
            }
            let bytes = postcard::to_allocvec(&a).unwrap();
            let mut b: Landing = postcard::from_bytes(&bytes).unwrap();
            assert_eq!(a.state(), b.state());
            let (mut o1, mut o2) = ([0.0f32; 9], [0.0f32; 9]);
            for _ in 0..30 {
                let r1 = a.step(&[0.1, 0.2, -0.3], &mut o1);
                let r2 = b.step(&[0.1, 0.2, -0.3], &mut o2);
                assert_eq!(r1.reward.to_bits(), r2.reward.to_bits());
                assert_eq!(o1, o2);
            }
            // The next episode draws the same start too.
            a.reset(None, &ResetOptions::default(), &mut o1).unwrap();
            b.reset(None, &ResetOptions::default(), &mut o2).unwrap();
            assert_eq!(o1, o2);
        }
    }

    #[test]
    fn exact_reset_and_bad_state() {
        let mut e = env(MotionChoice::Both, ModelKind::Sim);
        let mut obs = [0.0f32; 9];
        e.reset(Some(2), &ResetOptions::default(), &mut obs).unwrap();
        e.step(&[0.5, 0.5, 0.5], &mut obs);
        let st = e.state();
        let mut f = env(MotionChoice::Both, ModelKind::Sim);
        f.reset(Some(9), &ResetOptions { state: Some(st.clone()) }, &mut obs).unwrap();
        assert_eq!(f.state(), st);
        let bad = f.reset(None, &ResetOptions { state: Some(vec![0.0; 3]) }, &mut obs).unwrap_err().to_string();
        assert!(bad.contains("19 finite values"), "{bad}");
    }

    #[test]
    fn telemetry_matches_the_simulator_state() {
        let mut e = env(MotionChoice::Circle, ModelKind::Sim);
        let mut obs = [0.0f32; 9];
        e.reset(Some(4), &ResetOptions::default(), &mut obs).unwrap();
        for _ in 0..10 {
            e.step(&[0.8, -0.5, 0.2], &mut obs);
        }
        let mut f = Frame::default();
        e.telemetry(&mut f);
        let s = *e.quadrotor();
        let uav = &f.bodies[0];
        assert_eq!(uav.name, "uav");
        assert_eq!(uav.position, [s.position.y, s.position.x, -s.position.z]);
        let q = quaternion_from_euler(s.attitude.x, -s.attitude.y, std::f64::consts::FRAC_PI_2 - s.attitude.z);
        for (o, q) in uav.orientation.iter().zip(q) {
            assert!((o - q).abs() < 1e-12);
        }
        // The vehicle tilted to follow the command: roll and pitch are not zero.
        assert!(s.attitude.x.abs() > 1e-3 && s.attitude.y.abs() > 1e-3);
        let deck = e.platform.position(e.phase_s + e.t);
        assert_eq!(f.bodies[1].position, [deck.y, deck.x, -deck.z]);
        assert_eq!(f.bodies[1].position[2], 0.2);
        assert_eq!(f.sim_time, Some(e.time_s()));
        assert!(f.scalars.iter().any(|(n, _)| n == "r_distance"));
        let g = e.geometry();
        match &g.items[0].shape {
            Shape::Path { points, closed } => {
                assert!(*closed);
                for p in points {
                    assert!(((p[0] * p[0] + p[1] * p[1]).sqrt() - 1.0).abs() < 1e-9);
                    assert_eq!(p[2], 0.2);
                }
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn actions_map_to_their_bounds() {
        let e = env(MotionChoice::Both, ModelKind::Sim);
        assert_eq!(e.accel_of(&[1.0, -1.0, 0.5]), [3.0, -3.0, 1.0]);
        assert_eq!(e.accel_of(&[7.0, -7.0, -2.0]), [3.0, -3.0, -2.0]);
        assert_eq!(e.physical_action_bounds(), (vec![-3.0, -3.0, -2.0], vec![3.0, 3.0, 2.0]));
    }

    #[test]
    fn bad_configs_name_the_key() {
        let c = LandingConfig { decision_dt_s: 0.101, ..LandingConfig::default() };
        assert!(c.validate().unwrap_err().to_string().contains("decision_dt_s"));
        let c = LandingConfig { centre_threshold_m: 0.5, ..LandingConfig::default() };
        assert!(c.validate().unwrap_err().to_string().contains("centre_threshold_m"));
        assert!(MotionChoice::by_name("zigzag").unwrap_err().to_string().contains("shuttle, circle, both"));
    }
}
