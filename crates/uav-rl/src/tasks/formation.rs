//! Formation control of five fixed-wing UAVs (section 4.2): one leader on a trajectory and
//! four followers (UAV #2 to #5) that hold the triangle of Fig. 4.10, each commanding its
//! body accelerations (4.38) through one shared policy.
//!
//! The environment is a joint one: its observation is the four followers' observations
//! (4.40) one after the other, its action their four actions, and [`Env::shared_agents`] is
//! 4, so the trainer stores one transition per follower and the policy acts on one row.
//!
//! - **Observation** (4.40), per follower, 12 values in `[-1, 1]`: the offset to the slot
//!   `d_fx, d_fy, d_fz` (slot minus follower, in the follower's heading frame, over
//!   `distance_scale_m`), the relative velocity (slot minus follower, same frame, over
//!   `speed_scale_mps`), the slot's acceleration (same frame, over the 4 m/s² action bound),
//!   the yaw and pitch relative to the leader's (over π and π/2), and `B_flag` (1 within
//!   `match_radius_m`).
//! - **Action** (4.38): `[a_xB, a_yB, a_zB]` in `[-1, 1]`, times 4 m/s² (Figs. 4.16, 4.21).
//! - **Reward** (4.41-4.47) per follower, summed over the four for the joint reward.
//!
//! Departures from the printed formulation, and why:
//!
//! - Frames: the thesis's state gives absolute `ψ_f, θ_f` and does not name the frame of
//!   `d_f, v_f, a_f`. Relative angles and heading-frame vectors make the state independent of
//!   where the formation flies and which way it points, which one shared policy needs.
//! - (4.41): `d_{t+1,f}` is read as the distance to the slot after the action (the text: "a
//!   larger value of distance reward while it is closer to the desired position"), so
//!   `r_d = -μ1 d²_{t+1} / d_par`.
//! - (4.42-4.43): `v` is the closing speed along the line of sight (the text says the reward
//!   is negative when the velocity points away from the slot, which a speed cannot say), and
//!   `r_v = μ2 sgn(V) / (|V| - 1)`: with `V = x + 1/x`, `|V| >= 2`, so the term lies in
//!   `[-1, 1]` and peaks when one step closes exactly the remaining distance. The printed
//!   `1/(V - 1)` would turn the sign of an opening follower positive. Guard: `r_v = 0` when
//!   the distance or the closing travel of a step is below 1e-6 (the ratio is 0/0 at the
//!   slot).
//! - (4.44) prints `+μ3 √(...)`, which would reward flying at an angle to the leader; the
//!   text says the term damps oscillations near the slot, so it is `-μ3 √(...)`.
//! - (4.45)'s -100 applies as printed; an episode is also cut (and the straying follower's
//!   transition ends with the same -100) when a follower is farther than
//!   `max_distance_m` from its slot: the thesis's "located too far ... will be seized
//!   immediately".
//!
//! Training leaders follow the curriculum of section 4.2.4: case 1 (a circle or a sine wave
//! whose size changes per episode), case 2 (a smooth random 2-D path), case 3 (a smooth
//! random 3-D path), `episodes_per_case` episodes each. Followers start near their slots with
//! random offsets, speeds and headings. Scenario 1 (Table 4.2, sine leader) and scenario 2
//! (Table 4.3, growing circle) are the evaluation runs.

use std::f64::consts::PI;

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use uav_dynamics::frames::{rotation_body_to_earth, wrap_pi};
use uav_dynamics::models::formation::{
    FOLLOWERS, FollowerConfig, FollowerModel, FollowerState, Formation as Slots, FormationConfig, RelativeState,
};
use uav_dynamics::trajectories::{
    Circle, CircleConfig, GrowingCircle, GrowingCircleConfig, LeaderTrajectory, RandomConfig, RandomTrajectory,
    SineConfig, SineWave, Trajectory, TrajectoryPoint,
};

use crate::env::{AgentOutcome, Env, EpisodeInfo, ResetOptions, Space, StepOutcome};
use crate::error::{Result, RlError};
use crate::telemetry::{Body, BodyKind, Frame, Geometry, Shape, ned_to_enu};

/// Observation width of one follower.
pub const OBS_DIM: usize = 12;
/// Action width of one follower.
pub const ACT_DIM: usize = 3;

/// Table 4.2: position (x, y) (m), speed (m/s), heading (rad) of Followers 1 to 4.
pub const TABLE_4_2: [([f64; 2], f64, f64); FOLLOWERS] =
    [([0.0, 2.0], 10.0, 1.0), ([1.0, 1.0], 8.0, 1.4), ([-2.0, 2.0], 12.0, 1.1), ([1.0, 0.0], 9.0, 0.9)];
/// Table 4.3: position (x, y, z) (m) and speed (m/s) of Followers 1 to 4; attitudes are 0.
pub const TABLE_4_3: [([f64; 3], f64); FOLLOWERS] =
    [([-2.0, 98.0, -1.0], 20.0), ([6.0, 96.0, 1.0], 18.0), ([-4.0, 95.0, 0.0], 23.0), ([12.0, 95.0, -2.0], 22.0)];

/// The followers of Table 4.2 (`three_d` false) or 4.3 (true) as model states.
pub fn table_followers(three_d: bool) -> [FollowerState; FOLLOWERS] {
    std::array::from_fn(|i| {
        if three_d {
            let (p, v) = TABLE_4_3[i];
            FollowerModel::state(Vector3::from(p), v, 0.0, 0.0)
        } else {
            let (p, v, psi) = TABLE_4_2[i];
            FollowerModel::state(Vector3::new(p[0], p[1], 0.0), v, psi, 0.0)
        }
    })
}

/// Largest lateral acceleration of a case-1 leader (m/s²). The thesis gives no sizes; its
/// shapes drawn freely can ask more than any follower can fly (a 40 m sine of 200 m wavelength
/// at 20 m/s needs 16 m/s², against the followers' 4), so each draw caps the leader's speed at
/// the value that keeps it within 1.5 m/s²: the outer slots of a turn need more than the
/// leader, and the followers still need room to close their errors.
pub const CASE1_MAX_LATERAL_MPS2: f64 = 1.5;

/// What the leader flies and where the followers start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum FormationScenario {
    /// The curriculum: case 1, 2, 3 in turn, `episodes_per_case` each (the default).
    #[default]
    Curriculum,
    /// Case 1 only: a circle (radius 100-300 m) or a sine wave (amplitude 10-30 m, wavelength
    /// 300-600 m), size drawn per episode, speed 12-20 m/s capped by
    /// [`CASE1_MAX_LATERAL_MPS2`].
    Case1,
    /// Case 2 only: a smooth random 2-D path.
    Case2,
    /// Case 3 only: a smooth random 3-D path.
    Case3,
    /// Scenario 1: the sine leader and the followers of Table 4.2.
    Scenario1,
    /// Scenario 2: the growing 3-D circle and the followers of Table 4.3.
    Scenario2,
}

impl FormationScenario {
    /// Every name.
    pub const NAMES: [&'static str; 6] = ["curriculum", "case-1", "case-2", "case-3", "scenario-1", "scenario-2"];

    /// The scenario called `name`.
    pub fn by_name(name: &str) -> Result<Self> {
        let all = [Self::Curriculum, Self::Case1, Self::Case2, Self::Case3, Self::Scenario1, Self::Scenario2];
        Self::NAMES.iter().position(|n| *n == name).map(|i| all[i]).ok_or_else(|| RlError::InvalidConfig {
            key: "scenario".into(),
            value: format!("{name:?}"),
            accepted: Self::NAMES.join(", "),
        })
    }
}

/// Settings of the formation task. The thesis gives the action bound, the penalty (-100),
/// the bonus (10) and the curriculum (2,000 episodes a case); the rest are documented
/// choices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FormationTaskConfig {
    /// The follower model (±4 m/s² accelerations).
    pub follower: FollowerConfig,
    /// The slots of the triangle (Fig. 4.10).
    pub formation: FormationConfig,
    /// What the leader flies. Default the curriculum.
    pub scenario: FormationScenario,
    /// Episodes of each curriculum case. Default 2,000 (section 4.2.4).
    pub episodes_per_case: u64,
    /// Time between decisions (s). Default 0.1 (`T` of eq. 4.43; 10 Hz as in section 4.1).
    pub decision_dt_s: f64,
    /// Integration steps per decision. Default 5 (RK4 at 50 Hz).
    pub substeps: usize,
    /// Episode length (s). Default 40: the followers' initial errors close in 10-20 s and the
    /// rest shows whether the formation holds.
    pub episode_s: f64,
    /// A follower farther than this from its slot (m) cuts the episode. Default 60, three
    /// times the largest slot offset.
    pub max_distance_m: f64,
    /// Largest initial offset from the slot per axis in training (m). Default 15.
    pub initial_offset_m: f64,
    /// Largest initial speed difference from the leader in training (m/s). Default 5.
    pub initial_speed_offset_mps: f64,
    /// Largest initial heading difference from the leader in training (rad). Default 0.5.
    pub initial_heading_offset_rad: f64,
    /// Scale of the position offsets in the observation (m). Default 20.
    pub distance_scale_m: f64,
    /// Scale of the relative velocities in the observation (m/s). Default 10.
    pub speed_scale_mps: f64,
    /// `μ1` of eq. 4.41. Default 1.
    pub mu_distance: f64,
    /// `d_par` of eq. 4.41 (m²). Default 100: 10 m from the slot costs 1 a step.
    pub d_par_m2: f64,
    /// `μ2` of eq. 4.42. Default 1.
    pub mu_velocity: f64,
    /// `μ3` of eq. 4.44. Default 1.
    pub mu_angle: f64,
    /// Eq. 4.45's penalty, also given when a follower strays. Default 100.
    pub penalty: f64,
    /// Eq. 4.46's bonus. Default 10.
    pub bonus: f64,
    /// "Matches the desired position" (bonus and `B_flag`): closer than this (m). Default 1.
    pub match_radius_m: f64,
    /// The formation is reached when every follower is within this of its slot (m).
    /// Default 2.
    pub formed_radius_m: f64,
    /// A successful episode is not cut and keeps each follower's mean error over its last
    /// quarter below this (m). Default 3.
    pub success_steady_m: f64,
}

impl Default for FormationTaskConfig {
    fn default() -> Self {
        Self {
            follower: FollowerConfig::default(),
            formation: FormationConfig::default(),
            scenario: FormationScenario::Curriculum,
            episodes_per_case: 2_000,
            decision_dt_s: 0.1,
            substeps: 5,
            episode_s: 40.0,
            max_distance_m: 60.0,
            initial_offset_m: 15.0,
            initial_speed_offset_mps: 5.0,
            initial_heading_offset_rad: 0.5,
            distance_scale_m: 20.0,
            speed_scale_mps: 10.0,
            mu_distance: 1.0,
            d_par_m2: 100.0,
            mu_velocity: 1.0,
            mu_angle: 1.0,
            penalty: 100.0,
            bonus: 10.0,
            match_radius_m: 1.0,
            formed_radius_m: 2.0,
            success_steady_m: 3.0,
        }
    }
}

impl FormationTaskConfig {
    /// Checks every value, naming the key at fault.
    pub fn validate(&self) -> Result<()> {
        self.follower.validate()?;
        self.formation.validate()?;
        let bad = |key: &str, v: String, accepted: &str| {
            Err(RlError::InvalidConfig { key: key.into(), value: v, accepted: accepted.into() })
        };
        if self.episodes_per_case == 0 {
            return bad("episodes_per_case", "0".into(), "an integer >= 1");
        }
        if self.substeps == 0 {
            return bad("substeps", "0".into(), "an integer >= 1");
        }
        for (key, v) in [
            ("decision_dt_s", self.decision_dt_s),
            ("episode_s", self.episode_s),
            ("max_distance_m", self.max_distance_m),
            ("distance_scale_m", self.distance_scale_m),
            ("speed_scale_mps", self.speed_scale_mps),
            ("d_par_m2", self.d_par_m2),
            ("match_radius_m", self.match_radius_m),
            ("formed_radius_m", self.formed_radius_m),
            ("success_steady_m", self.success_steady_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(key, v.to_string(), "a finite number > 0");
            }
        }
        for (key, v) in [
            ("initial_offset_m", self.initial_offset_m),
            ("initial_speed_offset_mps", self.initial_speed_offset_mps),
            ("initial_heading_offset_rad", self.initial_heading_offset_rad),
            ("mu_distance", self.mu_distance),
            ("mu_velocity", self.mu_velocity),
            ("mu_angle", self.mu_angle),
            ("penalty", self.penalty),
            ("bonus", self.bonus),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(key, v.to_string(), "a finite number >= 0");
            }
        }
        let reach = self.formation.offsets_m.iter().map(|o| Vector3::from(*o).norm()).fold(0.0, f64::max);
        if self.initial_offset_m * 3f64.sqrt() >= self.max_distance_m {
            return bad(
                "initial_offset_m",
                self.initial_offset_m.to_string(),
                "small enough that a follower starts inside max_distance_m",
            );
        }
        if reach > 1e4 {
            return bad("formation.offsets_m", format!("{reach} m from the leader"), "slots within 10 km");
        }
        Ok(())
    }
}

/// The leader's trajectory, serialised as the case and the seed it was drawn from.
#[derive(Debug, Clone, PartialEq)]
struct Leader {
    case: FormationScenario,
    seed: u64,
    path: LeaderTrajectory,
}

impl Leader {
    fn draw(case: FormationScenario, seed: u64) -> Result<Self> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let path = match case {
            FormationScenario::Case1 => {
                // The speed is capped so that the leader's lateral acceleration stays within
                // CASE1_MAX_LATERAL_MPS2 (see its documentation).
                let speed: f64 = rng.random_range(12.0..20.0);
                let heading = rng.random_range(-PI..PI);
                if rng.random::<bool>() {
                    let radius: f64 = rng.random_range(100.0..300.0);
                    LeaderTrajectory::Circle(Circle::new(&CircleConfig {
                        start_m: [0.0; 3],
                        heading_rad: heading,
                        speed_mps: speed.min((CASE1_MAX_LATERAL_MPS2 * radius).sqrt()),
                        radius_m: radius,
                        turn_right: rng.random(),
                    })?)
                } else {
                    let amplitude: f64 = rng.random_range(10.0..30.0);
                    let wavelength: f64 = rng.random_range(300.0..600.0);
                    let k = 2.0 * PI / wavelength;
                    LeaderTrajectory::Sine(SineWave::new(&SineConfig {
                        start_m: [0.0; 3],
                        heading_rad: heading,
                        speed_mps: speed.min((CASE1_MAX_LATERAL_MPS2 / (amplitude * k * k)).sqrt()),
                        amplitude_m: amplitude,
                        wavelength_m: wavelength,
                    })?)
                }
            }
            FormationScenario::Case2 | FormationScenario::Case3 => {
                let base =
                    if case == FormationScenario::Case2 { RandomConfig::planar() } else { RandomConfig::spatial() };
                let cfg = RandomConfig {
                    start_m: [0.0; 3],
                    heading_rad: rng.random_range(-PI..PI),
                    speed_mps: rng.random_range(12.0..26.0),
                    ..base
                };
                LeaderTrajectory::Random(RandomTrajectory::from_rng(&cfg, &mut rng)?)
            }
            FormationScenario::Scenario1 => LeaderTrajectory::Sine(SineWave::new(&SineConfig::default())?),
            FormationScenario::Scenario2 => {
                LeaderTrajectory::GrowingCircle(GrowingCircle::new(&GrowingCircleConfig::default())?)
            }
            FormationScenario::Curriculum => return Err(RlError::Internal("the curriculum picks a case".into())),
        };
        Ok(Self { case, seed, path })
    }
}

impl Serialize for Leader {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        (self.case, self.seed).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Leader {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let (case, seed) = <(FormationScenario, u64)>::deserialize(d)?;
        Leader::draw(case, seed).map_err(serde::de::Error::custom)
    }
}

/// Names of [`FormationEnv::info`]'s scalars: per follower its distance to the slot, its
/// three actions (m/s²) and its position, then the leader's position.
pub fn info_names() -> Vec<&'static str> {
    const PER: [[&str; 7]; FOLLOWERS] = [
        ["f1_err_m", "f1_ax_mps2", "f1_ay_mps2", "f1_az_mps2", "f1_x_m", "f1_y_m", "f1_z_m"],
        ["f2_err_m", "f2_ax_mps2", "f2_ay_mps2", "f2_az_mps2", "f2_x_m", "f2_y_m", "f2_z_m"],
        ["f3_err_m", "f3_ax_mps2", "f3_ay_mps2", "f3_az_mps2", "f3_x_m", "f3_y_m", "f3_z_m"],
        ["f4_err_m", "f4_ax_mps2", "f4_ay_mps2", "f4_az_mps2", "f4_x_m", "f4_y_m", "f4_z_m"],
    ];
    let mut v: Vec<&'static str> = PER.iter().flatten().copied().collect();
    v.extend(["leader_x_m", "leader_y_m", "leader_z_m", "t_s"]);
    v
}

/// The formation environment.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FormationEnv {
    config: FormationTaskConfig,
    rng: ChaCha8Rng,
    leader: Leader,
    followers: [[f64; 6]; FOLLOWERS],
    last_action: [[f64; 3]; FOLLOWERS],
    step: u64,
    max_steps: u64,
    episodes: u64,
    /// Per follower: sum of distances over the last quarter, sum of |a| (m/s²), the
    /// decisions counted in the last quarter.
    steady_sum: [f64; FOLLOWERS],
    effort_sum: [f64; FOLLOWERS],
    steady_n: u64,
    formed_at_s: Option<f64>,
    cut: bool,
    #[serde(skip)]
    outcomes: [AgentOutcome; FOLLOWERS],
    #[serde(skip)]
    info: Vec<(&'static str, f64)>,
}

impl FormationEnv {
    /// A task with `config`, its generator seeded with `seed`.
    pub fn new(config: FormationTaskConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let max_steps = (config.episode_s / config.decision_dt_s).round().max(1.0) as u64;
        Ok(Self {
            leader: Leader::draw(FormationScenario::Scenario1, 0)?,
            rng: ChaCha8Rng::seed_from_u64(seed),
            followers: [[0.0; 6]; FOLLOWERS],
            last_action: [[0.0; 3]; FOLLOWERS],
            step: 0,
            max_steps,
            episodes: 0,
            steady_sum: [0.0; FOLLOWERS],
            effort_sum: [0.0; FOLLOWERS],
            steady_n: 0,
            formed_at_s: None,
            cut: false,
            outcomes: [AgentOutcome::default(); FOLLOWERS],
            info: Vec::new(),
            config,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FormationTaskConfig {
        &self.config
    }

    /// The leader case of the current episode.
    pub fn case(&self) -> FormationScenario {
        self.leader.case
    }

    fn model(&self) -> FollowerModel {
        FollowerModel::new(self.config.follower).expect("validated")
    }

    fn slots(&self) -> Slots {
        Slots::new(self.config.formation).expect("validated")
    }

    fn time_s(&self) -> f64 {
        self.step as f64 * self.config.decision_dt_s
    }

    fn leader_point(&self) -> TrajectoryPoint {
        self.leader.path.sample(self.time_s())
    }

    fn relative(&self, i: usize, leader: &TrajectoryPoint) -> RelativeState {
        let slot = self.slots().slot(i, leader);
        RelativeState::new(&slot, &FollowerState::from(self.followers[i]))
    }

    fn write_obs(&self, obs: &mut [f32]) {
        let c = &self.config;
        let lp = self.leader_point();
        let slots = self.slots();
        for i in 0..FOLLOWERS {
            let x = FollowerState::from(self.followers[i]);
            let slot = slots.slot(i, &lp);
            let rel = RelativeState::new(&slot, &x);
            // The heading frame of the follower: yaw only, so vertical stays vertical.
            let to_body = rotation_body_to_earth(0.0, 0.0, x[4]).transpose();
            let d = to_body * rel.offset_m / c.distance_scale_m;
            let v = to_body * rel.offset_rate_mps / c.speed_scale_mps;
            let a = to_body * slot.acceleration / c.follower.max_accel_mps2;
            let o = &mut obs[i * OBS_DIM..(i + 1) * OBS_DIM];
            for (k, val) in [d.x, d.y, d.z, v.x, v.y, v.z, a.x, a.y, a.z].iter().enumerate() {
                o[k] = val.clamp(-1.0, 1.0) as f32;
            }
            o[9] = (wrap_pi(x[4] - lp.heading()) / PI) as f32;
            o[10] = ((x[5] - lp.pitch()) / (0.5 * PI)).clamp(-1.0, 1.0) as f32;
            o[11] = if rel.distance_m < c.match_radius_m { 1.0 } else { 0.0 };
        }
    }

    fn fill_info(&mut self) {
        let lp = self.leader_point();
        let mut values = Vec::with_capacity(FOLLOWERS * 7 + 4);
        for i in 0..FOLLOWERS {
            values.push(self.relative(i, &lp).distance_m);
            values.extend_from_slice(&self.last_action[i]);
            values.extend_from_slice(&self.followers[i][..3]);
        }
        values.extend([lp.position.x, lp.position.y, lp.position.z, self.time_s()]);
        self.info = info_names().into_iter().zip(values).collect();
    }

    /// The leader case of the next training episode.
    fn next_case(&self) -> FormationScenario {
        match self.config.scenario {
            FormationScenario::Curriculum => match self.episodes / self.config.episodes_per_case {
                0 => FormationScenario::Case1,
                1 => FormationScenario::Case2,
                _ => FormationScenario::Case3,
            },
            other => other,
        }
    }
}

impl Env for FormationEnv {
    fn observation_space(&self) -> Space {
        let mut low = vec![-1.0; OBS_DIM * FOLLOWERS];
        for i in 0..FOLLOWERS {
            low[i * OBS_DIM + 11] = 0.0;
        }
        Space::Box { low, high: vec![1.0; OBS_DIM * FOLLOWERS] }
    }

    fn action_space(&self) -> Space {
        Space::uniform_box(ACT_DIM * FOLLOWERS, -1.0, 1.0)
    }

    fn shared_agents(&self) -> usize {
        FOLLOWERS
    }

    fn agent_outcomes(&self) -> &[AgentOutcome] {
        &self.outcomes
    }

    /// `options.state`, when given, is the four followers' `[x, y, z, v, ψ, θ]` (m, m, m
    /// with z down, m/s, rad, rad), 24 values; the leader still comes from the scenario.
    fn reset(&mut self, seed: Option<u64>, options: &ResetOptions, obs: &mut [f32]) -> Result<()> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        if let Some(st) = &options.state
            && (st.len() != 6 * FOLLOWERS || !st.iter().all(|v| v.is_finite()))
        {
            return Err(RlError::InvalidState(format!(
                "Formation takes 4 followers x [x_m, y_m, z_m, v_mps, psi_rad, theta_rad] (24 finite values), got {} values",
                st.len()
            )));
        }
        let case = self.next_case();
        self.episodes += 1;
        self.leader = Leader::draw(case, self.rng.random())?;
        self.step = 0;
        let lp = self.leader_point();
        let c = self.config.clone();
        self.followers = match (&options.state, case) {
            (Some(st), _) => std::array::from_fn(|i| std::array::from_fn(|k| st[6 * i + k])),
            (None, FormationScenario::Scenario1) => table_followers(false).map(|x| x.into()),
            (None, FormationScenario::Scenario2) => table_followers(true).map(|x| x.into()),
            (None, _) => {
                let slots = self.slots().slots(&lp);
                let vertical = if case == FormationScenario::Case3 { 1.0 } else { 0.0 };
                std::array::from_fn(|i| {
                    let r = &mut self.rng;
                    let mut off = |scale: f64| r.random_range(-1.0..=1.0) * scale;
                    let p = slots[i].position
                        + Vector3::new(
                            off(c.initial_offset_m),
                            off(c.initial_offset_m),
                            off(c.initial_offset_m * vertical),
                        );
                    let speed = (lp.speed() + off(c.initial_speed_offset_mps))
                        .clamp(c.follower.min_speed_mps, c.follower.max_speed_mps);
                    let heading = wrap_pi(lp.heading() + off(c.initial_heading_offset_rad));
                    FollowerModel::state(p, speed, heading, 0.0).into()
                })
            }
        };
        self.last_action = [[0.0; 3]; FOLLOWERS];
        self.steady_sum = [0.0; FOLLOWERS];
        self.effort_sum = [0.0; FOLLOWERS];
        self.steady_n = 0;
        self.formed_at_s = None;
        self.cut = false;
        self.outcomes = [AgentOutcome::default(); FOLLOWERS];
        self.fill_info();
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome {
        let c = self.config.clone();
        let model = self.model();
        let lp0 = self.leader_point();
        let before: [RelativeState; FOLLOWERS] = std::array::from_fn(|i| self.relative(i, &lp0));
        let h = c.decision_dt_s / c.substeps as f64;
        for i in 0..FOLLOWERS {
            let a = Vector3::new(
                f64::from(action[3 * i]).clamp(-1.0, 1.0),
                f64::from(action[3 * i + 1]).clamp(-1.0, 1.0),
                f64::from(action[3 * i + 2]).clamp(-1.0, 1.0),
            ) * c.follower.max_accel_mps2;
            let mut x = FollowerState::from(self.followers[i]);
            for _ in 0..c.substeps {
                x = model.step(&x, &a, h);
            }
            self.followers[i] = x.into();
            self.last_action[i] = [a.x, a.y, a.z];
            self.effort_sum[i] += a.norm();
        }
        self.step += 1;
        let lp = self.leader_point();
        let steady = self.step * 4 > self.max_steps * 3;
        if steady {
            self.steady_n += 1;
        }
        let (mut total, mut any_cut) = (0.0, false);
        let mut all_formed = true;
        for (i, prev) in before.iter().enumerate() {
            let rel = self.relative(i, &lp);
            let d = rel.distance_m;
            let r_d = -c.mu_distance * d * d / c.d_par_m2;
            // Closing speed along the line of sight, averaged over the step.
            let closing = -0.5 * (prev.distance_rate_mps + rel.distance_rate_mps);
            let travel = closing * c.decision_dt_s;
            let r_v = if prev.distance_m < 1e-6 || travel.abs() < 1e-6 {
                0.0
            } else {
                let x = prev.distance_m / travel;
                let big_v = x + 1.0 / x;
                c.mu_velocity * big_v.signum() / (big_v.abs() - 1.0)
            };
            let dpsi = wrap_pi(rel.heading_rad - lp.heading());
            let dtheta = rel.pitch_rad - lp.pitch();
            let r_a = -c.mu_angle * (dpsi * dpsi + dtheta * dtheta).sqrt();
            let turn = wrap_pi(rel.heading_rad - prev.heading_rad).abs();
            let pitch_change = (rel.pitch_rad - prev.pitch_rad).abs();
            let mut r_p = if turn >= PI / 6.0 || pitch_change >= PI / 6.0 { -c.penalty } else { 0.0 };
            let r_b = if d < c.match_radius_m { c.bonus } else { 0.0 };
            let strayed = d > c.max_distance_m;
            if strayed {
                r_p -= c.penalty;
                any_cut = true;
            }
            all_formed &= d < c.formed_radius_m;
            if steady {
                self.steady_sum[i] += d;
            }
            let reward = r_d + r_v + r_a + r_p + r_b;
            self.outcomes[i] = AgentOutcome { reward, terminated: strayed };
            total += reward;
        }
        if all_formed && self.formed_at_s.is_none() {
            self.formed_at_s = Some(self.time_s());
        }
        self.cut = any_cut;
        self.fill_info();
        self.write_obs(obs);
        StepOutcome { reward: total, terminated: any_cut, truncated: !any_cut && self.step >= self.max_steps }
    }

    fn state(&self) -> Vec<f64> {
        self.followers.iter().flatten().copied().collect()
    }

    fn info(&self) -> &[(&'static str, f64)] {
        &self.info
    }

    /// The leader's whole path over the episode, sampled every second.
    fn geometry(&self) -> Geometry {
        let mut g = Geometry::default();
        let n = self.config.episode_s.ceil().max(1.0) as usize;
        let points = (0..=n).map(|k| ned_to_enu(self.leader.path.sample(k as f64).position.into())).collect::<Vec<_>>();
        g.push("leader_path", Shape::Path { points, closed: false }, [255, 140, 0, 160]);
        g
    }

    /// The leader, the four followers (attitude from the heading and pitch of their
    /// velocity) and the four slots they are to hold; the info scalars.
    fn telemetry(&self, frame: &mut Frame) {
        const NAMES: [&str; FOLLOWERS] = ["follower_1", "follower_2", "follower_3", "follower_4"];
        const SLOTS: [&str; FOLLOWERS] = ["slot_1", "slot_2", "slot_3", "slot_4"];
        let lp = self.leader_point();
        frame.sim_time = Some(self.time_s());
        frame.bodies.push(
            Body::new("leader", BodyKind::Leader, ned_to_enu(lp.position.into()), 1.5)
                .with_half_size([2.0, 2.0, 0.4])
                .with_ned_attitude(0.0, lp.pitch(), lp.heading())
                .with_velocity(ned_to_enu(lp.velocity.into())),
        );
        let slots = self.slots();
        for i in 0..FOLLOWERS {
            let x = self.followers[i];
            let (v, psi, theta) = (x[3], x[4], x[5]);
            let vel = [v * theta.cos() * psi.cos(), v * theta.cos() * psi.sin(), -v * theta.sin()];
            frame.bodies.push(
                Body::new(NAMES[i], BodyKind::Uav, ned_to_enu([x[0], x[1], x[2]]), 1.5)
                    .with_half_size([2.0, 2.0, 0.4])
                    .with_ned_attitude(0.0, theta, psi)
                    .with_velocity(ned_to_enu(vel)),
            );
            let slot = slots.slot(i, &lp);
            frame.bodies.push(
                Body::new(SLOTS[i], BodyKind::Target, ned_to_enu(slot.position.into()), 0.5)
                    .with_velocity(ned_to_enu(slot.velocity.into())),
            );
        }
        frame.scalars_from(&self.info);
    }

    fn episode_metric_names(&self) -> Vec<&'static str> {
        vec![
            "steady_error_m",
            "f1_steady_error_m",
            "f2_steady_error_m",
            "f3_steady_error_m",
            "f4_steady_error_m",
            "time_to_formation_s",
            "mean_accel_mps2",
            "case",
        ]
    }

    fn episode_info(&self) -> EpisodeInfo {
        let per: [f64; FOLLOWERS] =
            std::array::from_fn(
                |i| {
                    if self.steady_n == 0 { f64::NAN } else { self.steady_sum[i] / self.steady_n as f64 }
                },
            );
        let mean = per.iter().sum::<f64>() / FOLLOWERS as f64;
        let effort = self.effort_sum.iter().sum::<f64>() / (FOLLOWERS as f64 * self.step.max(1) as f64);
        let case = match self.leader.case {
            FormationScenario::Case1 => 1.0,
            FormationScenario::Case2 => 2.0,
            FormationScenario::Case3 => 3.0,
            FormationScenario::Scenario1 => 11.0,
            FormationScenario::Scenario2 => 12.0,
            FormationScenario::Curriculum => 0.0,
        };
        let success = !self.cut && per.iter().all(|e| *e <= self.config.success_steady_m);
        let mut metrics = vec![mean];
        metrics.extend(per);
        metrics.extend([self.formed_at_s.unwrap_or(f64::NAN), effort, case]);
        EpisodeInfo { success: Some(success), metrics }
    }

    fn physical_action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let m = self.config.follower.max_accel_mps2 as f32;
        (vec![-m; ACT_DIM * FOLLOWERS], vec![m; ACT_DIM * FOLLOWERS])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use uav_dynamics::frames::rotation_body_to_earth;

    /// The classic PD law of `uav sim formation`, through the observation's units.
    fn pd(env: &FormationEnv, action: &mut [f32]) {
        let lp = env.leader_point();
        for i in 0..FOLLOWERS {
            let slot = env.slots().slot(i, &lp);
            let x = FollowerState::from(env.followers[i]);
            let rel = RelativeState::new(&slot, &x);
            let a_i = slot.acceleration + rel.offset_m * 0.25 + rel.offset_rate_mps * 1.0;
            let a_b = rotation_body_to_earth(0.0, x[5], x[4]).transpose() * a_i / 4.0;
            for k in 0..3 {
                action[3 * i + k] = a_b[k].clamp(-1.0, 1.0) as f32;
            }
        }
    }

    fn fly(env: &mut FormationEnv, seed: u64, controlled: bool) -> (f64, EpisodeInfo) {
        let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
        let mut action = vec![0.0f32; ACT_DIM * FOLLOWERS];
        env.reset(Some(seed), &ResetOptions::default(), &mut obs).unwrap();
        let mut ret = 0.0;
        loop {
            if controlled {
                pd(env, &mut action);
            }
            let out = env.step(&action, &mut obs);
            let per: f64 = env.agent_outcomes().iter().map(|o| o.reward).sum();
            assert!((per - out.reward).abs() < 1e-9);
            assert!(obs.iter().all(|v| (-1.0..=1.0).contains(v)));
            ret += out.reward;
            if out.done() {
                return (ret, env.episode_info());
            }
        }
    }

    #[test]
    fn a_pd_law_holds_the_formation_in_every_case_and_scenario() {
        for scenario in [
            FormationScenario::Case1,
            FormationScenario::Case2,
            FormationScenario::Case3,
            FormationScenario::Scenario1,
            FormationScenario::Scenario2,
        ] {
            let mut env = FormationEnv::new(FormationTaskConfig { scenario, ..Default::default() }, 0).unwrap();
            for seed in 0..3 {
                let (ret, info) = fly(&mut env, seed, true);
                assert_eq!(info.success, Some(true), "{scenario:?} seed {seed}: {info:?}");
                assert!(info.metrics[5] < 30.0, "{scenario:?}: formed at {}", info.metrics[5]);
                let (ret0, info0) = fly(&mut env, seed, false);
                assert!(ret > ret0, "{scenario:?}: {ret} vs uncontrolled {ret0} ({info0:?})");
            }
        }
    }

    #[test]
    fn the_curriculum_moves_through_the_cases() {
        let cfg = FormationTaskConfig { episodes_per_case: 2, episode_s: 0.5, ..Default::default() };
        let mut env = FormationEnv::new(cfg, 0).unwrap();
        let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
        let mut seen = Vec::new();
        for _ in 0..7 {
            env.reset(None, &ResetOptions::default(), &mut obs).unwrap();
            seen.push(env.case());
        }
        use FormationScenario::*;
        assert_eq!(seen, vec![Case1, Case1, Case2, Case2, Case3, Case3, Case3]);
    }

    #[test]
    fn straying_cuts_the_episode_for_the_straying_follower() {
        let mut env = FormationEnv::new(FormationTaskConfig::default(), 0).unwrap();
        let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
        env.reset(Some(1), &ResetOptions::default(), &mut obs).unwrap();
        let mut action = vec![0.0f32; ACT_DIM * FOLLOWERS];
        action[0] = -1.0; // follower 1 brakes hard and falls behind
        for _ in 0..1000 {
            let out = env.step(&action, &mut obs);
            if out.done() {
                assert!(out.terminated, "{out:?}");
                assert!(env.agent_outcomes()[0].terminated);
                assert!(env.agent_outcomes()[0].reward <= -100.0);
                assert_eq!(env.episode_info().success, Some(false));
                return;
            }
        }
        panic!("the braking follower never strayed");
    }

    #[test]
    fn exact_reset_and_checkpoint_round_trip() {
        let mut env =
            FormationEnv::new(FormationTaskConfig { scenario: FormationScenario::Case2, ..Default::default() }, 0)
                .unwrap();
        let mut obs = vec![0.0f32; OBS_DIM * FOLLOWERS];
        let st: Vec<f64> = (0..24).map(|k| if k % 6 == 3 { 15.0 } else { k as f64 * 0.1 }).collect();
        env.reset(Some(3), &ResetOptions { state: Some(st.clone()) }, &mut obs).unwrap();
        assert_eq!(env.state(), st);
        let action = vec![0.3f32; ACT_DIM * FOLLOWERS];
        for _ in 0..10 {
            env.step(&action, &mut obs);
        }
        let mut back: FormationEnv = postcard::from_bytes(&postcard::to_allocvec(&env).unwrap()).unwrap();
        let (mut o1, mut o2) = (obs.clone(), obs.clone());
        for _ in 0..20 {
            let a = env.step(&action, &mut o1);
            let b = back.step(&action, &mut o2);
            assert_eq!(a.reward.to_bits(), b.reward.to_bits());
        }
        assert_eq!(o1, o2);
        let e = env.reset(None, &ResetOptions { state: Some(vec![0.0; 5]) }, &mut obs).unwrap_err().to_string();
        assert!(e.contains("24 finite values"), "{e}");
    }
}
