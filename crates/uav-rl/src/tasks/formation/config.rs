//! The formation task's settings: its scenarios (the training curriculum and the thesis's
//! two evaluation runs, Tables 4.2 and 4.3) and the config section `[formation]`.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use uav_dynamics::models::formation::{FOLLOWERS, FollowerConfig, FollowerModel, FollowerState, FormationConfig};

use crate::error::{Result, RlError};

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
    /// Weight of a control-effort term, `r_e = -μ_e |a|² / a_max²` per follower (`|a|²/a_max²`
    /// lies in `[0, 3]`), not in the thesis: (4.41-4.47) price no effort, and the policy they
    /// train commands close to bang-bang. Default 0 (the thesis's reward).
    pub mu_effort: f64,
    /// "Matches the desired position" (bonus and `B_flag`): closer than this (m). Default 1.
    pub match_radius_m: f64,
    /// `B_flag` (the observation's last value) is 1 closer than this to the slot (m).
    /// Default unset: `match_radius_m`, the thesis's one notion of "matches the desired
    /// position" for both the bonus and the flag. Set to 0 the flag is always 0. Why it can
    /// be set apart: TD3's followers settle on the bonus's edge (scenario 2: all four
    /// 0.73-1.20 m from their slots after 11 s), where the flag's jump is twenty times the
    /// offset's own change (1 m over `distance_scale_m`). Measured (seeds 0-2, a quarter of the
    /// curriculum, `uav eval RUN --scenario S --episodes 1`, mean steady error scenario 1 /
    /// 2): unset 0.72 / 0.99 m, no flag (0) 1.20 / 1.92 m, a flag within 0.2 m 1.09 /
    /// 2.38 m. The flag helps; the default stays the thesis's.
    pub flag_radius_m: Option<f64>,
    /// The bonus falls linearly from its full value at the slot to 0 at `match_radius_m`
    /// instead of being paid in full anywhere inside it (eq. 4.46's flat bonus, the
    /// default false). Not in the thesis. Why it was tried: with the flat bonus nothing but
    /// the distance term (`d²/d_par`, 0.01 a step at 1 m) pays for closing the last metre,
    /// and TD3's followers settle 0.7-1.4 m from their slots where the PD law holds 0.06 m.
    /// Measured (seed 0, a quarter of the curriculum, `uav eval RUN --scenario S`): steady
    /// error scenario 1 / 2 0.68 / 1.35 m flat, 0.59 / 4.45 m graded, 0.54 / 1.62 m graded
    /// over a 2 m radius; a flat bonus within 0.2 m: 3.24 / 1.29 m. The bonus's shape is
    /// not what holds the followers off their slots, so the default stays the thesis's.
    pub graded_bonus: bool,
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
            mu_effort: 0.0,
            match_radius_m: 1.0,
            flag_radius_m: None,
            graded_bonus: false,
            formed_radius_m: 2.0,
            success_steady_m: 3.0,
        }
    }
}

impl FormationTaskConfig {
    /// The radius within which `B_flag` is 1 (m): `flag_radius_m` when set, else
    /// `match_radius_m`.
    pub fn flag_radius(&self) -> f64 {
        self.flag_radius_m.unwrap_or(self.match_radius_m)
    }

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
            ("mu_effort", self.mu_effort),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(key, v.to_string(), "a finite number >= 0");
            }
        }
        if let Some(r) = self.flag_radius_m
            && !(r.is_finite() && r >= 0.0)
        {
            return bad("flag_radius_m", r.to_string(), "a finite number >= 0 (0: the flag is always 0)");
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
