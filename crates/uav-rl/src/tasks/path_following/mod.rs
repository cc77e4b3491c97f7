//! Path following of a fixed-wing UAV (section 4.1): the agent commands a yaw angle at
//! 10 Hz, the PID yaw loop turns it into rudder and aileron deflections of the lateral model
//! (4.18-4.21), integrated at 100 Hz, and the kinematics (4.3) move the aircraft.
//!
//! - **Observation** (4.5), each in `[-1, 1]`: the cross-track error `ε / max_cross_track_m`
//!   (signed, clipped), the course error `χ_d / π`, the distance to the next waypoint
//!   `2 D_n / waypoint_spacing_m - 1` (clipped) and the perfect-tracking flag `B_pf` (0 or 1).
//! - **Action** (4.6): the yaw command `ψ_d` in `[-30°, 30°]`, as `[-1, 1]` (DDPG) or one
//!   of `dqn_actions` evenly spaced values (DQN).
//! - **Reward**: the shaping difference (4.7-4.8).
//!
//! Departures from the printed formulation, and why:
//!
//! - `ψ_d` and `χ_d` are taken relative to the direction of the current path segment. Read
//!   as absolute angles, a command limited to ±30° could never follow a circle or a
//!   rectangle, and eq. 4.5's "perfect tracking" (`ε = 0` and `χ_d = 0`) only makes sense
//!   for a course measured against the path. So the yaw loop is fed the heading relative to
//!   the segment and the command relative to it; its ±30° limit applies to that command.
//!   `χ_d` is the course over the ground (heading plus sideslip plus wind drift, eq. 4.4
//!   with the wind) minus the segment's direction.
//! - Eq. 4.7's `+10 B D_n` rewards distance from the next waypoint while tracking
//!   perfectly, so the difference (4.8) would penalise progress along the path. The term
//!   here is `+10 B (1 - D̃_n)` with `D̃_n = min(D_n / waypoint_spacing_m, 1)`: progress
//!   toward the waypoint while on the path is rewarded.
//! - The shaping terms use the normalised quantities (the thesis normalises the state);
//!   with angles in radians and distances in metres the `10 ε` term would dwarf the others.
//! - Leaving the cross-track bound ends the episode (the thesis's "stay too far from the
//!   reference") with a documented penalty, `failure_penalty`: with shaping differences
//!   alone, ending an episode early costs nothing.
//!
//! One episode is the three training missions of Fig. 4.3 in order (circle, rectangle,
//! sine or cosine), sizes drawn per episode. A mission starts at its first waypoint with a
//! random cross-track offset and heading error, a random crosswind and a random rudder trim
//! error (which leaves a steady sideslip). It ends when the last waypoint is passed; the
//! next mission then starts. An episode is *effective* (successful) when all three missions
//! end at their terminal waypoint within their time limits, the cross-track error never
//! exceeds `max_cross_track_m`, and its mean over the episode is at most
//! `effective_mean_cross_track_m`: the thesis counts neither a failed arrival nor staying
//! "too far from the reference" as effective, and gives no distance for the latter. The
//! mean bound is what makes the rate measure tracking rather than survival: a policy that
//! merely holds the path's direction already survives most episodes inside 50 m.

pub mod baseline;
pub mod config;
pub mod paths;
pub mod task;

use std::f64::consts::PI;

use nalgebra::{Vector2, Vector4};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use uav_dynamics::control::yaw_loop::YawLoop;
use uav_dynamics::frames::wrap_pi;
use uav_dynamics::models::fixed_wing_lateral::{FixedWingLateral, FixedWingLateralConfig, LateralState};

pub use config::{PathFollowingConfig, Scenario};
pub use paths::{Path, Tracking, TrainingPaths};

use crate::env::{Env, EpisodeInfo, ResetOptions, Space, StepOutcome};
use crate::error::{Result, RlError};
use crate::layout::{Layout, Plot};
use crate::telemetry::{Body, BodyKind, Frame, Geometry, Shape, ned_to_enu};

/// The aircraft's state as a guidance law reads it, relative to the current segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Guidance {
    /// Signed cross-track error, m, positive left of the segment's direction.
    pub cross_track_m: f64,
    /// Heading minus the segment's direction, rad.
    pub heading_rad: f64,
    /// Course over the ground minus the segment's direction, rad.
    pub course_rad: f64,
}

/// The lateral model serialised as its config and state, so that a checkpoint carries the
/// aircraft and the matrices are rebuilt on load.
#[derive(Debug, Clone, PartialEq)]
struct Aircraft(FixedWingLateral);

impl Serialize for Aircraft {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let st = self.0.state();
        (self.0.config, [st.x[0], st.x[1], st.x[2], st.x[3], st.north_m, st.east_m]).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Aircraft {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let (config, x): (FixedWingLateralConfig, [f64; 6]) = Deserialize::deserialize(d)?;
        let mut m = FixedWingLateral::new(config).map_err(serde::de::Error::custom)?;
        m.set_state(LateralState { x: Vector4::new(x[0], x[1], x[2], x[3]), north_m: x[4], east_m: x[5] });
        Ok(Aircraft(m))
    }
}

/// Names of [`PathFollowing::info`]'s scalars.
pub const INFO_NAMES: [&str; 9] = [
    "cross_track_m",
    "path_heading_rad",
    "course_error_rad",
    "yaw_command_rad",
    "to_next_m",
    "perfect_tracking",
    "mission",
    "north_m",
    "east_m",
];

/// The path-following environment.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PathFollowing {
    config: PathFollowingConfig,
    rng: ChaCha8Rng,
    aircraft: Aircraft,
    yaw_loop: YawLoop,
    substeps: usize,
    missions: Vec<Path>,
    mission: usize,
    segment: usize,
    mission_steps: u64,
    mission_limit: u64,
    rudder_trim_rad: f64,
    /// `(ψ̃_d, χ̃_d, ε̃)` of the previous decision, for the square roots of eq. 4.7.
    prev_terms: [f64; 3],
    prev_shaping: f64,
    /// Episode statistics: sum and max of `|ε|`, decisions, missions completed.
    sum_abs_ct: f64,
    max_abs_ct: f64,
    decisions: u64,
    completed: usize,
    failed: bool,
    #[serde(skip, default = "blank_info")]
    info: [(&'static str, f64); 9],
}

fn blank_info() -> [(&'static str, f64); 9] {
    INFO_NAMES.map(|n| (n, 0.0))
}

impl PathFollowing {
    /// A task with `config`, its generator seeded with `seed`.
    pub fn new(config: PathFollowingConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let substeps = (config.decision_dt_s / config.model.dt_s).round() as usize;
        Ok(Self {
            aircraft: Aircraft(FixedWingLateral::new(config.model)?),
            yaw_loop: YawLoop::new(config.yaw_loop)?,
            rng: ChaCha8Rng::seed_from_u64(seed),
            substeps,
            missions: Vec::new(),
            mission: 0,
            segment: 0,
            mission_steps: 0,
            mission_limit: 0,
            rudder_trim_rad: 0.0,
            prev_terms: [0.0; 3],
            prev_shaping: 0.0,
            sum_abs_ct: 0.0,
            max_abs_ct: 0.0,
            decisions: 0,
            completed: 0,
            failed: false,
            info: blank_info(),
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PathFollowingConfig {
        &self.config
    }

    /// The missions of the current episode.
    pub fn missions(&self) -> &[Path] {
        &self.missions
    }

    /// The mission being flown (index into [`PathFollowing::missions`]).
    pub fn mission(&self) -> usize {
        self.mission
    }

    /// The aircraft's state.
    pub fn aircraft(&self) -> &LateralState {
        self.aircraft.0.state()
    }

    /// The yaw command (rad, relative to the segment) of an action.
    pub fn yaw_command_rad(&self, action: &[f32]) -> f64 {
        let max = self.yaw_loop.max_yaw_command_rad();
        let n = self.config.dqn_actions;
        if n >= 2 {
            let i = (action[0].max(0.0) as usize).min(n - 1);
            -max + 2.0 * max * i as f64 / (n - 1) as f64
        } else {
            f64::from(action[0]).clamp(-1.0, 1.0) * max
        }
    }

    /// What a guidance law reads of the current state, relative to the current segment.
    pub fn guidance(&self) -> Guidance {
        let t = self.tracking();
        let heading = wrap_pi(self.aircraft.0.state().x[FixedWingLateral::PSI] - t.heading_rad);
        let course = wrap_pi(self.ground_course() - t.heading_rad);
        Guidance { cross_track_m: t.cross_track_m, heading_rad: heading, course_rad: course }
    }

    /// The largest yaw command the loop takes, rad (an action of 1).
    pub fn max_yaw_command_rad(&self) -> f64 {
        self.yaw_loop.max_yaw_command_rad()
    }

    fn tracking(&self) -> Tracking {
        let st = self.aircraft.0.state();
        self.missions[self.mission].track(self.segment, [st.north_m, st.east_m])
    }

    /// Moves to the segment the aircraft is on; returns false once past the last one.
    fn advance(&mut self) -> bool {
        let path = &self.missions[self.mission];
        loop {
            let t = self.tracking();
            if t.along_m < t.length_m {
                return true;
            }
            if self.segment + 1 >= path.segments() {
                return false;
            }
            self.segment += 1;
        }
    }

    /// Course over the ground (rad): heading plus sideslip plus the wind's drift.
    fn ground_course(&self) -> f64 {
        let v: Vector2<f64> = self.aircraft.0.ground_velocity_m_s();
        v[1].atan2(v[0])
    }

    /// Starts mission `m`: the aircraft at its start with the drawn offsets, a new wind and
    /// trim; `exact` overrides the drawn aircraft state.
    fn start_mission(&mut self, m: usize, exact: Option<&[f64]>) {
        self.mission = m;
        self.segment = 0;
        self.mission_steps = 0;
        let c = &self.config;
        let path = &self.missions[m];
        self.mission_limit =
            (c.time_limit_factor * path.length_m() / c.model.speed_m_s / c.decision_dt_s).ceil() as u64 + 1;
        let t0 = path.track(0, path.waypoints[0]);
        let offset = self.rng.random_range(-1.0..=1.0) * c.initial_offset_m;
        let heading_err = self.rng.random_range(-1.0..=1.0) * c.initial_heading_error_deg.to_radians();
        let wind = self.rng.random_range(0.0..=1.0) * c.max_wind_m_s;
        let wind_dir = self.rng.random_range(-PI..PI);
        self.rudder_trim_rad = self.rng.random_range(-1.0..=1.0) * c.max_rudder_trim_deg.to_radians();
        let (s, co) = t0.heading_rad.sin_cos();
        // Left of the segment is (sin h, -cos h) in north-east.
        let state = match exact {
            Some(x) => LateralState { x: Vector4::new(x[0], x[1], x[2], x[3]), north_m: x[4], east_m: x[5] },
            None => LateralState::at(
                path.waypoints[0][0] + offset * s,
                path.waypoints[0][1] - offset * co,
                wrap_pi(t0.heading_rad + heading_err),
            ),
        };
        self.aircraft.0.config.wind_north_m_s = wind * wind_dir.cos();
        self.aircraft.0.config.wind_east_m_s = wind * wind_dir.sin();
        self.aircraft.0.reset(state);
        self.yaw_loop.reset();
        self.advance();
        let (terms, _) = self.terms(0.0);
        self.prev_terms = terms;
        self.prev_shaping = self.shaping(terms, terms, self.tracking());
    }

    /// The normalised `(ψ̃_d, χ̃_d, ε̃)` for a yaw command, and the course error (rad).
    fn terms(&self, yaw_cmd: f64) -> ([f64; 3], f64) {
        let t = self.tracking();
        let chi = wrap_pi(self.ground_course() - t.heading_rad);
        let eps = (t.cross_track_m / self.config.max_cross_track_m).clamp(-1.0, 1.0);
        ([yaw_cmd / self.yaw_loop.max_yaw_command_rad(), chi / PI, eps], chi)
    }

    fn perfect(&self, t: &Tracking, chi: f64) -> bool {
        t.cross_track_m.abs() < self.config.on_path_m && chi.abs() < self.config.on_course_deg.to_radians()
    }

    /// Eq. 4.7 on normalised terms (see the module's documentation).
    fn shaping(&self, now: [f64; 3], prev: [f64; 3], t: Tracking) -> f64 {
        let chi = now[1] * PI;
        let b = if self.perfect(&t, chi) { 1.0 } else { 0.0 };
        let d = (t.to_next_m / self.config.waypoint_spacing_m).min(1.0);
        -(now[0].powi(2) + prev[0].powi(2)).sqrt()
            - (now[1].powi(2) + prev[1].powi(2)).sqrt()
            - 10.0 * (now[2].powi(2) + prev[2].powi(2)).sqrt()
            + 10.0 * b * (1.0 - d)
    }

    fn write_obs(&self, obs: &mut [f32]) {
        let t = self.tracking();
        let (terms, chi) = self.terms(0.0);
        obs[0] = terms[2] as f32;
        obs[1] = terms[1] as f32;
        obs[2] = (2.0 * (t.to_next_m / self.config.waypoint_spacing_m).min(1.0) - 1.0) as f32;
        obs[3] = if self.perfect(&t, chi) { 1.0 } else { 0.0 };
    }

    fn update_info(&mut self, yaw_cmd: f64) {
        let t = self.tracking();
        let (_, chi) = self.terms(yaw_cmd);
        let st = *self.aircraft.0.state();
        let values = [
            t.cross_track_m,
            t.heading_rad,
            chi,
            yaw_cmd,
            t.to_next_m,
            f64::from(u8::from(self.perfect(&t, chi))),
            self.mission as f64,
        ];
        for (slot, v) in self.info.iter_mut().zip(values.iter().chain(&[st.north_m, st.east_m])) {
            slot.1 = *v;
        }
    }
}

impl Env for PathFollowing {
    fn observation_space(&self) -> Space {
        Space::Box { low: vec![-1.0, -1.0, -1.0, 0.0], high: vec![1.0; 4] }
    }

    fn action_space(&self) -> Space {
        match self.config.dqn_actions {
            n if n >= 2 => Space::Discrete { n },
            _ => Space::uniform_box(1, -1.0, 1.0),
        }
    }

    /// `options.state`, when given, is `[β, p, r, ψ, north, east]` (rad, rad/s, rad/s, rad,
    /// m, m) of the aircraft at the start of the first mission; the paths, wind and trim
    /// still come from the generator.
    fn reset(&mut self, seed: Option<u64>, options: &ResetOptions, obs: &mut [f32]) -> Result<()> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        if let Some(st) = &options.state
            && (st.len() != 6 || !st.iter().all(|v| v.is_finite()))
        {
            return Err(RlError::InvalidState(format!(
                "PathFollowing takes [beta_rad, p_rad_s, r_rad_s, psi_rad, north_m, east_m] (6 finite values), got {st:?}"
            )));
        }
        let spacing = self.config.waypoint_spacing_m;
        self.missions = match self.config.scenario {
            Scenario::Training => Path::training_missions(&self.config.paths, spacing, &mut self.rng).to_vec(),
            Scenario::Curve => vec![Path::curve(spacing)],
            Scenario::Complex => vec![Path::complex(spacing)],
        };
        self.sum_abs_ct = 0.0;
        self.max_abs_ct = 0.0;
        self.decisions = 0;
        self.completed = 0;
        self.failed = false;
        self.start_mission(0, options.state.as_deref());
        self.update_info(0.0);
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome {
        let yaw_cmd = self.yaw_command_rad(action);
        let dt = self.aircraft.0.dt_s();
        for _ in 0..self.substeps {
            // The loop sees the heading relative to the segment (see the module docs).
            let heading = self.tracking().heading_rad;
            let mut x = self.aircraft.0.state().x;
            x[FixedWingLateral::PSI] = wrap_pi(x[FixedWingLateral::PSI] - heading);
            let mut u = self.yaw_loop.update(yaw_cmd, &x, dt);
            u[FixedWingLateral::RUDDER] += self.rudder_trim_rad;
            self.aircraft.0.step(&u);
            if !self.advance() {
                break;
            }
        }
        self.mission_steps += 1;
        self.decisions += 1;
        let on_path = self.advance();
        let t = self.tracking();
        let (terms, _) = self.terms(yaw_cmd);
        let shaping = self.shaping(terms, self.prev_terms, t);
        let mut reward = shaping - self.prev_shaping;
        self.prev_terms = terms;
        self.prev_shaping = shaping;
        let ct = t.cross_track_m.abs();
        self.sum_abs_ct += ct;
        self.max_abs_ct = self.max_abs_ct.max(ct);
        self.update_info(yaw_cmd);

        let (mut terminated, mut truncated) = (false, false);
        if ct > self.config.max_cross_track_m {
            reward -= self.config.failure_penalty;
            self.failed = true;
            terminated = true;
        } else if !on_path {
            self.completed += 1;
            if self.mission + 1 < self.missions.len() {
                self.start_mission(self.mission + 1, None);
            } else {
                terminated = true;
            }
        } else if self.mission_steps >= self.mission_limit {
            truncated = true;
        }
        self.write_obs(obs);
        StepOutcome { reward, terminated, truncated }
    }

    fn state(&self) -> Vec<f64> {
        let st = self.aircraft.0.state();
        vec![st.x[0], st.x[1], st.x[2], st.x[3], st.north_m, st.east_m]
    }

    fn info(&self) -> &[(&'static str, f64)] {
        &self.info
    }

    /// Every mission of the episode as a path at ground level (the task is planar).
    fn geometry(&self) -> Geometry {
        let mut g = Geometry::default();
        for (i, m) in self.missions.iter().enumerate() {
            let points = m.waypoints.iter().map(|w| ned_to_enu([w[0], w[1], 0.0])).collect();
            g.push(format!("mission_{i}"), Shape::Path { points, closed: false }, [120, 120, 120, 255]);
        }
        g
    }

    /// The aircraft at ground level with its heading (the lateral model has no roll or
    /// pitch state), its ground velocity, and the info scalars.
    fn telemetry(&self, frame: &mut Frame) {
        let st = self.aircraft.0.state();
        let v = self.aircraft.0.ground_velocity_m_s();
        frame.sim_time = Some(self.decisions as f64 * self.config.decision_dt_s);
        frame.bodies.push(
            Body::new("uav", BodyKind::Uav, ned_to_enu([st.north_m, st.east_m, 0.0]), 1.5)
                .with_half_size([2.0, 2.0, 0.4])
                .with_ned_attitude(0.0, 0.0, st.x[3])
                .with_velocity(ned_to_enu([v[0], v[1], 0.0])),
        );
        frame.scalars_from(&self.info);
    }

    /// The cross-track error, the course error beside the yaw command the agent chose,
    /// and the distance to the next waypoint.
    fn layout(&self) -> Layout {
        Layout::new([
            Plot::new("cross-track error", "m", ["cross_track_m"]),
            Plot::new("course error and yaw command", "rad", ["course_error_rad", "yaw_command_rad"]),
            Plot::new("distance to the next waypoint", "m", ["to_next_m"]),
        ])
    }

    fn episode_metric_names(&self) -> Vec<&'static str> {
        vec!["mean_cross_track_error_m", "max_cross_track_error_m", "missions_completed"]
    }

    fn episode_info(&self) -> EpisodeInfo {
        let mean = self.sum_abs_ct / self.decisions.max(1) as f64;
        EpisodeInfo {
            success: Some(
                !self.failed
                    && self.completed == self.missions.len()
                    && mean <= self.config.effective_mean_cross_track_m,
            ),
            metrics: vec![mean, self.max_abs_ct, self.completed as f64],
        }
    }

    fn physical_action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        match self.config.dqn_actions {
            n if n >= 2 => (vec![0.0], vec![(n - 1) as f32]),
            _ => {
                let m = self.yaw_loop.max_yaw_command_rad() as f32;
                (vec![-m], vec![m])
            }
        }
    }
}

#[cfg(test)]
mod tests;
