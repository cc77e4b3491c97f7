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
//!   `flag_radius_m`, by default `match_radius_m`).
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

pub mod baseline;
pub mod config;
mod leader;
pub mod task;

use std::f64::consts::PI;

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use uav_dynamics::frames::{rotation_body_to_earth, wrap_pi};
use uav_dynamics::models::formation::{FOLLOWERS, FollowerModel, FollowerState, Formation as Slots, RelativeState};
use uav_dynamics::trajectories::{Trajectory, TrajectoryPoint};

use crate::env::{AgentOutcome, Env, EpisodeInfo, ResetOptions, Space, StepOutcome};
use crate::error::{Result, RlError};
use crate::layout::{Layout, Plot};
use crate::telemetry::{Body, BodyKind, Frame, Geometry, Shape, ned_to_enu};

pub use config::{
    CASE1_MAX_LATERAL_MPS2, FormationScenario, FormationTaskConfig, TABLE_4_2, TABLE_4_3, table_followers,
};
use leader::Leader;

/// Observation width of one follower.
pub const OBS_DIM: usize = 12;
/// Action width of one follower.
pub const ACT_DIM: usize = 3;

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
    /// Sum of each follower's |Δa| / dt over the episode.
    #[serde(default)]
    rate_sum: [f64; FOLLOWERS],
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
            rate_sum: [0.0; FOLLOWERS],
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
        let flag_radius = c.flag_radius();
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
            o[11] = if rel.distance_m < flag_radius { 1.0 } else { 0.0 };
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
        self.rate_sum = [0.0; FOLLOWERS];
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
            let [px, py, pz] = self.last_action[i];
            if self.step > 0 {
                self.rate_sum[i] += (a - Vector3::new(px, py, pz)).norm() / c.decision_dt_s;
            }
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
            let r_b = match (d < c.match_radius_m, c.graded_bonus) {
                (false, _) => 0.0,
                (true, false) => c.bonus,
                (true, true) => c.bonus * (1.0 - d / c.match_radius_m),
            };
            let strayed = d > c.max_distance_m;
            if strayed {
                r_p -= c.penalty;
                any_cut = true;
            }
            all_formed &= d < c.formed_radius_m;
            if steady {
                self.steady_sum[i] += d;
            }
            let [ax, ay, az] = self.last_action[i];
            let r_e = -c.mu_effort * (ax * ax + ay * ay + az * az) / (c.follower.max_accel_mps2.powi(2));
            let reward = r_d + r_v + r_a + r_p + r_b + r_e;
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

    /// The slot error per follower, the commanded accelerations per axis (north, east,
    /// down, as the kinematics act), and every vehicle's down coordinate.
    fn layout(&self) -> Layout {
        let each = |suffix: &str| (1..=FOLLOWERS).map(|i| format!("f{i}_{suffix}")).collect::<Vec<_>>();
        let mut altitude = vec!["leader_z_m".to_string()];
        altitude.extend(each("z_m"));
        Layout::new([
            Plot::new("slot error", "m", each("err_m")),
            Plot::new("acceleration north", "m/s²", each("ax_mps2")),
            Plot::new("acceleration east", "m/s²", each("ay_mps2")),
            Plot::new("acceleration down", "m/s²", each("az_mps2")),
            Plot::new("position down (NED z)", "m", altitude),
        ])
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
            "mean_accel_rate_mps3",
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
        // The command's rate of change: |a_t - a_{t-1}| / dt from the second step on.
        let rate = self.rate_sum.iter().sum::<f64>() / (FOLLOWERS as f64 * self.step.saturating_sub(1).max(1) as f64);
        metrics.extend([self.formed_at_s.unwrap_or(f64::NAN), effort, case, rate]);
        EpisodeInfo { success: Some(success), metrics }
    }

    fn physical_action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let m = self.config.follower.max_accel_mps2 as f32;
        (vec![-m; ACT_DIM * FOLLOWERS], vec![m; ACT_DIM * FOLLOWERS])
    }
}

#[cfg(test)]
mod tests;
