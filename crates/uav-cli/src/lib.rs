//! The library behind the `uav` command: every subcommand's work, so that `main.rs` only
//! parses arguments and maps errors to exit codes.
#![deny(missing_docs)]

pub mod bench;
pub mod config;
pub mod error;
pub mod formation;
pub mod parallel;
pub mod path_following;
pub mod planner;
pub mod plot;
pub mod run;
pub mod sim;
pub mod sweep;
