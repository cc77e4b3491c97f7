//! The learning algorithms, one file each, and the tagged config that names and builds
//! the ones the trainer drives.

pub mod bc;
pub mod config;
pub mod ddpg;
pub mod dqn;
pub mod qlearning;
pub mod sac;
pub mod td3;
pub mod td3_bc;

pub use bc::{Bc, BcConfig};
pub use config::{ALGORITHMS, AlgoConfig, AlgoName, algorithm, check_action_space};
pub use ddpg::{Ddpg, DdpgConfig, DdpgLosses};
pub use dqn::{Dqn, DqnConfig, DqnLoss, DqnLosses};
pub use qlearning::{DenseTable, QLearning, QLearningConfig, QTable, SparseTable, UpdateRule};
pub use sac::{Sac, SacConfig, SacLosses, TemperatureLoss};
pub use td3::{Td3, Td3Config, Td3Losses};
