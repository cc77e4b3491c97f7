//! The run machinery of the uav project, shared by the `uav` command and the Python
//! package: a resolved config becomes a run directory (training, resumption, evaluation),
//! a grid of runs trains in parallel (reproductions, sweeps), telemetry goes to the sinks.
//!
//! Nothing here parses a command line, draws a terminal display or installs a signal
//! handler: callers pass a [`progress::Progress`] reporter and a [`stop::StopToken`], and
//! get typed [`error::RunError`]s back.
#![deny(missing_docs)]

pub mod bench;
pub mod bench_logging;
pub mod config;
pub mod error;
pub mod formation;
pub mod ftc;
pub mod landing;
pub mod parallel;
pub mod path_following;
pub mod planner;
pub mod plot;
pub mod progress;
pub mod run;
pub mod run_plots;
pub mod sim;
pub mod sinks;
pub mod stop;
pub mod sweep;
pub mod view;

pub use error::{Result, RunError};
