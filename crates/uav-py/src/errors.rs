//! Rust errors as Python exceptions: `uav.UavError` and one subclass per kind, each
//! carrying the Rust message unchanged.

use pyo3::prelude::*;
use pyo3::{PyErr, create_exception, exceptions::PyException};
use uav_planner::PlannerError;
use uav_rl::RlError;

create_exception!(uav, UavError, PyException, "Base class of every error raised by the uav package.");
create_exception!(
    uav,
    ConfigError,
    UavError,
    "A configuration value, task, algorithm or option that is not accepted; the message names the key and what is accepted."
);
create_exception!(
    uav,
    StateError,
    UavError,
    "An initial state of the wrong length or with non-finite values (reset(options={'state': ...}))."
);
create_exception!(uav, FileError, UavError, "A file that cannot be read or written, or whose contents are not valid.");
create_exception!(
    uav,
    ScenarioError,
    ConfigError,
    "A planner scenario that is not valid; the message names the JSON path of the offending field."
);
create_exception!(uav, ActionError, UavError, "An action of the wrong length, type or (discrete) range.");
create_exception!(uav, InternalError, UavError, "A broken invariant inside the library (a bug).");

/// The Python exception for a learning error.
pub fn rl_err(e: RlError) -> PyErr {
    let msg = e.to_string();
    match e {
        RlError::InvalidConfig { .. } | RlError::Dynamics(_) => ConfigError::new_err(msg),
        RlError::InvalidState(_) => StateError::new_err(msg),
        RlError::Io { .. } | RlError::BadFile { .. } => FileError::new_err(msg),
        RlError::Internal(_) => InternalError::new_err(msg),
    }
}

/// The Python exception for a dynamics error (always a refused configuration).
pub fn dyn_err(e: uav_dynamics::DynamicsError) -> PyErr {
    match e {
        uav_dynamics::DynamicsError::Numerical(_) => InternalError::new_err(e.to_string()),
        _ => ConfigError::new_err(e.to_string()),
    }
}

/// The Python exception for a planner error.
pub fn planner_err(e: PlannerError) -> PyErr {
    let msg = e.to_string();
    match e {
        PlannerError::Scenario { .. } => ScenarioError::new_err(msg),
        PlannerError::InvalidConfig { .. } => ConfigError::new_err(msg),
        PlannerError::Io { .. } | PlannerError::BadFile { .. } => FileError::new_err(msg),
    }
}

/// The Python exception for an error of the command-line library: bad input becomes a
/// `ConfigError` (the command line's exit code 2), the typed errors of the crates keep
/// their kind, anything else is a plain `UavError`.
pub fn cli_err(e: anyhow::Error) -> PyErr {
    let e = match e.downcast::<RlError>() {
        Ok(rl) => return rl_err(rl),
        Err(e) => e,
    };
    let e = match e.downcast::<PlannerError>() {
        Ok(p) => return planner_err(p),
        Err(e) => e,
    };
    if e.downcast_ref::<uav_cli::error::UsageError>().is_some() {
        return ConfigError::new_err(format!("{e:#}"));
    }
    if e.downcast_ref::<std::io::Error>().is_some() {
        return FileError::new_err(format!("{e:#}"));
    }
    UavError::new_err(format!("{e:#}"))
}

/// A `ConfigError` with `msg`.
pub fn config(msg: impl Into<String>) -> PyErr {
    ConfigError::new_err(msg.into())
}

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("UavError", py.get_type::<UavError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("StateError", py.get_type::<StateError>())?;
    m.add("FileError", py.get_type::<FileError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ActionError", py.get_type::<ActionError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}
