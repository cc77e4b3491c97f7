//! Training from Python through the same run machinery as `uav train`, so a run started
//! here writes exactly the run directory the command line writes.
//!
//! The run works on a thread of its own with the GIL released, while the calling thread
//! waits for it and, every few tens of milliseconds, takes the GIL to let Python run its
//! signal handlers. When one raises (Ctrl-C raises `KeyboardInterrupt`), the run's stop
//! token is raised: the run writes a checkpoint, marks itself `interrupted` and returns,
//! and the call returns its summary with `complete = False` (the Python side raises
//! `KeyboardInterrupt` from it, see `python/uav/training.py`). Every call has a token of
//! its own, so a process can interrupt one training and start another.

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

use pyo3::prelude::*;
use uav_run::config::Overrides;
use uav_run::eval::{self, EvalOptions};
use uav_run::progress::{Progress, lines, silent};
use uav_run::stop::StopToken;
use uav_run::train::{self, Control, TrainOptions};

use crate::errors::{InternalError, run_err};
use crate::json::json_to_py;

/// How often the waiting thread looks for pending signals.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

fn summary<'py>(py: Python<'py>, s: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(s).map_err(|e| InternalError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

fn progress(show: bool) -> Progress {
    if show { lines() } else { silent() }
}

/// Runs `work` on a worker thread with the GIL released; a Python exception raised by a
/// signal handler meanwhile raises `stop` (the work then ends early, cleanly). Returns what
/// the work returned; the pending exception is dropped, the caller reports the
/// interruption itself.
pub(crate) fn interruptible<T: Send>(py: Python<'_>, stop: &StopToken, work: impl FnOnce() -> T + Send) -> PyResult<T> {
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel();
        let worker = s.spawn(move || {
            let out = work();
            let _ = tx.send(());
            out
        });
        let mut rx = rx;
        loop {
            // The receiver travels into the GIL-free section and back: a shared reference
            // to it cannot cross threads.
            let (done, back) = py.detach(move || (rx.recv_timeout(SIGNAL_POLL), rx));
            rx = back;
            match done {
                Ok(()) | Err(mpsc::RecvTimeoutError::Disconnected) => break,
                Err(mpsc::RecvTimeoutError::Timeout) => {
                    if py.check_signals().is_err() {
                        stop.stop();
                    }
                }
            }
        }
        worker.join().map_err(|_| InternalError::new_err("the training thread panicked"))
    })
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
    let overrides = Overrides { file: config_file, algo, preset, seed, steps, episodes, sets, flag_sets: Vec::new() };
    let stop = StopToken::new();
    let control = Control { progress: self::progress(progress), label: String::new(), stop: stop.clone() };
    let opts = TrainOptions { out, force, control };
    let s = interruptible(py, &stop, || train::train(&task, &overrides, &opts))?.map_err(run_err)?;
    summary(py, &s)
}

/// Continues the run in `run_dir` from its newest checkpoint.
#[pyfunction]
#[pyo3(signature = (run_dir, progress = false))]
pub fn resume_run(py: Python<'_>, run_dir: PathBuf, progress: bool) -> PyResult<Bound<'_, PyAny>> {
    let stop = StopToken::new();
    let control = Control { progress: self::progress(progress), label: String::new(), stop: stop.clone() };
    let s = interruptible(py, &stop, || train::resume(&run_dir, &control))?.map_err(run_err)?;
    summary(py, &s)
}

/// Evaluates the policy of a run directory (as `uav eval RUN --scenario S --json`): `None`
/// takes the command's defaults (the task's scenario and episodes, seed 0; 20 episodes from
/// seed 1,000,000 for drawn references).
#[pyfunction]
#[pyo3(signature = (run_dir, episodes = None, seed = None, scenario = None))]
pub fn eval_run(
    py: Python<'_>,
    run_dir: PathBuf,
    episodes: Option<u32>,
    seed: Option<u64>,
    scenario: Option<String>,
) -> PyResult<Bound<'_, PyAny>> {
    let seed = seed.unwrap_or_else(|| eval::default_seed(scenario.as_deref()));
    let opts = EvalOptions { episodes, seed, scenario, ..EvalOptions::default() };
    let s = py.detach(|| eval::evaluate(&run_dir, &opts)).map_err(run_err)?;
    summary(py, &s)
}

/// Adds the training functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(train_run, m)?)?;
    m.add_function(wrap_pyfunction!(resume_run, m)?)?;
    m.add_function(wrap_pyfunction!(eval_run, m)?)?;
    Ok(())
}
