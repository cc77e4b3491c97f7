//! `uav sim fixed-wing-lateral`, `fixed-wing-lon` and `fixed-wing-lat`.
//!
//! fixed-wing-lateral: the path-following model (eqs. 4.18–4.21) at 25 m/s under its PID
//! yaw loop, stepped at 0.01 s, the yaw command changing at the agent's 10 Hz:
//! - `yaw-step`: `ψ_d = 20 deg` from t = 0 (10 s);
//! - `yaw-sweep`: `ψ_d` alternating between +20 and -20 deg every 5 s (20 s);
//! - `crosswind`: the yaw step in a 5 m/s wind from the west (10 s).
//!
//! fixed-wing-lon: the longitudinal model (eqs. 5.29–5.32) under the PID baseline, 0.05 s
//! step, faults on `elevator`:
//! - `altitude-step`: `h^d = 20 m` from t = 0 (50 s, the 1,000 steps of an episode);
//! - `altitude-sine`: `h^d = 15 m sin(2π t / 40 s)` with its climb rate (80 s).
//!
//! fixed-wing-lat: the lateral model (eqs. 5.33–5.36) under the PID baseline, 0.05 s step,
//! faults on `aileron` or `rudder`:
//! - `heading-step`: `ψ^d = 10 deg`, `φ^d = 0` from t = 0 (50 s);
//! - `heading-sine`: `ψ^d = 10 deg sin(2π t / 60 s)` with the bank of the matching
//!   coordinated turn as `φ^d` (120 s).
//!
//! Without `--fault-value`, a loss of effectiveness keeps the thesis's 20 % of the elevator,
//! 25 % of the aileron or 30 % of the rudder (section 5.3.3) and a stuck surface sits at
//! 5 deg (section 5.3.4); a hard-over runs to the positive limit at the rate limit, and a
//! floating surface relaxes toward zero with a 0.5 s time constant. A rudder stuck at 5 deg
//! is beyond what the 25 deg aileron can balance on this model, so the heading is lost (see
//! `uav_dynamics::control::ftc_pid`).
//!
//! Each row holds the state at `t_s` and the deflections applied over the step that starts
//! there. No scenario draws random numbers, so the seed does not change the output.

use uav_dynamics::control::ftc_pid::{FtcPid, FtcPidConfig, FtcReference};
use uav_dynamics::control::yaw_loop::{YawLoop, YawLoopConfig};
use uav_dynamics::models::actuator::{Fault, FaultKind};
use uav_dynamics::models::fixed_wing_lateral::{FixedWingLateral, FixedWingLateralConfig};
use uav_dynamics::models::fixed_wing_linear::{
    FixedWingLat, FixedWingLatConfig, FixedWingLon, FixedWingLonConfig, GRAVITY_M_S2, LAT_TRIM_SPEED_M_S,
};

use super::{FaultRequest, SimError, SimRequest, Trace, duration_or};

/// Scenarios of the path-following lateral model; the first is the default.
pub const LATERAL_SCENARIOS: &[&str] = &["yaw-step", "yaw-sweep", "crosswind"];
/// Scenarios of the longitudinal model; the first is the default.
pub const LON_SCENARIOS: &[&str] = &["altitude-step", "altitude-sine"];
/// Scenarios of the lateral model of chapter 5; the first is the default.
pub const LAT_SCENARIOS: &[&str] = &["heading-step", "heading-sine"];

const MAX_DURATION_S: f64 = 3600.0;
/// The agent of section 4.1.3 decides at 10 Hz.
const DECISION_PERIOD_S: f64 = 0.1;
/// A floating surface relaxes toward zero with this time constant (s).
const FLOATING_TIME_CONSTANT_S: f64 = 0.5;
/// Settling band, as a fraction of the step.
const SETTLING_BAND: f64 = 0.02;

/// The first time after `t_step` from which `y` stays within `band` of `target`; infinity
/// when it never does.
fn settling_time(t: &[f64], y: &[f64], target: f64, band: f64, t_step: f64) -> f64 {
    let mut settled = t_step;
    for (ti, yi) in t.iter().zip(y) {
        if *ti >= t_step && (yi - target).abs() > band {
            settled = f64::INFINITY;
        } else if settled.is_infinite() {
            settled = *ti;
        }
    }
    settled
}

fn rms(e: &[f64]) -> f64 {
    (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt()
}

fn steps_for(duration_s: f64, dt: f64) -> usize {
    (duration_s / dt).round().max(1.0) as usize
}

/// Maps `--fault` and its companions onto a fault of this model, or names the option that
/// does not fit. `actuators` lists each actuator's name, deflection limit (deg) and the
/// thesis's loss of effectiveness for it (section 5.3.3), the default of `--fault-value`.
fn fault_for(f: &FaultRequest, actuators: &[(&str, f64, f64)]) -> Result<Fault, SimError> {
    let names: Vec<&str> = actuators.iter().map(|a| a.0).collect();
    let Some(&(_, limit_deg, default_loe)) = actuators.iter().find(|a| a.0 == f.actuator) else {
        return Err(SimError::BadOption {
            option: "--fault-actuator",
            value: f.actuator.clone(),
            accepted: format!("for this model: {}", names.join(", ")),
        });
    };
    if !(f.time_s.is_finite() && f.time_s >= 0.0) {
        return Err(SimError::BadOption {
            option: "--fault-time",
            value: f.time_s.to_string(),
            accepted: "a time >= 0 s".into(),
        });
    }
    let bad_value = |accepted: String| SimError::BadOption {
        option: "--fault-value",
        value: f.value.map(|v| v.to_string()).unwrap_or_default(),
        accepted,
    };
    let kind = match f.kind.as_str() {
        "loe" => {
            let e = f.value.unwrap_or(default_loe);
            if !(0.0..=1.0).contains(&e) {
                return Err(bad_value("for loe: the remaining effectiveness in [0, 1]".into()));
            }
            FaultKind::LossOfEffectiveness { effectiveness: e }
        }
        "stuck" => {
            let d = f.value.unwrap_or(5.0);
            if !(d.is_finite() && d.abs() <= limit_deg) {
                return Err(bad_value(format!(
                    "for stuck on the {}: a deflection in [-{limit_deg}, {limit_deg}] deg",
                    f.actuator
                )));
            }
            FaultKind::Stuck { position: d.to_radians() }
        }
        "hard-over" | "floating" if f.value.is_some() => {
            return Err(bad_value(format!("no value: {} takes none", f.kind)));
        }
        "hard-over" => FaultKind::HardOver { toward_max: true },
        "floating" => FaultKind::Floating { time_constant_s: FLOATING_TIME_CONSTANT_S },
        other => {
            return Err(SimError::BadOption {
                option: "--fault",
                value: other.to_string(),
                accepted: "loe, stuck, hard-over, floating".into(),
            });
        }
    };
    Ok(Fault { kind, start_s: f.time_s })
}

/// Runs the path-following lateral model under its PID yaw loop.
pub fn run_lateral(req: &SimRequest) -> Result<Trace, SimError> {
    let sweep = req.scenario == "yaw-sweep";
    let duration = duration_or(req, if sweep { 20.0 } else { 10.0 }, MAX_DURATION_S)?;
    let config = FixedWingLateralConfig {
        wind_east_m_s: if req.scenario == "crosswind" { 5.0 } else { 0.0 },
        ..Default::default()
    };
    let mut model = FixedWingLateral::new(config)?;
    let mut yaw = YawLoop::new(YawLoopConfig::default())?;
    let dt = model.dt_s();
    let per_decision = (DECISION_PERIOD_S / dt).round().max(1.0) as usize;
    let step = 20f64.to_radians();
    let command = |k: usize| {
        let t = k as f64 * dt;
        if sweep && (t / 5.0).floor() as i64 % 2 == 1 { -step } else { step }
    };
    let mut trace = Trace::new(&[
        "t_s",
        "north_m",
        "east_m",
        "beta_rad",
        "p_rad_s",
        "r_rad_s",
        "psi_rad",
        "chi_rad",
        "psi_d_rad",
        "delta_r_rad",
        "delta_a_rad",
    ]);
    let n = steps_for(duration, dt);
    let (mut t, mut err) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    let mut psi_d = command(0);
    // The last change of the command and its size, for the settling time.
    let (mut last_change, mut last_size) = (0.0, step);
    let mut max_beta = 0.0f64;
    for k in 0..=n {
        let tk = k as f64 * dt;
        // A decision on the last row would have no step left to act on.
        if k % per_decision == 0 && k < n {
            let next = command(k);
            if next != psi_d {
                (last_change, last_size) = (tk, (next - psi_d).abs());
            }
            psi_d = next;
        }
        let s = *model.state();
        let u = yaw.update(psi_d, &s.x, dt);
        let applied = model.step(&u);
        let psi_c = yaw.limit_command(psi_d);
        trace.push(vec![
            tk,
            s.north_m,
            s.east_m,
            s.x[0],
            s.x[1],
            s.x[2],
            s.x[3],
            s.course_rad(),
            psi_c,
            applied[0],
            applied[1],
        ]);
        t.push(tk);
        err.push(psi_c - s.x[3]);
        max_beta = max_beta.max(s.x[0].abs());
    }
    let settle = settling_time(&t, &err, 0.0, SETTLING_BAND * last_size, last_change) - last_change;
    trace.summary = vec![
        ("final_yaw_error_rad".into(), *err.last().unwrap_or(&0.0)),
        ("rmse_yaw_error_rad".into(), rms(&err)),
        ("settling_time_s (2 %, last step)".into(), settle),
        ("max_abs_beta_rad".into(), max_beta),
        ("final_north_m".into(), model.state().north_m),
        ("final_east_m".into(), model.state().east_m),
    ];
    Ok(trace)
}

/// Runs the longitudinal model under the altitude PID.
pub fn run_lon(req: &SimRequest) -> Result<Trace, SimError> {
    let sine = req.scenario == "altitude-sine";
    let duration = duration_or(req, if sine { 80.0 } else { 50.0 }, MAX_DURATION_S)?;
    let config = FixedWingLonConfig::default();
    let mut model = FixedWingLon::new(config)?;
    if let Some(f) = &req.fault {
        let fault = fault_for(f, &[("elevator", config.elevator_limit_deg, 0.2)])?;
        model.inject_fault("elevator", fault)?;
    }
    let mut pid = FtcPid::new(FtcPidConfig::default())?;
    let dt = model.dt_s();
    let w = 2.0 * std::f64::consts::PI / 40.0;
    let reference = |t: f64| {
        if sine {
            FtcReference {
                climb_rate_m_s: 15.0 * w * (w * t).cos(),
                ..FtcReference::hold(0.0, 0.0, 15.0 * (w * t).sin())
            }
        } else {
            FtcReference::hold(0.0, 0.0, 20.0)
        }
    };
    let mut trace = Trace::new(&[
        "t_s",
        "du_m_s",
        "w_m_s",
        "q_rad_s",
        "theta_rad",
        "dz_m",
        "h_m",
        "h_ref_m",
        "delta_e_cmd_rad",
        "delta_e_rad",
        "delta_t_frac",
    ]);
    let n = steps_for(duration, dt);
    let (mut t, mut h, mut err) = (Vec::new(), Vec::new(), Vec::new());
    let mut max_elevator = 0.0f64;
    for k in 0..=n {
        let tk = k as f64 * dt;
        let r = reference(tk);
        let x = *model.state();
        let altitude = model.altitude_m();
        let u = pid.lon(&r, &x, dt);
        let applied = model.step(&u);
        trace.push(vec![tk, x[0], x[1], x[2], x[3], x[4], altitude, r.altitude_m, u[0], applied[0], applied[1]]);
        t.push(tk);
        h.push(altitude);
        err.push(r.altitude_m - altitude);
        max_elevator = max_elevator.max(applied[0].abs());
    }
    trace.summary = vec![
        ("final_altitude_error_m".into(), *err.last().unwrap_or(&0.0)),
        ("rmse_altitude_m".into(), rms(&err)),
        ("max_abs_elevator_rad".into(), max_elevator),
    ];
    if !sine {
        trace.summary.push(("settling_time_s (2 %)".into(), settling_time(&t, &h, 20.0, SETTLING_BAND * 20.0, 0.0)));
    }
    Ok(trace)
}

/// Runs the lateral model under the heading/roll PID.
pub fn run_lat(req: &SimRequest) -> Result<Trace, SimError> {
    let sine = req.scenario == "heading-sine";
    let duration = duration_or(req, if sine { 120.0 } else { 50.0 }, MAX_DURATION_S)?;
    let config = FixedWingLatConfig::default();
    let mut model = FixedWingLat::new(config)?;
    if let Some(f) = &req.fault {
        let actuators = [("aileron", config.aileron_limit_deg, 0.25), ("rudder", config.rudder_limit_deg, 0.3)];
        let fault = fault_for(f, &actuators)?;
        model.inject_fault(&f.actuator, fault)?;
    }
    let mut pid = FtcPid::new(FtcPidConfig::default())?;
    let dt = model.dt_s();
    let step = 10f64.to_radians();
    let w = 2.0 * std::f64::consts::PI / 60.0;
    let reference = |t: f64| {
        if sine {
            let rate = step * w * (w * t).cos();
            let bank = (LAT_TRIM_SPEED_M_S * rate / GRAVITY_M_S2).atan();
            FtcReference { psi_rate_rad_s: rate, ..FtcReference::hold(step * (w * t).sin(), bank, 0.0) }
        } else {
            FtcReference::hold(step, 0.0, 0.0)
        }
    };
    let mut trace = Trace::new(&[
        "t_s",
        "v_m_s",
        "p_rad_s",
        "r_rad_s",
        "phi_rad",
        "psi_rad",
        "psi_ref_rad",
        "phi_ref_rad",
        "delta_a_cmd_rad",
        "delta_r_cmd_rad",
        "delta_a_rad",
        "delta_r_rad",
    ]);
    let n = steps_for(duration, dt);
    let (mut t, mut psi, mut err) = (Vec::new(), Vec::new(), Vec::new());
    let mut max_phi = 0.0f64;
    for k in 0..=n {
        let tk = k as f64 * dt;
        let r = reference(tk);
        let x = *model.state();
        let u = pid.lat(&r, &x, dt);
        let applied = model.step(&u);
        trace.push(vec![tk, x[0], x[1], x[2], x[3], x[4], r.psi_rad, r.phi_rad, u[0], u[1], applied[0], applied[1]]);
        t.push(tk);
        psi.push(x[4]);
        err.push(r.psi_rad - x[4]);
        max_phi = max_phi.max(x[3].abs());
    }
    trace.summary = vec![
        ("final_heading_error_rad".into(), *err.last().unwrap_or(&0.0)),
        ("rmse_heading_rad".into(), rms(&err)),
        ("max_abs_phi_rad".into(), max_phi),
    ];
    if !sine {
        trace.summary.push(("settling_time_s (2 %)".into(), settling_time(&t, &psi, step, SETTLING_BAND * step, 0.0)));
    }
    Ok(trace)
}
