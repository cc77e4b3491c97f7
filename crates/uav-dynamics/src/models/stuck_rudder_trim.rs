//! Whether the lateral model of chapter 5 can hold its heading with the rudder stuck: the
//! steady straight flight (`p = r = 0`, so `ψ` constant) that a stuck rudder leaves, and
//! the aileron it takes.
//!
//! With `p = r = 0` the rows `v'`, `p'` and `r'` of `A_lat x + B_lat u = 0` (eqs.
//! 5.33–5.36) are three linear equations in the sideslip velocity `v`, the bank `φ` and the
//! aileron `δa`, for a given stuck rudder `δr`; the `φ'` and `ψ'` rows hold by themselves.
//! The solution is proportional to `δr`. For the printed matrices `δa = -12.31 δr`: the
//! roll moment of the rudder (`L_δr = 0.1146`) and of the sideslip it causes
//! (`L_v = -0.0127` at `v ≈ 148 δr` m/s per rad) must be cancelled by an aileron whose
//! authority is small (`L_δa = -0.1433`). With the aileron limited to 25°, the largest stuck
//! rudder with such a trim is about 2.03°; at the thesis's 5° no trim exists, and no
//! controller can hold the heading.

use nalgebra::{Matrix3, Vector3};

use crate::models::fixed_wing_linear::lat_model;

/// The steady straight flight of the lateral model with the rudder stuck.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StuckRudderTrim {
    /// The stuck rudder, rad.
    pub rudder_rad: f64,
    /// The sideslip velocity `v`, m/s.
    pub v_m_s: f64,
    /// The bank angle `φ`, rad.
    pub phi_rad: f64,
    /// The aileron that holds it, rad (before any limit).
    pub aileron_rad: f64,
}

/// The trim of the printed lateral model with the rudder stuck at `rudder_rad`.
pub fn stuck_rudder_trim(rudder_rad: f64) -> StuckRudderTrim {
    let m = lat_model();
    // State [v, p, r, φ, ψ], input [δa, δr]; unknowns [v, φ, δa] in rows v', p', r'.
    let lhs = Matrix3::new(
        m.a[(0, 0)],
        m.a[(0, 3)],
        m.b[(0, 0)],
        m.a[(1, 0)],
        m.a[(1, 3)],
        m.b[(1, 0)],
        m.a[(2, 0)],
        m.a[(2, 3)],
        m.b[(2, 0)],
    );
    let rhs = -Vector3::new(m.b[(0, 1)], m.b[(1, 1)], m.b[(2, 1)]) * rudder_rad;
    let x = lhs.lu().solve(&rhs).expect("the trim equations of the printed model are regular");
    StuckRudderTrim { rudder_rad, v_m_s: x[0], phi_rad: x[1], aileron_rad: x[2] }
}

/// The largest stuck rudder angle (deg, either sign) at which the model can hold its
/// heading with the aileron within `aileron_limit_deg`.
pub fn max_stuck_rudder_deg(aileron_limit_deg: f64) -> f64 {
    // The trim is linear in the rudder: the aileron per degree of rudder sets the bound.
    let per_degree = stuck_rudder_trim(1f64.to_radians()).aileron_rad.to_degrees().abs();
    aileron_limit_deg / per_degree
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVector;

    #[test]
    fn the_trim_is_an_equilibrium_of_the_model() {
        let m = lat_model();
        let t = stuck_rudder_trim(2f64.to_radians());
        let x = SVector::<f64, 5>::from([t.v_m_s, 0.0, 0.0, t.phi_rad, 0.3]);
        let u = nalgebra::Vector2::new(t.aileron_rad, t.rudder_rad);
        let dx = m.a * x + m.b * u;
        assert!(dx.norm() < 1e-12, "{dx}");
    }

    #[test]
    fn the_thesis_stuck_rudder_needs_more_aileron_than_there_is() {
        // By hand: the rows p' and r' hold no φ, and give
        // δa / δr = (-0.0127·0.4859 + 0.0036·0.1146) / (-0.0127·0.0038 + 0.1433·0.0036)
        //         = -0.0057584 / 0.00046762 = -12.314.
        let t = stuck_rudder_trim(5f64.to_radians());
        assert!((t.aileron_rad.to_degrees() + 61.57).abs() < 0.01, "{}", t.aileron_rad.to_degrees());
        let max = max_stuck_rudder_deg(25.0);
        assert!((max - 2.030).abs() < 0.001, "{max}");
        let at_max = stuck_rudder_trim(max.to_radians());
        assert!((at_max.aileron_rad.to_degrees().abs() - 25.0).abs() < 1e-9);
        // A right-wing-down bank and a sideslip of a few m/s hold it.
        assert!(at_max.phi_rad.to_degrees() > 1.0 && at_max.phi_rad.to_degrees() < 2.0, "{at_max:?}");
    }
}
