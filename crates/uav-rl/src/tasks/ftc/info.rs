//! What an FTC environment reports, by name: each step's scalars
//! ([`Env::info`](crate::Env::info)) and each episode's metrics.

use uav_dynamics::models::fixed_wing_linear::{lat_sideslip_rad, lon_climb_rate_m_s};

use super::{Axis, FtcEnv};

/// Names of the lon task's [`Env::info`](crate::Env::info) scalars.
pub const LON_INFO: [&str; 23] = [
    "time_s",
    "h_ref_m",
    "h_m",
    "error_h_m",
    "climb_rate_m_s",
    "theta_rad",
    "q_rad_s",
    "du_m_s",
    "elevator_cmd_rad",
    "elevator_rad",
    "throttle",
    "omega_h",
    "eta_e",
    "reward_error",
    "reward_eta",
    "reward_rate",
    "reward_penalty",
    "reward_bonus",
    "reward",
    "fault_kind",
    "fault_active",
    "north_m",
    "up_m",
];

/// Names of the lat task's [`Env::info`](crate::Env::info) scalars.
pub const LAT_INFO: [&str; 29] = [
    "time_s",
    "psi_ref_rad",
    "phi_ref_rad",
    "psi_rad",
    "phi_rad",
    "error_psi_rad",
    "error_phi_rad",
    "p_rad_s",
    "r_rad_s",
    "beta_rad",
    "aileron_cmd_rad",
    "aileron_rad",
    "rudder_cmd_rad",
    "rudder_rad",
    "omega_psi",
    "omega_phi",
    "eta_r",
    "eta_a",
    "reward_error",
    "reward_eta",
    "reward_rate",
    "reward_penalty",
    "reward_bonus",
    "reward",
    "fault_kind",
    "fault_active",
    "north_m",
    "east_m",
    "v_m_s",
];

/// The episode metrics of the lon task.
pub const LON_METRICS: [&str; 6] =
    ["rmse_h_m", "max_error_h_m", "rmse_late_h_m", "recovery_time_h_s", "recovered_h", "max_transient_h_m"];
/// The episode metrics of the lat task.
pub const LAT_METRICS: [&str; 12] = [
    "rmse_psi_deg",
    "max_error_psi_deg",
    "rmse_late_psi_deg",
    "recovery_time_psi_s",
    "recovered_psi",
    "max_transient_psi_deg",
    "rmse_phi_deg",
    "max_error_phi_deg",
    "rmse_late_phi_deg",
    "recovery_time_phi_s",
    "recovered_phi",
    "max_transient_phi_deg",
];

impl FtcEnv {
    /// Refreshes [`Env::info`](crate::Env::info) from the current state, reference, robust
    /// terms and reward.
    pub(super) fn update_info(&mut self) {
        let x = *self.model_state();
        let applied = *self.plant.linear().applied();
        let e = self.errors();
        let m = self.measured();
        let r = &self.reference;
        let rt = &self.robust_terms;
        let t = &self.terms;
        let fault = [self.fault.code(), f64::from(u8::from(self.plant.fault_active()))];
        let rewards = [t.error, t.eta, t.rate, t.penalty, t.bonus, t.total()];
        let values: Vec<f64> = match self.axis {
            Axis::Lon => [
                self.time_s(),
                r.altitude_m,
                m[0],
                e[0],
                lon_climb_rate_m_s(&x),
                x[3],
                x[2],
                x[0],
                self.command[0],
                applied[0],
                applied[1],
                rt.omega_a,
                rt.eta_a,
            ]
            .into_iter()
            .chain(rewards)
            .chain(fault)
            .chain([self.north_m, m[0]])
            .collect(),
            Axis::Lat => [
                self.time_s(),
                r.psi_rad,
                r.phi_rad,
                m[0],
                m[1],
                e[0],
                e[1],
                x[1],
                x[2],
                lat_sideslip_rad(&x),
                self.command[0],
                applied[0],
                self.command[1],
                applied[1],
                rt.omega_a,
                rt.omega_b,
                rt.eta_a,
                rt.eta_b,
            ]
            .into_iter()
            .chain(rewards)
            .chain(fault)
            .chain([self.north_m, self.east_m, x[0]])
            .collect(),
        };
        let names: &[&'static str] = match self.axis {
            Axis::Lon => &LON_INFO,
            Axis::Lat => &LAT_INFO,
        };
        self.info.clear();
        self.info.extend(names.iter().copied().zip(values));
    }
}
