//! One environment of the task registry, stepped from Python.
//!
//! `EnvCore` is the Rust half of `uav.UavEnv` (a `gymnasium.Env` in `python/uav/envs.py`):
//! it owns the task, parses the action, steps, and hands back a fresh NumPy observation,
//! the reward, the two end flags and the info dict in one call.
//!
//! Actions: the tasks take actions in `[-1, 1]`; by default the Python environment shows
//! the task's physical range instead (`physical_action_bounds`, e.g. Pendulum's ±2 N·m),
//! so it is a drop-in for Gymnasium's own environments. `action_scale="normalized"` shows
//! `[-1, 1]`, the range the project's own policies output.

use std::sync::Mutex;

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use uav_rl::tasks::registry::{self, BoxedEnv, TASKS};
use uav_rl::{Env, EpisodeInfo, ResetOptions, Space};

use crate::errors::{self, ActionError, rl_err};

/// How an action as Python gives it becomes the task's action in `[-1, 1]`.
#[derive(Debug, Clone, PartialEq)]
pub enum ActionMap {
    /// The Python action is the task's action (normalized scale, discrete actions).
    Identity,
    /// Symmetric physical bounds `[-h, h]`: divide by `h` (exact when `h` is a power of
    /// two, as Pendulum's 2 N·m, so the task sees the very torque Gymnasium would).
    Symmetric(Vec<f32>),
    /// General bounds `[low, high]`: `2 (a - low) / (high - low) - 1`.
    Affine(Vec<f32>, Vec<f32>),
}

impl ActionMap {
    /// The map for `env` under `scale` (`"physical"` or `"normalized"`), and the action
    /// space Python shows.
    pub fn for_env(env: &dyn Env, scale: &str) -> PyResult<(Self, Space)> {
        let space = env.action_space();
        match (scale, &space) {
            ("normalized", _) | ("physical", Space::Discrete { .. }) => Ok((ActionMap::Identity, space)),
            ("physical", Space::Box { .. }) => {
                let (low, high) = env.physical_action_bounds();
                let shown = Space::Box { low: low.clone(), high: high.clone() };
                if low.iter().zip(&high).all(|(l, h)| *l == -1.0 && *h == 1.0) {
                    Ok((ActionMap::Identity, shown))
                } else if low.iter().zip(&high).all(|(l, h)| *l == -*h) {
                    Ok((ActionMap::Symmetric(high), shown))
                } else {
                    Ok((ActionMap::Affine(low, high), shown))
                }
            }
            (other, _) => Err(errors::config(format!(
                "invalid value for `action_scale`: {other:?} (accepted: \"physical\", \"normalized\")"
            ))),
        }
    }

    /// Maps `a` in place.
    #[inline]
    pub fn apply(&self, a: &mut [f32]) {
        match self {
            ActionMap::Identity => {}
            ActionMap::Symmetric(h) => a.iter_mut().zip(h).for_each(|(v, h)| *v /= h),
            ActionMap::Affine(lo, hi) => {
                a.iter_mut().zip(lo.iter().zip(hi)).for_each(|(v, (l, h))| *v = 2.0 * (*v - l) / (h - l) - 1.0)
            }
        }
    }
}

/// Reads one action from a Python object (a NumPy array of any float dtype, a list, a
/// number; an integer for a discrete space) into `buf`.
pub fn read_action(obj: &Bound<'_, PyAny>, space: &Space, buf: &mut [f32]) -> PyResult<()> {
    if let Space::Discrete { n } = space {
        let k: i64 = match obj.extract::<i64>() {
            Ok(k) => k,
            Err(_) => {
                let v: Vec<i64> = obj.extract().map_err(|_| {
                    ActionError::new_err(format!("a discrete action is an integer in 0..{n}, got {obj}"))
                })?;
                if v.len() != 1 {
                    return Err(ActionError::new_err(format!("a discrete action is one integer, got {obj}")));
                }
                v[0]
            }
        };
        if k < 0 || k as u64 >= *n as u64 {
            return Err(ActionError::new_err(format!("discrete action {k} is outside 0..{n}")));
        }
        buf[0] = k as f32;
        return Ok(());
    }
    let n = buf.len();
    let wrong = |got: usize| ActionError::new_err(format!("the action has {got} values, the action space {n}"));
    // Element reads, not a borrowed slice: an action has a handful of values, and a
    // borrow costs more than reading them (it is registered with NumPy's borrow tracking).
    if let Ok(a) = obj.cast::<PyArray1<f32>>() {
        if a.len() != n {
            return Err(wrong(a.len()));
        }
        for (i, b) in buf.iter_mut().enumerate() {
            *b = a.get_owned([i]).unwrap_or(f32::NAN);
        }
        return Ok(());
    }
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if a.len() != n {
            return Err(wrong(a.len()));
        }
        for (i, b) in buf.iter_mut().enumerate() {
            *b = a.get_owned([i]).unwrap_or(f64::NAN) as f32;
        }
        return Ok(());
    }
    if n == 1
        && let Ok(v) = obj.extract::<f64>()
    {
        buf[0] = v as f32;
        return Ok(());
    }
    let v: Vec<f64> = obj.extract().or_else(|_| {
        // Other array shapes and dtypes: let NumPy flatten them.
        let np = obj.py().import("numpy")?;
        np.call_method1("ravel", (obj,))?.call_method1("astype", ("float64",))?.extract::<Vec<f64>>()
    })?;
    if v.len() != n {
        return Err(wrong(v.len()));
    }
    buf.iter_mut().zip(&v).for_each(|(b, v)| *b = *v as f32);
    Ok(())
}

/// A space as the Python side builds it: `("box", low, high)` or `("discrete", n)`.
pub fn space_to_py<'py>(py: Python<'py>, space: &Space) -> PyResult<Bound<'py, PyTuple>> {
    match space {
        Space::Box { low, high } => PyTuple::new(
            py,
            [
                "box".into_pyobject(py)?.into_any(),
                PyArray1::from_slice(py, low).into_any(),
                PyArray1::from_slice(py, high).into_any(),
            ],
        ),
        Space::Discrete { n } => {
            PyTuple::new(py, ["discrete".into_pyobject(py)?.into_any(), n.into_pyobject(py)?.into_any()])
        }
    }
}

/// The observation for Python: a fresh float32 array, or an int for a discrete space.
pub fn obs_to_py<'py>(py: Python<'py>, space: &Space, obs: &[f32]) -> PyResult<Bound<'py, PyAny>> {
    match space {
        Space::Discrete { .. } => Ok((obs[0] as i64).into_pyobject(py)?.into_any()),
        Space::Box { .. } => Ok(PyArray1::from_slice(py, obs).into_any()),
    }
}

/// The info dict of a step: the task's named scalars, and at the end of an episode its
/// success (when the task has one) and episode metrics.
pub fn info_to_py<'py>(
    py: Python<'py>,
    info: &[(&'static str, f64)],
    episode: Option<(&EpisodeInfo, &[&'static str])>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in info {
        d.set_item(*k, *v)?;
    }
    if let Some((ep, names)) = episode {
        if let Some(s) = ep.success {
            d.set_item("success", s)?;
        }
        for (k, v) in names.iter().zip(&ep.metrics) {
            d.set_item(*k, *v)?;
        }
    }
    Ok(d)
}

/// Parses a JSON config given by the Python side.
pub fn parse_json(config_json: &str) -> PyResult<serde_json::Value> {
    serde_json::from_str(config_json).map_err(|e| errors::config(format!("config is not valid JSON: {e}")))
}

/// One task, built from the registry.
#[pyclass(module = "uav._uav")]
pub struct EnvCore {
    // A mutex only to make the class `Sync`; `&mut self` methods reach it without locking.
    env: Mutex<BoxedEnv>,
    obs: Vec<f32>,
    action: Vec<f32>,
    obs_space: Space,
    action_space: Space,
    task_action_space: Space,
    map: ActionMap,
    metric_names: Vec<&'static str>,
    name: &'static str,
}

impl std::fmt::Debug for EnvCore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnvCore").field("task", &self.name).field("map", &self.map).finish_non_exhaustive()
    }
}

impl EnvCore {
    fn env(&mut self) -> &mut BoxedEnv {
        self.env.get_mut().unwrap_or_else(|p| p.into_inner())
    }
}

#[pymethods]
impl EnvCore {
    /// Builds task `task` (its name or Gymnasium id) with a JSON config.
    #[new]
    #[pyo3(signature = (task, config_json = "{}", seed = 0, action_scale = "physical"))]
    fn new(task: &str, config_json: &str, seed: u64, action_scale: &str) -> PyResult<Self> {
        let spec = registry::info(task).map_err(rl_err)?;
        let env = registry::make(task, &parse_json(config_json)?, seed).map_err(rl_err)?;
        let (map, action_space) = ActionMap::for_env(env.as_ref(), action_scale)?;
        let obs_space = env.observation_space();
        let task_action_space = env.action_space();
        Ok(Self {
            obs: vec![0.0; obs_space.dim()],
            action: vec![0.0; task_action_space.dim()],
            metric_names: env.episode_metric_names(),
            env: Mutex::new(env),
            obs_space,
            action_space,
            task_action_space,
            map,
            name: spec.name,
        })
    }

    /// The task's command-line name.
    #[getter]
    fn name(&self) -> &'static str {
        self.name
    }

    /// The observation space as `("box", low, high)` or `("discrete", n)`.
    fn observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        space_to_py(py, &self.obs_space)
    }

    /// The action space Python sees (physical or normalized).
    fn action_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        space_to_py(py, &self.action_space)
    }

    /// Starts an episode; `state` sets the exact initial state. Returns `(obs, info)`.
    #[pyo3(signature = (seed = None, state = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        state: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let mut obs = std::mem::take(&mut self.obs);
        let r = self.env().reset(seed, &ResetOptions { state }, &mut obs);
        self.obs = obs;
        r.map_err(rl_err)?;
        let o = obs_to_py(py, &self.obs_space, &self.obs)?;
        let info = info_to_py(py, &[], None)?;
        PyTuple::new(py, [o, info.into_any()])
    }

    /// One step: `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
        read_action(action, &self.action_space, &mut self.action)?;
        self.map.apply(&mut self.action);
        let env = self.env.get_mut().unwrap_or_else(|p| p.into_inner());
        let out = env.step(&self.action, &mut self.obs);
        let ep = out.done().then(|| env.episode_info());
        let info = info_to_py(py, env.info(), ep.as_ref().map(|e| (e, self.metric_names.as_slice())))?;
        let o = obs_to_py(py, &self.obs_space, &self.obs)?;
        PyTuple::new(
            py,
            [
                o,
                out.reward.into_pyobject(py)?.into_any(),
                pyo3::types::PyBool::new(py, out.terminated).to_owned().into_any(),
                pyo3::types::PyBool::new(py, out.truncated).to_owned().into_any(),
                info.into_any(),
            ],
        )
    }

    /// The full simulator state (what `reset(options={"state": ...})` accepts).
    fn state<'py>(&mut self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.env().state())
    }

    /// The task's action in `[-1, 1]` that a Python action maps to (for tests and for
    /// feeding the project's own policies).
    fn task_action<'py>(&mut self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        read_action(action, &self.action_space, &mut self.action)?;
        self.map.apply(&mut self.action);
        Ok(PyArray1::from_slice(py, &self.action))
    }

    /// The task's own action space (`[-1, 1]` boxes).
    fn task_action_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        space_to_py(py, &self.task_action_space)
    }
}

/// Every registered task as `(name, gym_id, max_episode_steps, summary)`.
#[pyfunction]
pub fn tasks(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let rows: Vec<Bound<'_, PyTuple>> = TASKS
        .iter()
        .map(|t| {
            PyTuple::new(
                py,
                [
                    t.name.into_pyobject(py)?.into_any(),
                    t.gym_id.into_pyobject(py)?.into_any(),
                    t.max_episode_steps.into_pyobject(py)?.into_any(),
                    t.summary.into_pyobject(py)?.into_any(),
                ],
            )
        })
        .collect::<PyResult<_>>()?;
    PyList::new(py, rows)
}

/// Everything `train` accepts as `(name, algorithms, trains_by_tilt, members)`: every
/// task (no members), then every group of tasks trained together (its members' names).
#[pyfunction]
pub fn trainables(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let mut rows: Vec<Bound<'_, PyTuple>> = Vec::new();
    for t in TASKS {
        rows.push((t.name, t.algos.to_vec(), t.tilt, Vec::<&str>::new()).into_pyobject(py)?);
    }
    for g in registry::GROUPS {
        let members: Vec<&str> = g.members.iter().map(|(_, task)| *task).collect();
        let algos = registry::info(members[0]).map_err(rl_err)?.algos.to_vec();
        rows.push((g.name, algos, false, members).into_pyobject(py)?);
    }
    PyList::new(py, rows)
}

/// Adds the environment classes and functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<EnvCore>()?;
    m.add_function(wrap_pyfunction!(tasks, m)?)?;
    m.add_function(wrap_pyfunction!(trainables, m)?)?;
    Ok(())
}
