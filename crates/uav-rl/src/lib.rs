//! Learning for the uav project: the environment interface with Gymnasium's semantics,
//! a hand-written `f32` MLP with backpropagation and Adam, and the tasks.
#![deny(missing_docs)]

pub mod agent;
pub mod algo;
pub mod checkpoint;
pub mod env;
pub mod error;
pub mod eval;
pub mod export;
pub mod layout;
pub mod learner;
pub mod nn;
pub mod noise;
pub mod policy;
pub mod replay;
pub mod task;
pub mod tasks;
pub mod telemetry;
pub mod tilt;
pub mod trainer;

pub use env::{AgentOutcome, Env, EpisodeInfo, ResetOptions, Space, StepOutcome};
pub use error::{Result, RlError};
pub use learner::{Exploration, Learner, UpdateStats};
