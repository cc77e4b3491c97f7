//! Pendulum-v1 exactly as Gymnasium defines it.
//!
//! Dynamics (semi-implicit Euler, `g = 10`, `m = 1`, `l = 1`, `dt = 0.05`):
//! `thdot' = clip(thdot + (3 g / (2 l) sin(th) + 3 / (m l^2) u) dt, -8, 8)`,
//! `th' = th + thdot' dt`, with `u = clip(action, -2, 2)`. The cost is computed from the
//! pre-step state and the clipped torque: `angle_normalize(th)^2 + 0.1 thdot^2 + 0.001 u^2`,
//! and the reward is its negative. `th` is never wrapped in the state. The observation is
//! `[cos th, sin th, thdot]`; a reset draws `th ~ U[-pi, pi]`, `thdot ~ U[-1, 1]`. Episodes
//! are truncated after 200 steps and never terminate.
//!
//! This computes in float64 and casts the observation to float32. Gymnasium 1.x under
//! NumPy 2 differs in one detail: given its declared float32 action, NumPy's promotion
//! rules (NEP 50) evaluate `3 / (m l²) · u` and `0.001 · u²` in float32 before adding them
//! to float64 terms. Checked against gymnasium 1.4.0 with NumPy 2.4.6 from four states
//! over 50 steps each with the same torques: given float64 actions, rewards and states
//! are bit-identical at every step; given float32 actions they agree to 1.2e-6.
//! The agent's action in `[-1, 1]` is scaled to the torque range `[-2, 2]`.

pub mod task;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::env::{Env, ResetOptions, Space, StepOutcome};
use crate::error::{Result, RlError};
use crate::layout::{Layout, Plot};
use crate::telemetry::{Body, BodyKind, Frame, Geometry, Shape};

/// Gravity (m/s²).
pub const G: f64 = 10.0;
/// Mass (kg).
pub const M: f64 = 1.0;
/// Length (m).
pub const L: f64 = 1.0;
/// Time step (s).
pub const DT: f64 = 0.05;
/// Angular speed limit (rad/s).
pub const MAX_SPEED: f64 = 8.0;
/// Torque limit (N·m).
pub const MAX_TORQUE: f64 = 2.0;
/// Steps per episode before truncation.
pub const MAX_STEPS: u32 = 200;

/// `x` wrapped to `[-pi, pi)`, as Gymnasium's `angle_normalize`.
pub fn angle_normalize(x: f64) -> f64 {
    use std::f64::consts::PI;
    (x + PI).rem_euclid(2.0 * PI) - PI
}

/// The pendulum environment.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Pendulum {
    th: f64,
    thdot: f64,
    steps: u32,
    rng: ChaCha8Rng,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self::new(0)
    }
}

impl Pendulum {
    /// A pendulum whose generator starts from `seed`.
    pub fn new(seed: u64) -> Self {
        Self { th: 0.0, thdot: 0.0, steps: 0, rng: ChaCha8Rng::seed_from_u64(seed) }
    }

    /// Applies a physical torque (N·m, clipped to ±2) and returns the reward.
    pub fn step_torque(&mut self, torque: f64) -> f64 {
        let u = torque.clamp(-MAX_TORQUE, MAX_TORQUE);
        // Grouped as Gymnasium's `0.001 * (u**2)`. Its scalar `**2` goes through the C
        // library's `pow`, not always correctly rounded, so a reward can still differ from
        // Gymnasium's in its last bit; the squares here are exact.
        let cost = angle_normalize(self.th).powi(2) + 0.1 * self.thdot.powi(2) + 0.001 * (u * u);
        let newthdot = (self.thdot + (3.0 * G / (2.0 * L) * self.th.sin() + 3.0 / (M * L * L) * u) * DT)
            .clamp(-MAX_SPEED, MAX_SPEED);
        self.th += newthdot * DT;
        self.thdot = newthdot;
        self.steps += 1;
        -cost
    }

    fn write_obs(&self, obs: &mut [f32]) {
        obs[0] = self.th.cos() as f32;
        obs[1] = self.th.sin() as f32;
        obs[2] = self.thdot as f32;
    }
}

impl Env for Pendulum {
    fn observation_space(&self) -> Space {
        Space::Box { low: vec![-1.0, -1.0, -MAX_SPEED as f32], high: vec![1.0, 1.0, MAX_SPEED as f32] }
    }

    fn action_space(&self) -> Space {
        Space::uniform_box(1, -1.0, 1.0)
    }

    fn reset(&mut self, seed: Option<u64>, options: &ResetOptions, obs: &mut [f32]) -> Result<()> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        match &options.state {
            Some(st) => {
                if st.len() != 2 || !st.iter().all(|v| v.is_finite()) {
                    return Err(RlError::InvalidState(format!(
                        "Pendulum takes [theta_rad, theta_dot_rad_s] (2 finite values), got {st:?}"
                    )));
                }
                self.th = st[0];
                self.thdot = st[1];
            }
            None => {
                self.th = self.rng.random_range(-std::f64::consts::PI..=std::f64::consts::PI);
                self.thdot = self.rng.random_range(-1.0..=1.0);
            }
        }
        self.steps = 0;
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome {
        let reward = self.step_torque(f64::from(action[0]) * MAX_TORQUE);
        self.write_obs(obs);
        StepOutcome { reward, terminated: false, truncated: self.steps >= MAX_STEPS }
    }

    fn state(&self) -> Vec<f64> {
        vec![self.th, self.thdot]
    }

    /// The rod's pivot and its length, in the x-z plane (upright is +z).
    fn geometry(&self) -> Geometry {
        let mut g = Geometry::default();
        g.push("pivot", Shape::Sphere { center: [0.0; 3], radius: 0.05 }, [60, 60, 60, 255]);
        g
    }

    /// The rod's tip, drawn as Gymnasium's renderer does (angle from upright,
    /// counter-clockwise), with the rod turned with it; scalars angle and speed.
    fn telemetry(&self, frame: &mut Frame) {
        let (s, c) = self.th.sin_cos();
        frame.sim_time = Some(f64::from(self.steps) * DT);
        frame.bodies.push(
            Body::new("tip", BodyKind::Target, [-L * s, 0.0, L * c], 0.08)
                .with_euler(0.0, -self.th, 0.0)
                .with_velocity([-L * c * self.thdot, 0.0, -L * s * self.thdot]),
        );
        // Wrapped to [-pi, pi): the state's angle counts whole turns, which a plot of a
        // swing-up would show as a settle at 2 pi instead of at upright.
        frame.scalar("theta_rad", angle_normalize(self.th));
        frame.scalar("theta_dot_rad_s", self.thdot);
    }

    /// The angle and the angular rate, each in its own plot.
    fn layout(&self) -> Layout {
        Layout::new([
            Plot::new("angle from upright", "rad", ["theta_rad"]),
            Plot::new("angular rate", "rad/s", ["theta_dot_rad_s"]),
        ])
    }

    fn physical_action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        (vec![-MAX_TORQUE as f32], vec![MAX_TORQUE as f32])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from(th: f64, thdot: f64) -> (Pendulum, [f32; 3]) {
        let mut p = Pendulum::new(0);
        let mut obs = [0.0; 3];
        p.reset(None, &ResetOptions { state: Some(vec![th, thdot]) }, &mut obs).unwrap();
        (p, obs)
    }

    #[test]
    fn one_step_matches_the_formulas() {
        let (mut p, obs) = from(1.0, -0.5);
        assert_eq!(obs, [1.0f64.cos() as f32, 1.0f64.sin() as f32, -0.5]);
        let mut o = [0.0; 3];
        let out = p.step(&[0.25], &mut o); // torque 0.5
        let u = 0.5;
        let cost = 1.0 + 0.1 * 0.25 + 0.001 * (u * u);
        let thdot = -0.5 + (15.0 * 1.0f64.sin() + 3.0 * u) * 0.05;
        let th = 1.0 + thdot * 0.05;
        assert_eq!(out.reward, -cost);
        assert_eq!(p.state(), vec![th, thdot]);
        assert_eq!(o, [th.cos() as f32, th.sin() as f32, thdot as f32]);
        assert!(!out.terminated && !out.truncated);
    }

    #[test]
    fn torque_and_speed_are_clipped_and_angle_is_not_wrapped() {
        let (mut p, _) = from(3.0, 7.9);
        let mut o = [0.0; 3];
        let r = p.step(&[5.0], &mut o); // torque clipped to 2
        let cost = angle_normalize(3.0).powi(2) + 0.1 * 7.9f64.powi(2) + 0.001 * 4.0;
        assert_eq!(r.reward, -cost);
        assert_eq!(p.state()[1], 8.0);
        assert_eq!(p.state()[0], 3.0 + 8.0 * 0.05); // past pi, unwrapped
        assert!((angle_normalize(3.4) - (3.4 - 2.0 * std::f64::consts::PI)).abs() < 1e-12);
    }

    #[test]
    fn truncates_at_200_steps_and_never_terminates() {
        let mut p = Pendulum::new(1);
        let mut o = [0.0; 3];
        p.reset(Some(4), &ResetOptions::default(), &mut o).unwrap();
        for k in 1..=200 {
            let s = p.step(&[0.0], &mut o);
            assert!(!s.terminated);
            assert_eq!(s.truncated, k == 200);
        }
    }

    #[test]
    fn reset_distribution_and_seeding() {
        let mut p = Pendulum::new(0);
        let mut a = [0.0; 3];
        let mut b = [0.0; 3];
        p.reset(Some(42), &ResetOptions::default(), &mut a).unwrap();
        let s = p.state();
        assert!(s[0].abs() <= std::f64::consts::PI && s[1].abs() <= 1.0);
        p.reset(Some(42), &ResetOptions::default(), &mut b).unwrap();
        assert_eq!(a, b);
        assert!(p.reset(None, &ResetOptions { state: Some(vec![0.0]) }, &mut b).is_err());
    }
}
