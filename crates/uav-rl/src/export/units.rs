//! What the numbers mean: each task's observation and action, in words, for the comment
//! at the top of an export (the README's "Flying a policy" has the same table).

/// `(observation, action)` descriptions of `task`, or `None` for a task without one.
pub fn describe(task: &str) -> Option<(&'static str, &'static str)> {
    Some(match task {
        "pendulum" => (
            "[cos θ, sin θ, θ' (rad/s, in [-8, 8])], θ the angle from upright (Gymnasium Pendulum-v1)",
            "[torque] in N·m, in [-2, 2]",
        ),
        "path-following" => (
            "[ε / max_cross_track_m, χ_d / π, 2 D_n / waypoint_spacing_m - 1, B_pf], each in [-1, 1] (eq. 4.5): cross-track error, course error to the segment, distance to the next waypoint, perfect-tracking flag (0 or 1)",
            "DDPG: [ψ_d] yaw command relative to the segment in rad, in [-30°, 30°]; DQN: [index] of one of dqn_actions evenly spaced yaw commands in that range",
        ),
        "formation" => (
            "one follower's 12 values, each in [-1, 1] (eq. 4.40): offset to its slot / distance_scale_m, velocity relative to the slot / speed_scale_mps (both in the follower's heading frame), the slot's acceleration / 4 m/s², yaw and pitch relative to the leader's / π and π/2, B_flag (1 within match_radius_m); the four followers share the policy: call it once per follower",
            "that follower's [a_x, a_y, a_z] in its heading frame, m/s², within ±max_accel_mps2 (4) (eq. 4.38)",
        ),
        "landing" => (
            "[x / position_scale_m, y / position_scale_m, z / (ceiling_m / 2) - 1, v_x, v_y, v_z (relative to the deck) / velocity_scale_m_s, e_x, e_y, e_z (UAV to deck centre) / error_scale_m], x east, y north, z up, each clipped to [-1, 1] (eq. 4.56; defaults 4 m, 3 m, 2 m/s, 3 m)",
            "[a_x, a_y, a_z] earth-frame acceleration in m/s² (x east, y north, z up, gravity excluded: 0 is hover), within ±max_accel_xy_m_s2 (3) and ±max_accel_z_m_s2 (2) (eq. 4.57)",
        ),
        "ftc-lon" => (
            "[h^d / 50 m, h / 50 m, q / 20 °/s, E_h / 20 m, η_e (robust term, if trained with it), θ / 20°, h' / 20 m/s], each clipped to [-1, 1] (eq. 5.18)",
            "[δe] elevator deflection in rad, within ±command_range x its position limit",
        ),
        "ftc-lat" => (
            "[ψ^d / 45°, φ^d / 45°, ψ / 45°, φ / 45°, p / 30 °/s, r / 10 °/s, E_ψ / 20°, E_φ / 20°, η_a, η_r (robust terms, if trained with them), β / 10°], each clipped to [-1, 1] (eq. 5.21)",
            "[δa, δr] aileron and rudder deflections in rad, within ±command_range x their position limits",
        ),
        _ => return None,
    })
}
