//! Hover and waypoint flight of a quadrotor: the full 6-DOF model of section 2.1
//! ([`Quadrotor`]) under the cascaded controller ([`QuadrotorCascade`]), the agent choosing
//! bounded earth-frame accelerations, as in the landing task, but to reach and hold a
//! sequence of waypoints in free air. The thesis has no such task: it is the project's
//! smallest quadrotor task, the one a new controller is tried on first, with the PID
//! position loop beside it as the classical baseline.
//!
//! An episode starts with the vehicle at rest `start_altitude_m` above the origin. Each
//! waypoint is drawn uniformly over the disc of `waypoint_radius_m` around the origin, at
//! an altitude uniform in `[min_altitude_m, max_altitude_m]`. A waypoint is **reached**
//! when the vehicle is within `reach_radius_m` of it slower than `reach_speed_m_s`; the
//! next one is then drawn, and reaching the last (`waypoints`) ends the episode, a success.
//!
//! Frames: the simulation is NED; what the agent sees and commands is x east, y north,
//! z up, as in the landing task.
//!
//! - **Observation**, 11 values in `[-1, 1]`: the error from the vehicle to the waypoint
//!   over `error_scale_m`, the velocity over `velocity_scale_m_s`, roll and pitch over the
//!   cascade's `max_tilt_rad` (each clipped), and the previous action. The attitude and the
//!   previous action are what the inner loops are still turning into acceleration: without
//!   them the state the agent sees is not Markov (the acceleration under way is hidden).
//! - **Action**: `[a_x, a_y, a_z]` in `[-1, 1]`, times `max_accel_xy_m_s2` and
//!   `max_accel_z_m_s2` (gravity excluded: zero is hover).
//! - **Reward** of a decision, with `d` the distance to the waypoint before (`d⁻`) and
//!   after the decision and `v` the speed:
//!
//!   `r = w_p · (d⁻ − d) / error_scale_m − w_t − w_v · [d < near_m] · v / velocity_scale_m_s
//!        − w_a · |a|² / 3 + reach_bonus · [reached] − crash_penalty · [crashed]`
//!
//!   The progress term is potential-based shaping (it sums to the distance closed), and
//!   `d⁻` restarts at each new waypoint's distance: a penalty on the distance itself would
//!   make reaching a waypoint costly, since the next one is drawn farther away, and taught
//!   the first policies to hover just short of it. The time cost makes arriving sooner pay;
//!   the speed term acts only near the waypoint, where arriving slowly is the goal; the
//!   action term keeps the commands smooth.
//! - **End**: `terminated` when the last waypoint is reached, or on a crash: below
//!   `ground_m`, above `ceiling_m` or farther than `arena_radius_m` from the origin;
//!   `truncated` at `time_limit_s`.

pub mod baseline;
pub mod config;
pub mod task;

mod snapshot;

use std::f64::consts::TAU;

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uav_dynamics::control::quadrotor_cascade::QuadrotorCascade;
use uav_dynamics::models::quadrotor::{Quadrotor, QuadrotorInputs, QuadrotorState, Surface};
use uav_dynamics::wind::gauss_markov::GaussMarkovWind;

pub use baseline::PidBaseline;
pub use config::{HoverConfig, HoverReward};

use crate::env::{Env, EpisodeInfo, ResetOptions, Space, StepOutcome};
use crate::error::{Result, RlError};
use crate::layout::{Layout, Plot};
use crate::tasks::episode_log::EpisodeLog;
use crate::telemetry::{Body, BodyKind, Frame, Geometry, Shape, ned_to_enu};

/// Names of [`Hover::info`]'s scalars (positions and accelerations x east, y north, z up).
pub const INFO_NAMES: [&str; 16] = [
    "r_progress",
    "r_time",
    "r_speed",
    "r_action",
    "r_event",
    "reward",
    "distance_m",
    "speed_m_s",
    "waypoint_index",
    "accel_cmd_x",
    "accel_cmd_y",
    "accel_cmd_z",
    "uav_x",
    "uav_y",
    "uav_z",
    "waypoint_z",
];

/// Length of the observation.
pub const OBS_LEN: usize = 11;

/// Length of [`Hover::state`]: time, waypoints reached, the waypoint (NED), then the 16
/// quadrotor states.
pub const STATE_LEN: usize = 21;

/// The hover/waypoint environment.
#[derive(Debug, Clone)]
pub struct Hover {
    config: HoverConfig,
    rng: ChaCha8Rng,
    vehicle: Quadrotor,
    cascade: QuadrotorCascade,
    wind: Option<GaussMarkovWind>,
    substeps: usize,
    state: QuadrotorState,
    t: f64,
    /// The current waypoint (NED, m).
    waypoint: Vector3<f64>,
    reached: u32,
    prev_action: [f32; 3],
    crashed: bool,
    error_sum_m: f64,
    decisions: u32,
    info: [(&'static str, f64); 16],
    /// The distance to the waypoint at the last decision (m).
    prev_distance: f64,
    // What replays the episode for a checkpoint (see snapshot.rs).
    log: EpisodeLog,
}

impl Hover {
    /// A task with `config`, its generator seeded with `seed`.
    pub fn new(config: HoverConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let map = |key: &str, e: uav_dynamics::DynamicsError| RlError::InvalidConfig {
            key: key.into(),
            value: "see message".into(),
            accepted: e.to_string(),
        };
        let vehicle = Quadrotor::new(config.vehicle()).map_err(|e| map("quadrotor", e))?;
        let cascade = QuadrotorCascade::new(config.cascade, &config.quadrotor).map_err(|e| map("cascade", e))?;
        let wind = match &config.wind {
            Some(w) => Some(GaussMarkovWind::new(w, config.physics_dt_s, 0).map_err(|e| map("wind", e))?),
            None => None,
        };
        let rng = ChaCha8Rng::seed_from_u64(seed);
        Ok(Self {
            substeps: (config.decision_dt_s / config.physics_dt_s).round() as usize,
            vehicle,
            cascade,
            wind,
            state: QuadrotorState::default(),
            t: 0.0,
            waypoint: Vector3::zeros(),
            reached: 0,
            prev_action: [0.0; 3],
            crashed: false,
            error_sum_m: 0.0,
            decisions: 0,
            info: INFO_NAMES.map(|n| (n, 0.0)),
            prev_distance: 0.0,
            log: EpisodeLog::new(&rng),
            rng,
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &HoverConfig {
        &self.config
    }

    /// The quadrotor's true state.
    pub fn quadrotor(&self) -> &QuadrotorState {
        &self.state
    }

    /// The current waypoint (NED, m).
    pub fn waypoint(&self) -> Vector3<f64> {
        self.waypoint
    }

    /// Waypoints reached so far in this episode.
    pub fn reached(&self) -> u32 {
        self.reached
    }

    fn draw_waypoint(&mut self) -> Vector3<f64> {
        let c = &self.config;
        let r = c.waypoint_radius_m * self.rng.random_range(0.0f64..=1.0).sqrt();
        let bearing = self.rng.random_range(0.0..TAU);
        let alt = if c.max_altitude_m > c.min_altitude_m {
            self.rng.random_range(c.min_altitude_m..=c.max_altitude_m)
        } else {
            c.min_altitude_m
        };
        Vector3::new(r * bearing.cos(), r * bearing.sin(), -alt)
    }

    fn start(&mut self, exact: Option<&[f64]>) {
        self.waypoint = self.draw_waypoint();
        let wind_seed: u64 = self.rng.random();
        let hover = self.config.vehicle().hover_rotor_speed_rpm();
        self.state = QuadrotorState::at_rest(Vector3::new(0.0, 0.0, -self.config.start_altitude_m), 0.0, hover);
        self.t = 0.0;
        self.reached = 0;
        if let Some(x) = exact {
            self.t = x[0];
            self.reached = x[1] as u32;
            self.waypoint = Vector3::new(x[2], x[3], x[4]);
            let mut v = nalgebra::SVector::<f64, 16>::zeros();
            v.as_mut_slice().copy_from_slice(&x[5..STATE_LEN]);
            self.state = QuadrotorState::from_vector(&v);
        }
        if let Some(w) = self.wind.as_mut() {
            w.reset(wind_seed);
        }
        self.cascade.reset();
        self.prev_action = [0.0; 3];
        self.crashed = false;
        self.error_sum_m = 0.0;
        self.decisions = 0;
        self.info = INFO_NAMES.map(|n| (n, 0.0));
        self.prev_distance = self.error().norm();
        self.update_info([0.0; 5], 0.0, [0.0; 3]);
    }

    fn error(&self) -> Vector3<f64> {
        self.waypoint - self.state.position
    }

    fn write_obs(&self, obs: &mut [f32]) {
        let c = &self.config;
        let e = ned_to_enu(self.error().into());
        let v = ned_to_enu(self.state.velocity_earth().into());
        let vals = [
            e[0] / c.error_scale_m,
            e[1] / c.error_scale_m,
            e[2] / c.error_scale_m,
            v[0] / c.velocity_scale_m_s,
            v[1] / c.velocity_scale_m_s,
            v[2] / c.velocity_scale_m_s,
        ];
        let tilt = self.config.cascade.max_tilt_rad;
        let att = [self.state.attitude.x / tilt, self.state.attitude.y / tilt];
        for (o, v) in obs.iter_mut().zip(vals.into_iter().chain(att)) {
            *o = v.clamp(-1.0, 1.0) as f32;
        }
        obs[8..OBS_LEN].copy_from_slice(&self.prev_action);
    }

    /// The physical acceleration (x east, y north, z up; m/s²) of a normalised action.
    pub fn accel_of(&self, action: &[f32; 3]) -> [f64; 3] {
        let b = self.config.accel_bounds();
        [0, 1, 2].map(|i| f64::from(action[i]) * b[i])
    }

    fn update_info(&mut self, terms: [f64; 5], total: f64, cmd: [f64; 3]) {
        let uav = ned_to_enu(self.state.position.into());
        let values = [
            terms[0],
            terms[1],
            terms[2],
            terms[3],
            terms[4],
            total,
            self.error().norm(),
            self.state.velocity_earth().norm(),
            f64::from(self.reached),
            cmd[0],
            cmd[1],
            cmd[2],
            uav[0],
            uav[1],
            uav[2],
            -self.waypoint.z,
        ];
        for (slot, v) in self.info.iter_mut().zip(values) {
            slot.1 = v;
        }
    }

    fn out_of_arena(&self) -> bool {
        let c = &self.config;
        let alt = self.state.altitude_m();
        !(alt.is_finite() && alt >= c.ground_m && alt <= c.ceiling_m)
            || self.state.position.xy().norm() > c.arena_radius_m
    }
}

impl Env for Hover {
    fn observation_space(&self) -> Space {
        Space::uniform_box(OBS_LEN, -1.0, 1.0)
    }

    fn action_space(&self) -> Space {
        Space::uniform_box(3, -1.0, 1.0)
    }

    /// `options.state`, when given, has [`Hover::state`]'s layout: time (s), waypoints
    /// reached, the current waypoint (NED, m) and the 16 quadrotor states (NED).
    fn reset(&mut self, seed: Option<u64>, options: &ResetOptions, obs: &mut [f32]) -> Result<()> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        if let Some(st) = &options.state {
            let ok = st.len() == STATE_LEN
                && st.iter().all(|v| v.is_finite())
                && st[1] >= 0.0
                && st[1].fract() == 0.0
                && st[1] < f64::from(self.config.waypoints);
            if !ok {
                return Err(RlError::InvalidState(format!(
                    "Hover takes [time_s, waypoints reached (an integer below {}), waypoint north, east, down (m), 16 quadrotor states] ({STATE_LEN} finite values), got {} values",
                    self.config.waypoints,
                    st.len()
                )));
            }
        }
        self.log.reset(&self.rng, options.state.clone());
        self.start(options.state.as_deref());
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome {
        // Non-finite or out-of-range actions are clipped (NaN to hover), as every task does.
        let a = [0, 1, 2].map(|i| {
            let v = action.get(i).copied().unwrap_or(0.0);
            if v.is_finite() { v.clamp(-1.0, 1.0) } else { 0.0 }
        });
        self.log.step(a);
        let cmd = self.accel_of(&a);
        let accel_ned = Vector3::new(cmd[1], cmd[0], -cmd[2]);
        let dt = self.config.physics_dt_s;
        for _ in 0..self.substeps {
            let wind = self.wind.as_mut().map(|w| w.step()).unwrap_or_else(Vector3::zeros);
            let out = self.cascade.update(&self.state, &accel_ned, 0.0, dt);
            let inputs = QuadrotorInputs { rotor_speed_cmd: out.rotor_speed_cmd, wind_earth: wind };
            // The ground is the crash check's, not a surface to land on.
            self.vehicle.step(&mut self.state, &inputs, &Surface::NONE, dt);
            self.t += dt;
        }
        self.decisions += 1;
        let c = &self.config;
        let w = &c.reward;
        let d = self.error().norm();
        let v = self.state.velocity_earth().norm();
        self.error_sum_m += d;
        let r_progress = w.progress * (self.prev_distance - d) / c.error_scale_m;
        let r_time = -w.time;
        let r_speed = if d < w.near_m { -w.speed_near * v / c.velocity_scale_m_s } else { 0.0 };
        let r_action = -w.action * a.iter().map(|x| f64::from(*x).powi(2)).sum::<f64>() / 3.0;
        let (mut terminated, mut r_event) = (false, 0.0);
        self.prev_distance = d;
        if self.out_of_arena() {
            self.crashed = true;
            terminated = true;
            r_event = -w.crash_penalty;
        } else if d < c.reach_radius_m && v < c.reach_speed_m_s {
            self.reached += 1;
            r_event = w.reach_bonus;
            if self.reached >= c.waypoints {
                terminated = true;
            } else {
                self.waypoint = self.draw_waypoint();
                self.prev_distance = self.error().norm();
            }
        }
        let truncated = !terminated && self.t >= self.config.time_limit_s - 1e-9;
        let total = r_progress + r_time + r_speed + r_action + r_event;
        self.prev_action = a;
        self.update_info([r_progress, r_time, r_speed, r_action, r_event], total, cmd);
        self.write_obs(obs);
        StepOutcome { reward: total, terminated, truncated }
    }

    fn state(&self) -> Vec<f64> {
        let mut s = vec![self.t, f64::from(self.reached), self.waypoint.x, self.waypoint.y, self.waypoint.z];
        s.extend_from_slice(self.state.to_vector().as_slice());
        s
    }

    fn info(&self) -> &[(&'static str, f64)] {
        &self.info
    }

    fn episode_metric_names(&self) -> Vec<&'static str> {
        vec!["waypoints_reached", "mean_error_m", "final_error_m", "crashed", "time_s"]
    }

    fn episode_info(&self) -> EpisodeInfo {
        let mean = if self.decisions > 0 { self.error_sum_m / f64::from(self.decisions) } else { f64::NAN };
        let final_error = if self.reached >= self.config.waypoints { 0.0 } else { self.error().norm() };
        EpisodeInfo {
            success: Some(self.reached >= self.config.waypoints && !self.crashed),
            metrics: vec![f64::from(self.reached), mean, final_error, f64::from(u8::from(self.crashed)), self.t],
        }
    }

    fn geometry(&self) -> Geometry {
        let c = &self.config;
        let mut g = Geometry::default();
        g.push(
            "waypoint_region",
            Shape::Cylinder {
                center: [0.0, 0.0, 0.5 * (c.min_altitude_m + c.max_altitude_m)],
                radius: c.waypoint_radius_m,
                half_height: 0.5 * (c.max_altitude_m - c.min_altitude_m),
            },
            [255, 215, 0, 48],
        );
        g.push(
            "arena",
            Shape::Cylinder {
                center: [0.0, 0.0, 0.5 * c.ceiling_m],
                radius: c.arena_radius_m,
                half_height: 0.5 * c.ceiling_m,
            },
            [128, 128, 128, 64],
        );
        g
    }

    fn telemetry(&self, frame: &mut Frame) {
        let s = &self.state;
        let arm = self.config.quadrotor.arm_length_m;
        frame.sim_time = Some(self.t);
        frame.bodies.push(
            Body::new("uav", BodyKind::Uav, ned_to_enu(s.position.into()), arm)
                .with_half_size([arm, arm, 0.05])
                .with_ned_attitude(s.attitude.x, s.attitude.y, s.attitude.z)
                .with_velocity(ned_to_enu(s.velocity_earth().into())),
        );
        frame.bodies.push(Body::new(
            "waypoint",
            BodyKind::Target,
            ned_to_enu(self.waypoint.into()),
            self.config.reach_radius_m,
        ));
        frame.scalars_from(&self.info);
    }

    /// Distance to the waypoint, speed, the commanded accelerations and the reward terms.
    fn layout(&self) -> Layout {
        Layout::new([
            Plot::new("distance to the waypoint", "m", ["distance_m"]),
            Plot::new("speed", "m/s", ["speed_m_s"]),
            Plot::new("commanded acceleration", "m/s²", ["accel_cmd_x", "accel_cmd_y", "accel_cmd_z"]),
            Plot::new("reward terms", "", ["r_progress", "r_speed", "r_action", "r_time", "r_event"]),
        ])
    }

    fn physical_action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let b = self.config.accel_bounds().map(|v| v as f32);
        (b.iter().map(|v| -v).collect(), b.to_vec())
    }
}

#[cfg(test)]
mod tests;
