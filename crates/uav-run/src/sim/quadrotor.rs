//! `uav sim quadrotor`: the 1 kg indoor quadrotor (section 2.1 model) flown by the
//! position loop and the cascaded controller, in still air, at the model's 240 Hz step.
//!
//! - `hover`: hold 1.5 m altitude above the origin, starting 1 m north and 0.5 m lower.
//! - `waypoint`: fly a 2 m square at 1.5 m altitude, turning to face each leg; a waypoint
//!   counts as reached within 0.15 m, and the last one is held.
//!
//! Neither scenario draws random numbers, so the seed does not change the output.

use nalgebra::Vector3;
use uav_dynamics::control::quadrotor_cascade::{
    PositionController, PositionLoopConfig, QuadrotorCascade, QuadrotorCascadeConfig, Setpoint,
};
use uav_dynamics::models::quadrotor::{DEFAULT_DT_S, Quadrotor, QuadrotorInputs, QuadrotorState, Surface};
use uav_dynamics::models::quadrotor_params::QuadrotorParams;

use super::{SimError, SimRequest, Trace, duration_or};

/// Scenarios; the first is the default.
pub const SCENARIOS: &[&str] = &["hover", "waypoint"];

/// Columns of the trace, with units.
const COLUMNS: &[&str] = &[
    "t_s",
    "x_m",
    "y_m",
    "z_m",
    "phi_rad",
    "theta_rad",
    "psi_rad",
    "u_m_s",
    "v_m_s",
    "w_m_s",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "w1_rpm",
    "w2_rpm",
    "w3_rpm",
    "w4_rpm",
    "x_ref_m",
    "y_ref_m",
    "z_ref_m",
    "thrust_n",
];

/// Within this distance of its setpoint (m) the vehicle counts as settled or arrived.
const SETTLED_M: f64 = 0.05;
const WAYPOINT_RADIUS_M: f64 = 0.15;
const MAX_DURATION_S: f64 = 600.0;

/// Runs the quadrotor under its cascaded controller.
pub fn run(req: &SimRequest) -> Result<Trace, SimError> {
    let waypoint = req.scenario == "waypoint";
    let duration = duration_or(req, if waypoint { 20.0 } else { 10.0 }, MAX_DURATION_S)?;
    let params = QuadrotorParams::indoor_1kg();
    let model = Quadrotor::new(params)?;
    let mut cascade = QuadrotorCascade::new(QuadrotorCascadeConfig::default(), &params)?;
    let mut outer = PositionController::new(PositionLoopConfig::default())?;

    // NED: altitude 1.5 m is z = -1.5.
    let hover_target = Vector3::new(0.0, 0.0, -1.5);
    let square = [
        Vector3::new(2.0, 0.0, -1.5),
        Vector3::new(2.0, 2.0, -1.5),
        Vector3::new(0.0, 2.0, -1.5),
        Vector3::new(0.0, 0.0, -1.5),
    ];
    let start = if waypoint { Vector3::new(0.0, 0.0, -1.5) } else { Vector3::new(1.0, 0.0, -1.0) };
    let mut state = QuadrotorState::at_rest(start, 0.0, model.hover_rotor_speed());
    let mut next = 0usize;
    let mut last_arrival_s = f64::NAN;
    let mut last_unsettled_s = 0.0;
    let mut max_tilt: f64 = 0.0;

    let setpoint_for = |next: usize| -> Setpoint {
        if !waypoint {
            return Setpoint::hover(hover_target, 0.0);
        }
        let i = next.min(square.len() - 1);
        let from = if i == 0 { start } else { square[i - 1] };
        let leg = square[i] - from;
        Setpoint::hover(square[i], leg.y.atan2(leg.x))
    };

    let steps = ((duration / DEFAULT_DT_S).round() as usize).max(1);
    let mut trace = Trace::new(COLUMNS);
    let mut sp = setpoint_for(next);
    push_row(&mut trace, &model, 0.0, &state, &sp);
    for k in 1..=steps {
        let t = k as f64 * DEFAULT_DT_S;
        let accel = outer.update(&state, &sp, DEFAULT_DT_S);
        let out = cascade.update(&state, &accel, sp.yaw, DEFAULT_DT_S);
        model.step(&mut state, &QuadrotorInputs::calm(out.rotor_speed_cmd), &Surface::GROUND, DEFAULT_DT_S);
        push_row(&mut trace, &model, t, &state, &sp);
        let a = state.attitude;
        max_tilt = max_tilt.max((a.x.cos() * a.y.cos()).clamp(-1.0, 1.0).acos());
        let error = (state.position - sp.position).norm();
        if waypoint && next < square.len() && error < WAYPOINT_RADIUS_M {
            next += 1;
            last_arrival_s = t;
            sp = setpoint_for(next);
        }
        if error > SETTLED_M {
            last_unsettled_s = t;
        }
    }

    let final_error = (state.position - sp.position).norm();
    let settled = final_error <= SETTLED_M;
    trace.summary.push(("final_position_error_m".into(), final_error));
    // The time after which the vehicle stayed within 5 cm of its last setpoint; NaN if it
    // was not within 5 cm at the end.
    trace.summary.push(("settling_time_s".into(), if settled { last_unsettled_s } else { f64::NAN }));
    trace.summary.push(("max_tilt_rad".into(), max_tilt));
    if waypoint {
        trace.summary.push(("waypoints_reached".into(), next as f64));
        trace.summary.push(("last_waypoint_time_s".into(), last_arrival_s));
    } else {
        let start_error = (start - hover_target).norm();
        let overshoot = trace
            .rows
            .iter()
            .map(|r| {
                let e = Vector3::new(r[1], r[2], r[3]) - hover_target;
                -e.dot(&(start - hover_target)) / start_error
            })
            .fold(0.0, f64::max);
        trace.summary.push(("overshoot_m".into(), overshoot));
    }
    Ok(trace)
}

/// One row: time, the 16 states, the position setpoint and the thrust the rotors produce.
fn push_row(trace: &mut Trace, model: &Quadrotor, t: f64, s: &QuadrotorState, sp: &Setpoint) {
    let mut row = Vec::with_capacity(COLUMNS.len());
    row.push(t);
    row.extend_from_slice(s.to_vector().as_slice());
    row.extend_from_slice(sp.position.as_slice());
    row.push(model.wrench(&s.rotor_speeds)[0]);
    trace.push(row);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimModel;

    fn request(scenario: &str, duration_s: f64) -> SimRequest {
        SimRequest {
            model: SimModel::Quadrotor,
            scenario: scenario.into(),
            duration_s: Some(duration_s),
            seed: 0,
            fault: None,
        }
    }

    fn summary(trace: &Trace, key: &str) -> f64 {
        trace.summary.iter().find(|(k, _)| k == key).map(|(_, v)| *v).unwrap()
    }

    #[test]
    fn hover_settles_on_its_setpoint() {
        let trace = run(&request("hover", 6.0)).unwrap();
        assert_eq!(trace.columns.len(), COLUMNS.len());
        assert!(trace.rows.iter().all(|r| r.len() == COLUMNS.len()));
        assert!((trace.rows.last().unwrap()[0] - 6.0).abs() < 1e-9);
        assert!(summary(&trace, "final_position_error_m") < 1e-3);
        let settle = summary(&trace, "settling_time_s");
        assert!(settle > 0.5 && settle < 2.0, "{settle}");
        assert!(summary(&trace, "overshoot_m") < 0.02);
    }

    #[test]
    fn waypoint_flight_reaches_every_corner() {
        let trace = run(&request("waypoint", 20.0)).unwrap();
        assert_eq!(summary(&trace, "waypoints_reached"), 4.0);
        assert!(summary(&trace, "final_position_error_m") < SETTLED_M);
        assert!(summary(&trace, "max_tilt_rad") < 0.6);
    }
}
