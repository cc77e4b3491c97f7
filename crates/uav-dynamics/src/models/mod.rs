//! The vehicle models of the thesis.

pub mod actuator;
pub mod fixed_wing_lateral;
pub mod fixed_wing_linear;
pub mod formation;
pub mod platform;
pub mod quadrotor;
pub mod quadrotor_params;
pub mod stuck_rudder_trim;
