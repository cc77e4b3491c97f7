//! The run machinery of the uav project, shared by the `uav` command and the Python
//! package: a name and the command line's overrides become a resolved config and a run
//! directory ([`train`]), a run's policy is evaluated beside the task's classical
//! controllers ([`eval`]), a grid of runs trains in parallel ([`grid`], behind
//! [`reproduce`] and [`sweep`]), telemetry goes to the sinks ([`sinks`]).
//!
//! Nothing here parses a command line, draws a terminal display or installs a signal
//! handler: callers pass a [`progress::Progress`] reporter and a [`stop::StopToken`], and
//! get typed [`error::RunError`]s back. What a task is comes from the registry of
//! `uav_rl::tasks::registry`; nothing here matches on a task's name.
#![deny(missing_docs)]

pub mod bench;
pub mod bench_logging;
pub mod bench_tasks;
pub mod config;
pub mod error;
pub mod eval;
pub mod grid;
pub mod inputs;
pub mod lock;
pub mod parallel;
pub mod planner;
pub mod plot;
pub mod progress;
pub mod reproduce;
pub mod run_plots;
pub mod rundir;
pub mod sim;
pub mod sinks;
pub mod stats;
pub mod stop;
pub mod sweep;
pub mod train;
pub mod view;

pub use error::{Result, RunError};
