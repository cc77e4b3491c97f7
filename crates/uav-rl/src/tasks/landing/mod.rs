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

pub mod config;
pub mod expert;
pub mod randomize;
pub mod real;
pub mod reward;
pub mod task;

mod outcome;
mod snapshot;

use std::collections::VecDeque;
use std::f64::consts::TAU;

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use uav_dynamics::control::quadrotor_cascade::QuadrotorCascade;
use uav_dynamics::models::platform::{MovingPlatform, PlatformConfig, PlatformMotion};
use uav_dynamics::models::quadrotor::{Contact, Quadrotor, QuadrotorInputs, QuadrotorState};
use uav_dynamics::wind::gauss_markov::GaussMarkovWind;

pub use config::{LandingConfig, ModelKind, MotionChoice};
pub use expert::{ExpertConfig, PidExpert};
pub use randomize::RandomizeConfig;
pub use real::RealModelConfig;
pub use reward::{RewardConfig, RewardTerms, StepEvent};

use crate::env::{Env, EpisodeInfo, ResetOptions, Space, StepOutcome};
use crate::error::{Result, RlError};
use crate::layout::{Layout, Plot};
use crate::tasks::episode_log::EpisodeLog;
use crate::telemetry::{Body, BodyKind, Frame, Geometry, Shape, ned_to_enu};
use outcome::Outcome;
pub use outcome::{LandingClass, classify};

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
    /// How this episode's vehicle differs from the nominal one: `None` on the nominal
    /// vehicle, the "real" model's differences, or a drawn vehicle's.
    active: Option<RealModelConfig>,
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
    log: EpisodeLog,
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
        let active = (config.model == ModelKind::Real).then_some(config.real);
        Ok(Self {
            active,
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
            log: EpisodeLog::new(&rng),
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
        if let Some(real) = &self.active {
            let (sp, sv) = (real.position_noise_m, real.velocity_noise_m_s);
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
        // Drawn after everything else, so that without it the episodes are those of the
        // nominal model, draw for draw.
        if c.model == ModelKind::Sim && c.randomize.enabled {
            let drawn = c.randomize.draw(&c.real, &mut self.rng);
            self.vehicle = Quadrotor::new(drawn.vehicle(&c.quadrotor)).expect("validated ranges");
            self.wind = Some(GaussMarkovWind::new(&drawn.wind, c.physics_dt_s, 0).expect("validated ranges"));
            self.active = Some(drawn);
        }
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
        self.delay = std::iter::repeat_n([0.0; 3], self.active.map_or(0, |a| a.control_delay_steps)).collect();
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
        self.log.reset(&self.rng, options.state.clone());
        self.start(options.state.as_deref());
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome {
        let a = [0, 1, 2].map(|i| action.get(i).copied().unwrap_or(0.0));
        self.log.step(a);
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
            StepEvent::Touchdown {
                centre: o.class == LandingClass::Centre && o.sink_m_s <= self.config.reward.bonus_sink_m_s,
                failed: o.class == LandingClass::Failure,
            }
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
        // The deck stays level on the ground, so the UAV's rate down is its sink rate
        // towards it.
        frame.scalar("sink_rate_m_s", s.velocity_earth().z);
    }

    /// Height above the deck, horizontal error and sink rate (Fig. 4.28's quantities),
    /// the commanded and applied accelerations, and the reward terms.
    fn layout(&self) -> Layout {
        Layout::new([
            Plot::new("height above the deck", "m", ["height_above_deck_m"]),
            Plot::new("horizontal error", "m", ["horizontal_error_m"]),
            Plot::new("sink rate", "m/s", ["sink_rate_m_s"]),
            Plot::new("commanded acceleration", "m/s²", ["accel_cmd_x", "accel_cmd_y", "accel_cmd_z"]),
            Plot::new("applied acceleration", "m/s²", ["accel_applied_x", "accel_applied_y", "accel_applied_z"]),
            Plot::new("reward terms", "", ["r_distance", "r_smooth", "r_closing", "r_penalty", "r_bonus"]),
        ])
    }

    fn physical_action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let b = self.config.accel_bounds().map(|v| v as f32);
        (b.iter().map(|v| -v).collect(), b.to_vec())
    }
}

#[cfg(test)]
mod tests;
