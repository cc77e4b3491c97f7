//! `uav sim formation`: one leader on a scenario trajectory and four followers (UAV #2 to
//! #5) holding the triangle of Fig. 4.10 under a classic controller.
//!
//! Each follower runs a PD law on its slot error with the slot's acceleration as
//! feed-forward, `a_I = a_slot + kp (p_slot - p_f) + kd (v_slot - v_f)`, rotated into its body
//! frame (`a_B = C_B->I^T a_I`, exact for the point-mass model, which realises any body
//! acceleration) and clipped to ±4 m/s², the action range of the thesis. The followers start
//! from Table 4.2 (2-D scenarios) or Table 4.3 (3-D scenarios).

use nalgebra::Vector3;
use uav_dynamics::frames::rotation_body_to_earth;
use uav_dynamics::models::formation::{
    FOLLOWERS, FollowerConfig, FollowerModel, Formation, FormationConfig, RelativeState,
};
use uav_dynamics::trajectories::{LeaderTrajectory, Trajectory};
use uav_rl::tasks::formation::table_followers;

use super::{SimError, SimRequest, Trace, duration_or};

/// Scenarios (the leader's trajectory); the first is the default.
pub const SCENARIOS: &[&str] = &["circle", "sine", "random-2d", "random-3d", "growing-circle"];

/// Integration step (s).
const DT: f64 = 0.01;
/// A row is logged every this many steps (20 Hz), and at the last step.
const LOG_EVERY: usize = 5;
/// Default and largest durations (s).
const DEFAULT_DURATION_S: f64 = 60.0;
const MAX_DURATION_S: f64 = 3600.0;
/// The last fraction of the run over which the steady-state error is averaged.
const STEADY_FRACTION: f64 = 0.25;

fn columns() -> Vec<String> {
    let mut c: Vec<String> =
        ["t_s", "leader_x_m", "leader_y_m", "leader_z_m", "leader_v_mps", "leader_psi_rad", "leader_theta_rad"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    for i in 1..=FOLLOWERS {
        for suffix in ["x_m", "y_m", "z_m", "v_mps", "psi_rad", "theta_rad", "ax_mps2", "ay_mps2", "az_mps2", "err_m"] {
            c.push(format!("f{i}_{suffix}"));
        }
    }
    c
}

/// Runs one leader and four followers.
pub fn run(req: &SimRequest) -> Result<Trace, SimError> {
    let duration = duration_or(req, DEFAULT_DURATION_S, MAX_DURATION_S)?;
    let leader = LeaderTrajectory::by_name(&req.scenario, req.seed)?;
    let three_d = matches!(req.scenario.as_str(), "random-3d" | "growing-circle");
    let model = FollowerModel::new(FollowerConfig::default())?;
    let formation = Formation::new(FormationConfig::default())?;
    let mut followers = table_followers(three_d);

    let names = columns();
    let mut trace = Trace { columns: names, rows: Vec::new(), summary: Vec::new() };
    let steps = (duration / DT).round().max(1.0) as usize;
    let steady_from = ((1.0 - STEADY_FRACTION) * steps as f64) as usize;
    let mut steady_sum = [0.0; FOLLOWERS];
    let mut steady_n = 0usize;
    let mut final_err = [0.0; FOLLOWERS];

    let pd = uav_rl::tasks::formation::baseline::PdLaw::default();
    for k in 0..=steps {
        let t = k as f64 * DT;
        let lp = leader.sample(t);
        let slots = formation.slots(&lp);
        let mut actions = [Vector3::zeros(); FOLLOWERS];
        let mut errors = [0.0; FOLLOWERS];
        for i in 0..FOLLOWERS {
            let x = &followers[i];
            let rel = RelativeState::new(&slots[i], x);
            let a_inertial = slots[i].acceleration + rel.offset_m * pd.kp_per_s2 + rel.offset_rate_mps * pd.kd_per_s;
            let a_body = rotation_body_to_earth(0.0, x[5], x[4]).transpose() * a_inertial;
            actions[i] = model.clip(&a_body);
            errors[i] = rel.distance_m;
        }
        if k % LOG_EVERY == 0 || k == steps {
            let mut row = vec![t, lp.position.x, lp.position.y, lp.position.z, lp.speed(), lp.heading(), lp.pitch()];
            for i in 0..FOLLOWERS {
                row.extend_from_slice(&followers[i].as_slice()[..6]);
                row.extend_from_slice(actions[i].as_slice());
                row.push(errors[i]);
            }
            trace.push(row);
        }
        if k >= steady_from {
            for i in 0..FOLLOWERS {
                steady_sum[i] += errors[i];
            }
            steady_n += 1;
        }
        final_err = errors;
        if k < steps {
            for i in 0..FOLLOWERS {
                followers[i] = model.step(&followers[i], &actions[i], DT);
            }
        }
    }

    for (i, sum) in steady_sum.iter().enumerate() {
        trace.summary.push((format!("f{}_steady_err_m", i + 1), sum / steady_n as f64));
    }
    for (i, e) in final_err.iter().enumerate() {
        trace.summary.push((format!("f{}_final_err_m", i + 1), *e));
    }
    Ok(trace)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimModel;

    fn request(scenario: &str, duration: f64, seed: u64) -> SimRequest {
        SimRequest {
            model: SimModel::Formation,
            scenario: scenario.into(),
            duration_s: Some(duration),
            seed,
            fault: None,
        }
    }

    #[test]
    fn followers_settle_into_their_slots_in_every_scenario() {
        for s in SCENARIOS {
            let trace = run(&request(s, 90.0, 1)).unwrap();
            assert_eq!(trace.columns.len(), 7 + 10 * FOLLOWERS);
            assert!(trace.rows.iter().all(|r| r.len() == trace.columns.len() && r.iter().all(|v| v.is_finite())));
            for (name, v) in &trace.summary {
                if name.ends_with("steady_err_m") {
                    assert!(*v < 0.5, "{s}: {name} = {v}");
                }
            }
            // The actions stay inside the thesis's ±4 m/s².
            let a_cols: Vec<usize> =
                trace.columns.iter().enumerate().filter(|(_, c)| c.contains("_a")).map(|(i, _)| i).collect();
            assert_eq!(a_cols.len(), 3 * FOLLOWERS);
            assert!(trace.rows.iter().all(|r| a_cols.iter().all(|&i| r[i].abs() <= 4.0)));
        }
    }

    #[test]
    fn seeds_change_only_random_scenarios() {
        let a = run(&request("random-2d", 5.0, 1)).unwrap();
        let b = run(&request("random-2d", 5.0, 2)).unwrap();
        assert_ne!(a.rows, b.rows);
        let c = run(&request("circle", 5.0, 1)).unwrap();
        let d = run(&request("circle", 5.0, 2)).unwrap();
        assert_eq!(c.rows, d.rows);
        assert!((c.rows.last().unwrap()[0] - 5.0).abs() < 1e-9);
    }
}
