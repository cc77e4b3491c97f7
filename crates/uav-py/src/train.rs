//! Training from Python through the same run orchestration as `uav train`, so a run
//! started here writes exactly the run directory the command line writes.
//!
//! The GIL is released for the whole run. Ctrl-C reaches the run the way it reaches
//! `uav train`: the run stops at the next step, writes a checkpoint and marks itself
//! `interrupted` (resumable); the Python side then restores its own SIGINT handler and
//! raises `KeyboardInterrupt` (see `python/uav/training.py`).

use std::path::PathBuf;

use pyo3::prelude::*;
use uav_cli::config::Overrides;
use uav_cli::run::{self, TrainOptions};

use crate::errors::{InternalError, cli_err};
use crate::json::json_to_py;

fn summary<'py>(py: Python<'py>, s: &run::TrainSummary) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(s).map_err(|e| InternalError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

/// Starts a run of `task`; `sets` are `KEY=VALUE` overrides as `uav train --set` takes
/// them. Returns the summary (`run_dir`, `complete`, `steps`, `final_mean_return`, `wall_s`).
#[pyfunction]
#[pyo3(signature = (task, algo = None, seed = None, sets = Vec::new(), out = None, force = false, preset = None, steps = None, episodes = None, config_file = None, progress = false))]
#[allow(clippy::too_many_arguments)]
pub fn train_run<'py>(
    py: Python<'py>,
    task: String,
    algo: Option<String>,
    seed: Option<u64>,
    sets: Vec<String>,
    out: Option<PathBuf>,
    force: bool,
    preset: Option<String>,
    steps: Option<u64>,
    episodes: Option<u64>,
    config_file: Option<PathBuf>,
    progress: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let overrides = Overrides { file: config_file, algo, preset, seed, steps, episodes, sets };
    let opts = TrainOptions { out, force, progress, bar: None };
    let s = py.detach(|| run::train_new(&task, &overrides, &opts)).map_err(cli_err)?;
    summary(py, &s)
}

/// Continues the run in `run_dir` from its newest checkpoint.
#[pyfunction]
#[pyo3(signature = (run_dir, progress = false))]
pub fn resume_run(py: Python<'_>, run_dir: PathBuf, progress: bool) -> PyResult<Bound<'_, PyAny>> {
    let s = py.detach(|| run::resume(&run_dir, progress)).map_err(cli_err)?;
    summary(py, &s)
}

/// Evaluates the policy of a run directory (as `uav eval RUN --json`).
#[pyfunction]
#[pyo3(signature = (run_dir, episodes = 10, seed = 0))]
pub fn eval_run(py: Python<'_>, run_dir: PathBuf, episodes: u32, seed: u64) -> PyResult<Bound<'_, PyAny>> {
    let s = py.detach(|| run::eval(&run_dir, episodes, seed)).map_err(cli_err)?;
    let v = serde_json::to_value(&s).map_err(|e| InternalError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

/// Adds the training functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(train_run, m)?)?;
    m.add_function(wrap_pyfunction!(resume_run, m)?)?;
    m.add_function(wrap_pyfunction!(eval_run, m)?)?;
    Ok(())
}
