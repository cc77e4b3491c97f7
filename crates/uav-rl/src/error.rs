//! The error type of this crate.

use thiserror::Error;

/// What can go wrong in learning code.
#[derive(Debug, Error)]
pub enum RlError {
    /// A configuration value outside its accepted range.
    #[error("invalid value for `{key}`: {value} (accepted: {accepted})")]
    InvalidConfig {
        /// The configuration key.
        key: String,
        /// The value given.
        value: String,
        /// What is accepted.
        accepted: String,
    },
    /// An initial state of the wrong length or with non-finite values.
    #[error("invalid initial state: {0}")]
    InvalidState(String),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What the operating system said.
        message: String,
    },
    /// A file exists but its contents are not what this code writes (corrupt, truncated,
    /// another version).
    #[error("{path}: {message}")]
    BadFile {
        /// The file.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// Training produced a non-finite number (a loss, an action, a reward or an
    /// observation): the run stops instead of saving a policy that is not one.
    #[error(
        "training diverged at step {step}: {what} (the run is marked failed; its last checkpoint, if any, is from before this step: lower the learning rates or check the task's settings)"
    )]
    Diverged {
        /// The environment step at which it was found.
        step: u64,
        /// What was not finite.
        what: String,
    },
    /// A bug: an invariant of this crate did not hold.
    #[error("internal error: {0}")]
    Internal(String),
    /// The dynamics refused a configuration.
    #[error(transparent)]
    Dynamics(#[from] uav_dynamics::DynamicsError),
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, RlError>;
