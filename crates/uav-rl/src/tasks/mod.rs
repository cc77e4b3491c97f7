//! The tasks: Pendulum-v1 as the reference that checks the algorithms against published
//! results.

pub mod cartpole;
pub mod gridworld;
pub mod pendulum;
pub mod registry;

pub use cartpole::CartPole;
pub use gridworld::{GridWorld, GridWorldConfig};
pub use pendulum::Pendulum;
