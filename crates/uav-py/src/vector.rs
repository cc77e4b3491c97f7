//! N copies of a task stepped in one call, the Rust half of `uav.VectorEnv` (a
//! `gymnasium.vector.VectorEnv` in `python/uav/vector.py`).
//!
//! Each call allocates the NumPy arrays it returns and the tasks write their observations
//! straight into them, with the GIL released: no intermediate buffer, and arrays a caller
//! keeps from an earlier step are never overwritten. Episodes restart as Gymnasium's
//! default `AutoresetMode.NEXT_STEP` does (the step after the one that ended an episode
//! resets that copy and reports its first observation, reward 0 and both flags false), or
//! with `same_step` as `AutoresetMode.SAME_STEP` (the ending step resets the copy at once
//! and reports the last observation and info under `final_obs` and `final_info`).
//! The info dict is Gymnasium's vector layout: each task scalar and, for the copies whose
//! episode ended, `success` and the episode metrics, as `(num_envs,)` arrays with `_key`
//! masks.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use uav_rl::tasks::registry::{self, BoxedEnv};
use uav_rl::{ResetOptions, Space};

use crate::envs::{ActionMap, parse_json, space_to_py};
use crate::errors::{self, ActionError, StateError, rl_err};

/// N copies of one task.
#[pyclass(module = "uav._uav")]
pub struct VectorCore {
    // A mutex only to make the class `Sync`; `&mut self` methods reach it without locking.
    envs: std::sync::Mutex<Vec<BoxedEnv>>,
    needs_reset: Vec<bool>,
    actions: Vec<f32>,
    obs_dim: usize,
    act_dim: usize,
    obs_space: Space,
    action_space: Space,
    map: ActionMap,
    metric_names: Vec<&'static str>,
    same_step: bool,
}

/// Per-copy info values in Gymnasium's vector layout: for each key a `(num_envs,)` array
/// and a `_key` mask saying which copies reported it this step.
struct InfoColumns {
    n: usize,
    columns: Vec<(&'static str, Vec<f64>, Vec<bool>)>,
    /// The copies whose episode ended (used for `final_info`).
    ended: Vec<bool>,
}

impl InfoColumns {
    fn new(n: usize) -> Self {
        Self { n, columns: Vec::new(), ended: vec![false; n] }
    }

    fn into_dict(self, py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        for (name, values, mask) in self.columns {
            if name == "success" {
                let v: Vec<bool> = values.iter().map(|x| *x != 0.0).collect();
                d.set_item(name, PyArray1::from_vec(py, v))?;
            } else {
                d.set_item(name, PyArray1::from_vec(py, values))?;
            }
            d.set_item(format!("_{name}"), PyArray1::from_vec(py, mask))?;
        }
        Ok(d)
    }

    fn set(&mut self, key: &'static str, i: usize, v: f64) {
        let col = match self.columns.iter().position(|c| c.0 == key) {
            Some(j) => &mut self.columns[j],
            None => {
                self.columns.push((key, vec![0.0; self.n], vec![false; self.n]));
                self.columns.last_mut().expect("just pushed")
            }
        };
        col.1[i] = v;
        col.2[i] = true;
    }
}

impl std::fmt::Debug for VectorCore {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VectorCore").field("num_envs", &self.needs_reset.len()).finish_non_exhaustive()
    }
}

#[pymethods]
impl VectorCore {
    /// `num_envs` copies of `task` with a JSON config; copy `i` is built with seed `seed + i`.
    #[new]
    #[pyo3(signature = (task, num_envs, config_json = "{}", seed = 0, action_scale = "physical", same_step = false))]
    fn new(
        task: &str,
        num_envs: usize,
        config_json: &str,
        seed: u64,
        action_scale: &str,
        same_step: bool,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(errors::config("invalid value for `num_envs`: 0 (accepted: an integer >= 1)"));
        }
        let config = parse_json(config_json)?;
        let envs: Vec<BoxedEnv> = (0..num_envs as u64)
            .map(|i| registry::make(task, &config, seed.wrapping_add(i)))
            .collect::<uav_rl::Result<_>>()
            .map_err(rl_err)?;
        let (map, action_space) = ActionMap::for_env(envs[0].as_ref(), action_scale)?;
        let obs_space = envs[0].observation_space();
        if matches!(obs_space, Space::Discrete { .. }) {
            return Err(errors::config(format!("task {task}: the vector environment needs a Box observation space")));
        }
        let act_dim = envs[0].action_space().dim();
        Ok(Self {
            needs_reset: vec![false; num_envs],
            actions: vec![0.0; num_envs * act_dim],
            obs_dim: obs_space.dim(),
            act_dim,
            obs_space,
            action_space,
            map,
            metric_names: envs[0].episode_metric_names(),
            same_step,
            envs: std::sync::Mutex::new(envs),
        })
    }

    /// The number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.needs_reset.len()
    }

    /// One copy's observation space, `("box", low, high)`.
    fn observation_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        space_to_py(py, &self.obs_space)
    }

    /// One copy's action space as Python sees it.
    fn action_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        space_to_py(py, &self.action_space)
    }

    /// Resets every copy (copy `i` with `seed + i` when a seed is given; `states[i]` sets
    /// its exact initial state). Returns `(obs, info)`.
    #[pyo3(signature = (seed = None, states = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        states: Option<Vec<Vec<f64>>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.needs_reset.len();
        if let Some(s) = &states
            && s.len() != n
        {
            return Err(StateError::new_err(format!("{} states for {n} environments", s.len())));
        }
        let obs = PyArray2::<f32>::zeros(py, [n, self.obs_dim], false);
        {
            let mut rw = obs.readwrite();
            let buf = rw.as_slice_mut().map_err(|e| errors::InternalError::new_err(e.to_string()))?;
            let envs = self.envs.get_mut().unwrap_or_else(|p| p.into_inner());
            for (i, (env, o)) in envs.iter_mut().zip(buf.chunks_exact_mut(self.obs_dim)).enumerate() {
                let options = ResetOptions { state: states.as_ref().map(|s| s[i].clone()) };
                env.reset(seed.map(|s| s.wrapping_add(i as u64)), &options, o).map_err(rl_err)?;
            }
        }
        self.needs_reset.iter_mut().for_each(|r| *r = false);
        PyTuple::new(py, [obs.into_any(), PyDict::new(py).into_any()])
    }

    /// Steps every copy with `actions` (float32, `(num_envs, action_dim)`; discrete
    /// indices as floats). Returns `(obs, rewards, terminated, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, actions: PyReadonlyArray2<'py, f32>) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.needs_reset.len();
        if actions.shape() != [n, self.act_dim] {
            return Err(ActionError::new_err(format!(
                "actions have shape {:?}, expected [{n}, {}]",
                actions.shape(),
                self.act_dim
            )));
        }
        match actions.as_slice() {
            Ok(s) => self.actions.copy_from_slice(s),
            Err(_) => self.actions.iter_mut().zip(actions.as_array().iter()).for_each(|(d, s)| *d = *s),
        }
        drop(actions);
        if let Space::Discrete { n: k } = self.action_space
            && let Some(bad) = self.actions.iter().find(|a| !(**a >= 0.0 && a.fract() == 0.0 && (**a as usize) < k))
        {
            return Err(ActionError::new_err(format!("discrete action {bad} is outside 0..{k}")));
        }
        for a in self.actions.chunks_exact_mut(self.act_dim) {
            self.map.apply(a);
        }
        let obs = PyArray2::<f32>::zeros(py, [n, self.obs_dim], false);
        let rewards = PyArray1::<f64>::zeros(py, n, false);
        let terminated = PyArray1::<bool>::zeros(py, n, false);
        let truncated = PyArray1::<bool>::zeros(py, n, false);
        let (metric_names, same_step) = (&self.metric_names, self.same_step);
        let mut final_obs = Vec::new();
        let (reset_error, infos, finals) = {
            let (mut o, mut r, mut te, mut tr) =
                (obs.readwrite(), rewards.readwrite(), terminated.readwrite(), truncated.readwrite());
            let internal = |e: numpy::AsSliceError| errors::InternalError::new_err(e.to_string());
            let (o, r, te, tr) = (
                o.as_slice_mut().map_err(internal)?,
                r.as_slice_mut().map_err(internal)?,
                te.as_slice_mut().map_err(internal)?,
                tr.as_slice_mut().map_err(internal)?,
            );
            let envs = self.envs.get_mut().unwrap_or_else(|p| p.into_inner());
            let (needs_reset, acts, od, ad) = (&mut self.needs_reset, &self.actions, self.obs_dim, self.act_dim);
            let final_obs = &mut final_obs;
            py.detach(move || {
                let mut err = None;
                let mut infos = InfoColumns::new(n);
                // SAME_STEP: the info of the step that ended an episode, and its last
                // observation, go under `final_info` / `final_obs`.
                let mut finals = InfoColumns::new(n);
                for (i, env) in envs.iter_mut().enumerate() {
                    let oi = &mut o[i * od..(i + 1) * od];
                    if needs_reset[i] {
                        if let Err(e) = env.reset(None, &ResetOptions::default(), oi) {
                            err.get_or_insert(e);
                        }
                        needs_reset[i] = false;
                        continue;
                    }
                    let out = env.step(&acts[i * ad..(i + 1) * ad], oi);
                    r[i] = out.reward;
                    te[i] = out.terminated;
                    tr[i] = out.truncated;
                    let cols = if same_step && out.done() { &mut finals } else { &mut infos };
                    for (k, v) in env.info() {
                        cols.set(k, i, *v);
                    }
                    if out.done() {
                        let ep = env.episode_info();
                        if let Some(s) = ep.success {
                            cols.set("success", i, f64::from(u8::from(s)));
                        }
                        for (k, v) in metric_names.iter().zip(&ep.metrics) {
                            cols.set(k, i, *v);
                        }
                    }
                    if same_step && out.done() {
                        if final_obs.is_empty() {
                            final_obs.resize(n * od, 0.0);
                        }
                        final_obs[i * od..(i + 1) * od].copy_from_slice(oi);
                        finals.ended[i] = true;
                        if let Err(e) = env.reset(None, &ResetOptions::default(), oi) {
                            err.get_or_insert(e);
                        }
                    } else {
                        needs_reset[i] = out.done();
                    }
                }
                (err, infos, finals)
            })
        };
        if let Some(e) = reset_error {
            return Err(rl_err(e));
        }
        let info = infos.into_dict(py)?;
        if finals.ended.iter().any(|e| *e) {
            let mask = PyArray1::from_slice(py, &finals.ended);
            let fo = PyArray1::from_vec(py, final_obs).reshape([n, self.obs_dim])?;
            info.set_item("final_obs", fo)?;
            info.set_item("_final_obs", mask.clone())?;
            info.set_item("final_info", finals.into_dict(py)?)?;
            info.set_item("_final_info", mask)?;
        }
        PyTuple::new(
            py,
            [obs.into_any(), rewards.into_any(), terminated.into_any(), truncated.into_any(), info.into_any()],
        )
    }

    /// Every copy's full simulator state, `(num_envs, state_dim)` float64.
    fn states<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let envs = self.envs.get_mut().unwrap_or_else(|p| p.into_inner());
        let rows: Vec<Vec<f64>> = envs.iter().map(|e| e.state()).collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| errors::InternalError::new_err(e.to_string()))
    }
}

/// Adds the vector environment to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<VectorCore>()
}
