//! The chapter-3 planners from Python: fly a scenario, train a Q-learning planner.

use std::path::PathBuf;

use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use uav_planner::{PlannerKind, RandomScenarioConfig, Scenario, TrainedPlanner, fly, make_planner, scenario_from_spec};

use crate::errors::{self, InternalError, planner_err, run_err};
use crate::json::json_to_py;

/// Flies one scenario — `spec` (`builtin:N`, `random:SEED` or a JSON file's path) or
/// `scenario_json` (the file's contents) — with `planner` (`astar`, `apf`, `qlearning`,
/// `pedestrian`; the learned ones need `policy`, a run directory of `uav train planner`).
/// Returns `(path, metrics)`: the `(steps + 1, 3)` positions (m) and the summary dict.
#[pyfunction]
#[pyo3(signature = (spec = None, scenario_json = None, planner = "astar", policy = None))]
pub fn fly_scenario<'py>(
    py: Python<'py>,
    spec: Option<&str>,
    scenario_json: Option<&str>,
    planner: &str,
    policy: Option<PathBuf>,
) -> PyResult<Bound<'py, PyTuple>> {
    let scenario = match (spec, scenario_json) {
        (Some(s), None) => scenario_from_spec(s, &RandomScenarioConfig::default()).map_err(planner_err)?,
        (None, Some(j)) => Scenario::from_json_str(j).map_err(planner_err)?,
        _ => return Err(errors::config("give a scenario as a spec string or as JSON, not both")),
    };
    let kind: PlannerKind = planner.parse().map_err(planner_err)?;
    let trained = policy.map(|p| TrainedPlanner::load(&p)).transpose().map_err(planner_err)?;
    let mut p = make_planner(kind, trained.as_ref()).map_err(planner_err)?;
    // Planners are not `Send`, so the flight (milliseconds) keeps the GIL.
    let result = fly(&scenario, p.as_mut());
    let rows: Vec<Vec<f64>> = result.path.iter().map(|v| vec![v.x, v.y, v.z]).collect();
    let path = PyArray2::from_vec2(py, &rows).map_err(|e| InternalError::new_err(e.to_string()))?;
    let mut metrics = result.to_json();
    metrics["planner"] = serde_json::Value::String(result.planner.clone());
    PyTuple::new(py, [path.into_any(), json_to_py(py, &metrics)?])
}

/// Trains a planner as `uav train planner` does and writes its run directory; returns
/// the summary (`run_dir`, `episodes`, `final_miss_rate`, ...).
#[pyfunction]
#[pyo3(signature = (reward = "pedestrian", episodes_per_phase = None, seed = 0, out = None, force = false, curriculum = "thesis"))]
#[allow(clippy::too_many_arguments)]
pub fn train_planner<'py>(
    py: Python<'py>,
    reward: &str,
    episodes_per_phase: Option<u64>,
    seed: u64,
    out: Option<PathBuf>,
    force: bool,
    curriculum: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let run = py
        .detach(|| {
            let silent = uav_run::progress::silent();
            uav_run::planner::train_planner(reward, curriculum, episodes_per_phase, seed, out, force, &silent)
        })
        .map_err(run_err)?;
    let v = serde_json::to_value(&run).map_err(|e| InternalError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

/// Adds the planner functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(fly_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(train_planner, m)?)?;
    Ok(())
}
