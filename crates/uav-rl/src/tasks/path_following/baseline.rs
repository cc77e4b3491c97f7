//! The classical controller beside the learned one: vector-field guidance (Nelson et al.,
//! "Vector field path following for miniature air vehicles", 2007) commanding the yaw
//! angle through the same PID yaw loop the agent commands.
//!
//! On the current segment, with `ε` the cross-track error (positive left of the segment),
//! the desired course relative to the segment is
//!
//! `χ_c = χ_∞ · (2/π) · atan(k ε)`
//!
//! (far from the path it approaches at `χ_∞`, on it it follows the segment), and the yaw
//! command is that course less the aircraft's current drift (course over the ground minus
//! heading: sideslip from the rudder trim error plus the crosswind), so that the course, not
//! the heading, is what converges; the command is clipped to the loop's ±30° like the
//! agent's. It reads the true state (no estimator), the best a guidance law can be given.

use super::PathFollowing;
use crate::env::{Env, StepOutcome};
use crate::task::Baseline;
use uav_dynamics::frames::wrap_pi;

/// Vector-field guidance. Defaults: `χ_∞` 30° (the yaw loop's limit), `k` 0.3 /m and the
/// drift low-passed over 2 s: the pair that gave the lowest mean cross-track error on
/// training missions with seeds apart from every evaluation's (`k` 0.02 to 0.5 /m, the
/// filter 0.1 to 5 s tried: `examples/tune_vector_field.rs`, figures in the README's
/// path-following section).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VectorField {
    /// Approach course far from the path, rad.
    pub approach_rad: f64,
    /// How sharply the field turns toward the path, 1/m.
    pub gain_per_m: f64,
    /// Time constant of the drift's low-pass, s. The sideslip swings with every rudder
    /// movement; fed back raw, it makes the command chatter at the loop's rate.
    pub drift_tau_s: f64,
    drift_rad: Option<f64>,
}

impl Default for VectorField {
    fn default() -> Self {
        Self { approach_rad: 30f64.to_radians(), gain_per_m: 0.3, drift_tau_s: 2.0, drift_rad: None }
    }
}

impl VectorField {
    /// The yaw command relative to the segment, rad, before the loop's limit.
    pub fn command_rad(&self, cross_track_m: f64, drift_rad: f64) -> f64 {
        self.approach_rad * std::f64::consts::FRAC_2_PI * (self.gain_per_m * cross_track_m).atan() - drift_rad
    }
}

impl Baseline<PathFollowing> for VectorField {
    fn reset(&mut self, _env: &PathFollowing) {
        self.drift_rad = None;
    }

    fn step(&mut self, env: &mut PathFollowing, obs: &mut [f32]) -> StepOutcome {
        let g = env.guidance();
        let max = env.max_yaw_command_rad();
        let raw = wrap_pi(g.course_rad - g.heading_rad);
        let a = (env.config().decision_dt_s / self.drift_tau_s.max(1e-9)).min(1.0);
        let drift = match self.drift_rad {
            Some(d) => d + a * (raw - d),
            None => raw,
        };
        self.drift_rad = Some(drift);
        let cmd = self.command_rad(g.cross_track_m, drift).clamp(-max, max);
        let n = env.config().dqn_actions;
        // A DQN-configured task takes one of its evenly spaced commands: the nearest.
        let action =
            if n >= 2 { ((cmd + max) / (2.0 * max) * (n - 1) as f64).round() as f32 } else { (cmd / max) as f32 };
        env.step(&[action], obs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_field_turns_toward_the_path_and_cancels_the_drift() {
        let vf = VectorField::default();
        // Left of the path: turn right (a positive heading change, north toward east).
        assert!(vf.command_rad(20.0, 0.0) > 0.0);
        assert!(vf.command_rad(-20.0, 0.0) < 0.0);
        // Far away it approaches at the full course.
        assert!((vf.command_rad(1e6, 0.0) - vf.approach_rad).abs() < 1e-4);
        // On the path with a 5 deg drift, the heading is held 5 deg the other way.
        assert!((vf.command_rad(0.0, 5f64.to_radians()) + 5f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn it_flies_the_curve_within_a_metre_on_average() {
        use crate::eval::{Pilot, Unobserved, fly};
        use crate::task::Task;
        use crate::tasks::path_following::PathFollowingConfig;
        use crate::tasks::path_following::task::PathFollowingTask;
        let config = PathFollowingTask::scenario(&PathFollowingConfig::default(), "curve").unwrap();
        let mut env = PathFollowing::new(config, 0).unwrap();
        let flown = fly(&mut env, Pilot::Baseline(Box::new(VectorField::default())), 3, 0, &mut Unobserved, |_| {});
        for e in flown.unwrap() {
            // Measured: about 0.4 m (the largest error is the start's offset).
            assert_eq!(e.info.success, Some(true), "{e:?}");
            assert!(e.info.metrics[0] < 1.0, "mean cross-track error {} m", e.info.metrics[0]);
        }
    }
}
