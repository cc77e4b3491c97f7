//! The Python extension `uav._uav`: a thin layer over the project's crates. The Python
//! package `uav` (in `python/uav`) builds the Gymnasium classes around it.
//!
//! One file per wrapped area: [`envs`] (one task), [`vector`] (N copies in one call),
//! [`dynamics`] (the vehicle models), [`policy`] (trained policies), [`train`] (runs),
//! [`planner`] (chapter 3), [`errors`] (the exception classes).
#![deny(missing_docs)]

use pyo3::prelude::*;

pub mod dynamics;
pub mod envs;
pub mod errors;
pub mod json;
pub mod planner;
pub mod policy;
pub mod train;
pub mod vector;

/// The extension module.
#[pymodule]
fn _uav(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    envs::register(m)?;
    vector::register(m)?;
    dynamics::register(m)?;
    policy::register(m)?;
    train::register(m)?;
    planner::register(m)?;
    Ok(())
}
