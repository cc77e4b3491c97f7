//! Fault-tolerant control of a fixed-wing UAV (chapter 5): two tasks, `ftc-lon` (the
//! longitudinal model 5.29–5.32, action `δe`) and `ftc-lat` (the lateral model 5.33–5.36,
//! actions `δa, δr`), one agent each (5.17), tracking the references `ψ^d, φ^d, h^d`.
//!
//! - **Observation**: (5.18) and (5.21) with the robust terms (5.19–5.23); see
//!   [`observation`] and [`robust`] for the entries, their scales and the guard on `Ω`.
//! - **Action**: `[-1, 1]` per surface, times `command_range` times the surface's position
//!   limit (rad); the actuators then clip to their position and rate limits.
//! - **Throttle**: held by the speed loop `δt = PI_u(0 - Δu)` of the PID baseline, with its
//!   gains, for every controller. The thesis controls the speed channel independently and
//!   lets the lon agent act with `δe` alone; with the throttle fixed the printed model has no
//!   usable equilibrium at a new altitude (`uav_dynamics::control::ftc_pid` has the
//!   numbers), so "independently" is read as a separate speed loop.
//! - **Reward**: (5.24–5.28), see [`reward`] for the bounded `1/x²` terms and the error
//!   scales; −100 when a command lies beyond its surface's position limit, +10 near zero
//!   error.
//! - **Rate**: an action is held for `action_repeat` steps of the model (default 4: the
//!   agents decide at 5 Hz; 1 in the thesis-literal preset), the reward of an agent's step
//!   the mean over the steps it spans ([`FtcConfig::action_repeat`]).
//! - **Episodes**: 1,000 steps of 0.05 s (50 s), truncated, never terminated: the thesis
//!   cuts episodes at a fixed length so that errors do not accumulate (5.3.1). References
//!   are drawn per episode ([`reference`](mod@reference)); faults start at 10 s ([`faults`]), healthy for the
//!   first `healthy_episodes` episodes of a training run and drawn afterwards (the thesis's
//!   two trainings, 5.3.1, as the two phases of one run).
//!
//! Episode metrics per channel (`h` for lon; `ψ`, `φ` for lat, in degrees): RMSE, largest
//! error, RMSE after the transient and recovery time ([`metrics`]).
//!
//! Telemetry: the aircraft as a body flying the trim condition (north at `U0`) plus the
//! perturbations this agent's model has. lon: along-track position `∫ (U0 + Δu) dt`, height
//! `h`, pitch `Δθ`; lat: ground track `∫ (U0 cos ψ - v sin ψ, U0 sin ψ + v cos ψ) dt`, bank `φ`
//! and heading `ψ` (the other model's angles are zero). The geometry is the reference: the
//! altitude profile along the trim track (lon), the ground track of the heading reference
//! flown at `U0` (lat).

pub mod config;
pub mod faults;
pub mod metrics;
pub mod observation;
pub mod reference;
pub mod reward;
pub mod robust;
pub mod task;

mod info;
mod plant;

use nalgebra::{SVector, Vector2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use uav_dynamics::control::ftc_pid::{FtcPid, FtcReference};
use uav_dynamics::control::pid::{Pid, PidConfig};
use uav_dynamics::frames::wrap_pi;
use uav_dynamics::models::fixed_wing_linear::{
    LAT_TRIM_SPEED_M_S, LON_TRIM_SPEED_M_S, lat_sideslip_rad, lon_altitude_m, lon_climb_rate_m_s,
};

pub use config::FtcConfig;
pub use faults::{EpisodeFault, FaultConfig, FaultMode};
pub use metrics::{ChannelFigures, ChannelStats};
pub use reference::{Profile, ProfileKind};

use crate::env::{Env, EpisodeInfo, ResetOptions, Space, StepOutcome};
use crate::error::{Result, RlError};
use crate::layout::{Layout, Plot};
use crate::telemetry::{Body, BodyKind, Frame, Geometry, Shape, ned_to_enu};
use observation::{LatObservation, LonObservation};
use reward::RewardTerms;
use robust::{RobustTerms, eta_bound};

pub use info::{LAT_INFO, LAT_METRICS, LON_INFO, LON_METRICS};
use plant::Plant;

/// Which of the two agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Axis {
    /// Longitudinal: elevator, altitude.
    Lon,
    /// Lateral: aileron and rudder, heading and bank.
    Lat,
}

impl Axis {
    /// The task name.
    pub fn task(self) -> &'static str {
        match self {
            Axis::Lon => "ftc-lon",
            Axis::Lat => "ftc-lat",
        }
    }
}

/// The fault-tolerant control environment of one axis.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FtcEnv {
    axis: Axis,
    config: FtcConfig,
    rng: ChaCha8Rng,
    plant: Plant,
    speed: Pid,
    profile: Profile,
    fault: EpisodeFault,
    episodes: u64,
    steps: u32,
    reference: FtcReference,
    /// The measured channel values of the previous step (lon `[h, 0]`, lat `[ψ, φ]`).
    prev_meas: [f64; 2],
    robust_terms: RobustTerms,
    terms: RewardTerms,
    command: [f64; 2],
    stats: [ChannelStats; 2],
    north_m: f64,
    east_m: f64,
    #[serde(skip)]
    info: Vec<(&'static str, f64)>,
}

impl FtcEnv {
    /// The task of `axis` with `config`, its generator seeded with `seed`.
    pub fn new(axis: Axis, config: FtcConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let plant = Plant::new(axis, config.lon, config.lat)?;
        let speed =
            Pid::new(PidConfig::gains(config.speed_kp, config.speed_ki, 0.0).limited(config.lon.throttle_limit));
        let mut env = Self {
            axis,
            rng: ChaCha8Rng::seed_from_u64(seed),
            plant,
            speed,
            profile: Profile::default(),
            fault: EpisodeFault::None,
            episodes: 0,
            steps: 0,
            reference: FtcReference::default(),
            prev_meas: [0.0; 2],
            robust_terms: RobustTerms::default(),
            terms: RewardTerms::default(),
            command: [0.0; 2],
            stats: [ChannelStats::default(); 2],
            north_m: 0.0,
            east_m: 0.0,
            info: Vec::new(),
            config,
        };
        env.update_info();
        Ok(env)
    }

    /// The axis.
    pub fn axis(&self) -> Axis {
        self.axis
    }

    /// The configuration.
    pub fn config(&self) -> &FtcConfig {
        &self.config
    }

    /// The references at the current time.
    pub fn reference(&self) -> &FtcReference {
        &self.reference
    }

    /// The current episode's references.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// Replaces the current episode's references (from the current time on).
    pub fn set_profile(&mut self, profile: Profile) {
        self.profile = profile;
        self.reference = self.profile.at(self.time_s());
    }

    /// The current episode's faults.
    pub fn episode_fault(&self) -> EpisodeFault {
        self.fault
    }

    /// The model state (`[Δu, w, q, Δθ, ΔH]` or `[v, p, r, φ, ψ]`).
    pub fn model_state(&self) -> &SVector<f64, 5> {
        self.plant.linear().state()
    }

    /// The step (s).
    pub fn dt_s(&self) -> f64 {
        self.config.dt_s()
    }

    /// Time since the reset (s).
    pub fn time_s(&self) -> f64 {
        f64::from(self.steps) * self.dt_s()
    }

    /// The physical command of an action: `[δe]` or `[δa, δr]` (rad), the second entry 0
    /// for lon.
    pub fn command_of(&self, action: &[f32]) -> [f64; 2] {
        let l = self.limits();
        let f = |i: usize| {
            let a = f64::from(action.get(i).copied().unwrap_or(0.0));
            if a.is_finite() { a.clamp(-1.0, 1.0) * self.config.command_range * l[i] } else { 0.0 }
        };
        match self.axis {
            Axis::Lon => [f(0), 0.0],
            Axis::Lat => [f(0), f(1)],
        }
    }

    /// Position limits (rad) of the agent's surfaces.
    fn limits(&self) -> [f64; 2] {
        match self.axis {
            Axis::Lon => [self.config.lon.elevator_limit_deg.to_radians(), f64::INFINITY],
            Axis::Lat => {
                [self.config.lat.aileron_limit_deg.to_radians(), self.config.lat.rudder_limit_deg.to_radians()]
            }
        }
    }

    fn measured(&self) -> [f64; 2] {
        let x = self.model_state();
        match self.axis {
            Axis::Lon => [lon_altitude_m(x), 0.0],
            Axis::Lat => [x[4], x[3]],
        }
    }

    fn errors(&self) -> [f64; 2] {
        let m = self.measured();
        match self.axis {
            Axis::Lon => [self.reference.altitude_m - m[0], 0.0],
            Axis::Lat => [wrap_pi(self.reference.psi_rad - m[0]), self.reference.phi_rad - m[1]],
        }
    }

    /// The PID baseline's command for the current state and reference. Its throttle output
    /// is dropped: the environment's own speed loop, with the same gains, holds the throttle.
    pub fn pid_command(&self, pid: &mut FtcPid) -> [f64; 2] {
        let (x, dt) = (self.model_state(), self.dt_s());
        match self.axis {
            Axis::Lon => [pid.lon(&self.reference, x, dt)[0], 0.0],
            Axis::Lat => {
                let u = pid.lat(&self.reference, x, dt);
                [u[0], u[1]]
            }
        }
    }

    /// Applies a physical command (`[δe, _]` or `[δa, δr]`, rad), for controllers that
    /// command surfaces directly (the PID baseline); the reward and everything else are
    /// those of [`Env::step`].
    pub fn step_command(&mut self, command: [f64; 2], obs: &mut [f32]) -> StepOutcome {
        let dt = self.dt_s();
        let x = *self.model_state();
        let u = match self.axis {
            Axis::Lon => Vector2::new(command[0], self.speed.update(-x[0], dt)),
            Axis::Lat => Vector2::new(command[0], command[1]),
        };
        let l = self.limits();
        let beyond = (0..2).any(|i| command[i].abs() > l[i] * (1.0 + 1e-9));
        self.command = command;
        self.plant.step(u);
        self.steps += 1;
        let t = self.time_s();
        self.integrate_position(dt);

        let prev_ref = self.reference;
        self.reference = self.profile.at(t);
        let m = self.measured();
        let robust = self.config.robust_terms;
        self.robust_terms = match (robust, self.axis) {
            (false, _) => RobustTerms::default(),
            (true, Axis::Lon) => RobustTerms::lon(
                &self.config.robust,
                self.reference.altitude_m - prev_ref.altitude_m,
                m[0] - self.prev_meas[0],
                dt,
            ),
            (true, Axis::Lat) => RobustTerms::lat(
                &self.config.robust,
                wrap_pi(self.reference.psi_rad - prev_ref.psi_rad),
                wrap_pi(m[0] - self.prev_meas[0]),
                self.reference.phi_rad - prev_ref.phi_rad,
                m[1] - self.prev_meas[1],
                dt,
            ),
        };
        self.prev_meas = m;
        let e = self.errors();
        let x = *self.model_state();
        let rt = &self.robust_terms;
        self.terms = match self.axis {
            Axis::Lon => self.config.reward.lon(e[0], rt.eta_a, x[2], beyond),
            Axis::Lat => self.config.reward.lat(e[1], e[0], rt.eta_b, rt.eta_a, x[1], x[2], beyond),
        };
        let c = &self.config;
        let fault_s = c.faults.time_s;
        let late = fault_s + c.late_after_s;
        match self.axis {
            Axis::Lon => self.stats[0].push(e[0], t, fault_s, late, c.recovery_band_altitude_m),
            Axis::Lat => {
                self.stats[0].push(e[0].to_degrees(), t, fault_s, late, c.recovery_band_angle_deg);
                self.stats[1].push(e[1].to_degrees(), t, fault_s, late, c.recovery_band_bank_deg);
            }
        }
        self.update_info();
        self.write_obs(obs);
        StepOutcome {
            reward: self.terms.total() * self.config.reward.scale,
            terminated: false,
            truncated: self.steps >= self.config.episode_steps,
        }
    }

    fn integrate_position(&mut self, dt: f64) {
        let x = *self.model_state();
        match self.axis {
            Axis::Lon => self.north_m += (LON_TRIM_SPEED_M_S + x[0]) * dt,
            Axis::Lat => {
                let (s, c) = x[4].sin_cos();
                self.north_m += (LAT_TRIM_SPEED_M_S * c - x[0] * s) * dt;
                self.east_m += (LAT_TRIM_SPEED_M_S * s + x[0] * c) * dt;
            }
        }
    }

    /// The velocity (m/s) in north-east-down.
    fn velocity_ned(&self) -> [f64; 3] {
        let x = self.model_state();
        match self.axis {
            Axis::Lon => [LON_TRIM_SPEED_M_S + x[0], 0.0, -lon_climb_rate_m_s(x)],
            Axis::Lat => {
                let (s, c) = x[4].sin_cos();
                [LAT_TRIM_SPEED_M_S * c - x[0] * s, LAT_TRIM_SPEED_M_S * s + x[0] * c, 0.0]
            }
        }
    }

    /// The position (m) in north-east-down: the integrated track, and `-h` for lon.
    pub fn position_ned(&self) -> [f64; 3] {
        match self.axis {
            Axis::Lon => [self.north_m, 0.0, -lon_altitude_m(self.model_state())],
            Axis::Lat => [self.north_m, self.east_m, 0.0],
        }
    }

    /// Roll, pitch and yaw (rad) of the body: this model's angles, zero for the other's.
    pub fn attitude(&self) -> [f64; 3] {
        let x = self.model_state();
        match self.axis {
            Axis::Lon => [0.0, x[3], 0.0],
            Axis::Lat => [x[3], 0.0, x[4]],
        }
    }

    fn write_obs(&self, obs: &mut [f32]) {
        let x = self.model_state();
        let c = &self.config;
        let robust = c.robust_terms;
        let eb = eta_bound(c.robust.omega_limit);
        let e = self.errors();
        let m = self.measured();
        match self.axis {
            Axis::Lon => LonObservation {
                h_ref: self.reference.altitude_m,
                h: m[0],
                q: x[2],
                e_h: e[0],
                eta_e: self.robust_terms.eta_a,
                theta: x[3],
                climb: lon_climb_rate_m_s(x),
                climb_ref: self.reference.climb_rate_m_s,
            }
            .write(&c.observation, robust, eb, obs),
            Axis::Lat => LatObservation {
                psi_ref: self.reference.psi_rad,
                phi_ref: self.reference.phi_rad,
                psi: m[0],
                phi: m[1],
                p: x[1],
                r: x[2],
                e_psi: e[0],
                e_phi: e[1],
                eta_a: self.robust_terms.eta_b,
                eta_r: self.robust_terms.eta_a,
                beta: lat_sideslip_rad(x),
            }
            .write(&c.observation, robust, eb, c.robust.eta_a_bound(), obs),
        }
    }

    /// The figures of the episode so far: `[h]` for lon, `[ψ, φ]` (deg) for lat.
    pub fn figures(&self) -> Vec<ChannelFigures> {
        let n = match self.axis {
            Axis::Lon => 1,
            Axis::Lat => 2,
        };
        self.stats[..n].iter().map(|s| s.figures(self.config.faults.time_s, self.dt_s())).collect()
    }
}

impl Env for FtcEnv {
    fn observation_space(&self) -> Space {
        let n = match self.axis {
            Axis::Lon => LonObservation::dim(self.config.robust_terms, &self.config.observation),
            Axis::Lat => LatObservation::dim(self.config.robust_terms),
        };
        Space::uniform_box(n, -1.0, 1.0)
    }

    fn action_space(&self) -> Space {
        match self.axis {
            Axis::Lon => Space::uniform_box(1, -1.0, 1.0),
            Axis::Lat => Space::uniform_box(2, -1.0, 1.0),
        }
    }

    /// `options.state`, when given, is the model state to start from (5 values: lon
    /// `[Δu, w, q, Δθ, ΔH]`, lat `[v, p, r, φ, ψ]`); references and faults still come from the
    /// generator and the configuration.
    fn reset(&mut self, seed: Option<u64>, options: &ResetOptions, obs: &mut [f32]) -> Result<()> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        let x0 = match &options.state {
            Some(st) if st.len() == 5 && st.iter().all(|v| v.is_finite()) => SVector::from_column_slice(st),
            Some(st) => {
                return Err(RlError::InvalidState(format!(
                    "{} takes the model state (5 finite values), got {st:?}",
                    self.axis.task()
                )));
            }
            None => SVector::zeros(),
        };
        self.profile = match self.config.reference.profile {
            ProfileKind::Random => Profile::random(&self.config.reference, self.config.duration_s(), &mut self.rng),
            ProfileKind::Evaluation => Profile::evaluation(),
        };
        let rng = &mut self.rng;
        self.fault = self.config.faults.for_episode(self.episodes, || rng.random_range(0.0..1.0));
        self.episodes += 1;
        let faults = self.config.faults.faults(self.fault);
        self.plant.reset(&faults, x0)?;
        self.speed.reset();
        self.steps = 0;
        self.reference = self.profile.at(0.0);
        self.prev_meas = self.measured();
        self.robust_terms = RobustTerms::default();
        self.terms = RewardTerms::default();
        self.command = [0.0; 2];
        self.stats = [ChannelStats::default(); 2];
        self.north_m = 0.0;
        self.east_m = 0.0;
        self.update_info();
        self.write_obs(obs);
        Ok(())
    }

    /// The command is held for `action_repeat` steps of the model; the reward is their
    /// mean, so its scale does not depend on the repeat.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome {
        let command = self.command_of(action);
        let mut sum = 0.0;
        let mut n = 0.0;
        loop {
            let out = self.step_command(command, obs);
            sum += out.reward;
            n += 1.0;
            if out.terminated || out.truncated || n >= f64::from(self.config.action_repeat) {
                return StepOutcome { reward: sum / n, ..out };
            }
        }
    }

    fn state(&self) -> Vec<f64> {
        self.model_state().iter().copied().collect()
    }

    fn info(&self) -> &[(&'static str, f64)] {
        &self.info
    }

    fn episode_metric_names(&self) -> Vec<&'static str> {
        match self.axis {
            Axis::Lon => LON_METRICS.to_vec(),
            Axis::Lat => LAT_METRICS.to_vec(),
        }
    }

    fn episode_info(&self) -> EpisodeInfo {
        let figs = self.figures();
        let metrics = figs
            .iter()
            .flat_map(|f| {
                [f.rmse, f.max_error, f.rmse_late, f.recovery_s, f64::from(u8::from(f.recovered)), f.max_transient]
            })
            .collect();
        EpisodeInfo { success: Some(figs.iter().all(|f| f.recovered)), metrics }
    }

    fn geometry(&self) -> Geometry {
        let mut g = Geometry::default();
        let dt = self.dt_s();
        let n = self.config.episode_steps;
        let every = (1.0 / dt).round().max(1.0) as u32;
        let mut points = Vec::new();
        let (mut north, mut east) = (0.0, 0.0);
        for k in 0..=n {
            let r = self.profile.at(f64::from(k) * dt);
            if k % every == 0 || k == n {
                points.push(match self.axis {
                    Axis::Lon => ned_to_enu([f64::from(k) * dt * LON_TRIM_SPEED_M_S, 0.0, -r.altitude_m]),
                    Axis::Lat => ned_to_enu([north, east, 0.0]),
                });
            }
            let (s, c) = r.psi_rad.sin_cos();
            north += LAT_TRIM_SPEED_M_S * c * dt;
            east += LAT_TRIM_SPEED_M_S * s * dt;
        }
        g.push("reference", Shape::Path { points, closed: false }, BodyKind::Target.color());
        g
    }

    fn telemetry(&self, frame: &mut Frame) {
        frame.sim_time = Some(self.time_s());
        let [phi, theta, psi] = self.attitude();
        frame.bodies.push(
            Body::new("uav", BodyKind::Uav, ned_to_enu(self.position_ned()), 1.0)
                .with_ned_attitude(phi, theta, psi)
                .with_velocity(ned_to_enu(self.velocity_ned()))
                .with_half_size([20.0, 15.0, 4.0]),
        );
        frame.scalars_from(self.info());
    }

    /// Each controlled state against its reference (Figs. 5.3-5.6), the surface commands
    /// beside the surfaces' positions, the robust terms' estimates η (5.19-5.23), whether
    /// the fault is active, and the reward terms.
    fn layout(&self) -> Layout {
        let reward = ["reward_error", "reward_rate", "reward_eta", "reward_bonus", "reward_penalty"];
        match self.axis {
            Axis::Lon => Layout::new([
                Plot::new("altitude", "m", ["h_m", "h_ref_m"]),
                Plot::new("pitch", "rad", ["theta_rad"]),
                Plot::new("elevator", "rad", ["elevator_cmd_rad", "elevator_rad"]),
                Plot::new("throttle", "", ["throttle"]),
                Plot::new("robust term η", "", ["eta_e"]),
                Plot::new("fault active (0 or 1)", "", ["fault_active"]),
                Plot::new("reward terms", "", reward),
            ]),
            Axis::Lat => Layout::new([
                Plot::new("heading", "rad", ["psi_rad", "psi_ref_rad"]),
                Plot::new("bank", "rad", ["phi_rad", "phi_ref_rad"]),
                Plot::new("aileron", "rad", ["aileron_cmd_rad", "aileron_rad"]),
                Plot::new("rudder", "rad", ["rudder_cmd_rad", "rudder_rad"]),
                Plot::new("robust terms η", "", ["eta_a", "eta_r"]),
                Plot::new("fault active (0 or 1)", "", ["fault_active"]),
                Plot::new("reward terms", "", reward),
            ]),
        }
    }

    fn physical_action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let l = self.limits();
        let n = self.action_space().dim();
        let hi: Vec<f32> = (0..n).map(|i| (self.config.command_range * l[i]) as f32).collect();
        (hi.iter().map(|v| -v).collect(), hi)
    }
}

#[cfg(test)]
mod tests;
