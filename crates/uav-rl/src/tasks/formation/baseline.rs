//! The classical controller beside the learned one: the PD law of `uav sim formation`, each
//! follower steering toward its slot with the slot's own acceleration fed forward,
//!
//! `a_I = a_slot + k_p (p_slot - p_f) + k_d (v_slot - v_f)`,
//!
//! rotated into the follower's body axes and clipped to the same ±4 m/s² bound the agent's
//! actions have. It reads the true states (no estimator), the best a PD law can be given.

use uav_dynamics::frames::rotation_body_to_earth;

use super::{ACT_DIM, FOLLOWERS, FollowerState, FormationEnv, RelativeState};
use crate::env::{Env, StepOutcome};
use crate::task::Baseline;

/// The PD formation law, also what `uav sim formation` flies. Defaults `k_p` 0.25 /s² and
/// `k_d` 1.0 /s: a critically damped pair (`k_d² = 4 k_p`) with natural frequency 0.5 rad/s,
/// slow enough that a 10 m error asks for about the 4 m/s² bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdLaw {
    /// Position gain, 1/s².
    pub kp_per_s2: f64,
    /// Velocity gain, 1/s.
    pub kd_per_s: f64,
}

impl Default for PdLaw {
    fn default() -> Self {
        Self { kp_per_s2: 0.25, kd_per_s: 1.0 }
    }
}

impl PdLaw {
    /// Every follower's normalised body acceleration for the current state.
    pub fn actions(&self, env: &FormationEnv, action: &mut [f32]) {
        let lp = env.leader_point();
        let max = env.config.follower.max_accel_mps2;
        for i in 0..FOLLOWERS {
            let slot = env.slots().slot(i, &lp);
            let x = FollowerState::from(env.followers[i]);
            let rel = RelativeState::new(&slot, &x);
            let a_i = slot.acceleration + rel.offset_m * self.kp_per_s2 + rel.offset_rate_mps * self.kd_per_s;
            let a_b = rotation_body_to_earth(0.0, x[5], x[4]).transpose() * a_i / max;
            for k in 0..ACT_DIM {
                action[ACT_DIM * i + k] = a_b[k].clamp(-1.0, 1.0) as f32;
            }
        }
    }
}

impl Baseline<FormationEnv> for PdLaw {
    fn reset(&mut self, _env: &FormationEnv) {}

    fn step(&mut self, env: &mut FormationEnv, obs: &mut [f32]) -> StepOutcome {
        let mut action = [0.0f32; ACT_DIM * FOLLOWERS];
        self.actions(env, &mut action);
        env.step(&action, obs)
    }
}
