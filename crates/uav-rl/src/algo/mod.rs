//! The learning algorithms, one file each.

pub mod bc;
pub mod ddpg;
pub mod dqn;
pub mod qlearning;
pub mod sac;
pub mod td3;
pub mod td3_bc;

pub use bc::{Bc, BcConfig};
pub use ddpg::{Ddpg, DdpgConfig, DdpgLosses};
pub use dqn::{Dqn, DqnConfig, DqnLoss, DqnLosses};
pub use qlearning::{DenseTable, QLearning, QLearningConfig, QTable, SparseTable, UpdateRule};
pub use sac::{Sac, SacConfig, SacLosses};
pub use td3::{Td3, Td3Config, Td3Losses};
