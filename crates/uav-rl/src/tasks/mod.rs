//! The tasks: path following (section 4.1), formation control (section 4.2), and Pendulum-v1 as the reference that checks
//! the algorithms against published results.

pub mod cartpole;
pub mod episode_log;
pub mod formation;
pub mod ftc;
pub mod gridworld;
pub mod hover;
pub mod landing;
pub mod path_following;
pub mod pendulum;
pub mod registry;

pub use cartpole::CartPole;
pub use formation::task::FormationTask;
pub use formation::{FormationEnv, FormationTaskConfig};
pub use ftc::task::{FtcLatTask, FtcLonTask};
pub use ftc::{FtcConfig, FtcEnv};
pub use gridworld::{GridWorld, GridWorldConfig};
pub use landing::task::LandingTask;
pub use landing::{Landing, LandingConfig};
pub use path_following::task::PathFollowingTask;
pub use path_following::{PathFollowing, PathFollowingConfig};
pub use pendulum::Pendulum;
pub use pendulum::task::PendulumTask;
