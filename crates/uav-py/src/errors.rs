//! Rust errors as Python exceptions: `uav.UavError` and one subclass per kind, each
//! carrying the Rust message unchanged.

use pyo3::prelude::*;
use pyo3::{PyErr, create_exception, exceptions::PyException};
use uav_planner::PlannerError;
use uav_rl::RlError;
use uav_run::RunError;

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
create_exception!(
    uav,
    DivergedError,
    UavError,
    "Training produced a non-finite loss, action, reward or observation and stopped; the run is marked failed."
);

/// The Python exception for a learning error.
pub fn rl_err(e: RlError) -> PyErr {
    let msg = e.to_string();
    match e {
        RlError::InvalidConfig { .. } | RlError::Dynamics(_) => ConfigError::new_err(msg),
        RlError::InvalidState(_) => StateError::new_err(msg),
        RlError::Io { .. } | RlError::BadFile { .. } => FileError::new_err(msg),
        RlError::Internal(_) => InternalError::new_err(msg),
        RlError::Diverged { .. } => DivergedError::new_err(msg),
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

/// The Python exception for an error of the run machinery: bad input becomes a
/// `ConfigError` (the command line's exit code 2), the typed errors of the crates below
/// keep their kind, file errors are `FileError`s, anything else is a plain `UavError`.
pub fn run_err(e: RunError) -> PyErr {
    if e.is_usage() {
        return ConfigError::new_err(e.to_string());
    }
    let msg = e.to_string();
    match e.root() {
        RunError::Rl(rl) => rl_err_with(rl, msg),
        RunError::Planner(p) => planner_err_with(p, msg),
        RunError::Io { .. } => FileError::new_err(msg),
        _ => UavError::new_err(msg),
    }
}

fn rl_err_with(e: &RlError, msg: String) -> PyErr {
    match e {
        RlError::InvalidConfig { .. } | RlError::Dynamics(_) => ConfigError::new_err(msg),
        RlError::InvalidState(_) => StateError::new_err(msg),
        RlError::Io { .. } | RlError::BadFile { .. } => FileError::new_err(msg),
        RlError::Internal(_) => InternalError::new_err(msg),
        RlError::Diverged { .. } => DivergedError::new_err(msg),
    }
}

fn planner_err_with(e: &PlannerError, msg: String) -> PyErr {
    match e {
        PlannerError::Scenario { .. } => ScenarioError::new_err(msg),
        PlannerError::InvalidConfig { .. } => ConfigError::new_err(msg),
        PlannerError::Io { .. } | PlannerError::BadFile { .. } => FileError::new_err(msg),
    }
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
    m.add("DivergedError", py.get_type::<DivergedError>())?;
    Ok(())
}
