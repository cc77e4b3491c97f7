//! The library behind the `uav` command: every subcommand's work, so that `main.rs` only
//! parses arguments and maps errors to exit codes.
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
pub mod sweep;
pub mod view;
