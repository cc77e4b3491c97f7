//! A trained policy (`policy.safetensors` + `policy.json`) acting from Python.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use uav_rl::policy;

use crate::errors::{ActionError, rl_err};
use crate::json::json_to_py;

/// A policy loaded from its files.
#[pyclass(name = "Policy", module = "uav")]
#[derive(Debug)]
pub struct PolicyCore {
    // A mutex only to make the class `Sync`; `&mut self` methods reach it without locking.
    inner: std::sync::Mutex<policy::Policy>,
    meta: policy::PolicyMeta,
}

impl PolicyCore {
    fn run<'py>(&mut self, py: Python<'py>, obs: &Bound<'py, PyAny>, physical: bool) -> PyResult<Bound<'py, PyAny>> {
        let (od, ad) = (self.meta.obs_dim, self.meta.action_dim);
        let p = self.inner.get_mut().unwrap_or_else(|e| e.into_inner());
        let mut act = |o: &[f32], a: &mut [f32]| if physical { p.act_physical(o, a) } else { p.act(o, a) };
        let np = py.import("numpy")?;
        let arr = np.call_method1("ascontiguousarray", (obs, "float32"))?;
        if let Ok(a) = arr.cast::<PyArray1<f32>>() {
            let a: PyReadonlyArray1<f32> = a.readonly();
            if a.len() != od {
                return Err(ActionError::new_err(format!("observation has {} values, the policy takes {od}", a.len())));
            }
            let mut out = vec![0.0f32; ad];
            act(a.as_slice().expect("contiguous"), &mut out);
            return Ok(PyArray1::from_vec(py, out).into_any());
        }
        if let Ok(a) = arr.cast::<PyArray2<f32>>() {
            let a: PyReadonlyArray2<f32> = a.readonly();
            let [n, d] = [a.shape()[0], a.shape()[1]];
            if d != od {
                return Err(ActionError::new_err(format!("observations have {d} columns, the policy takes {od}")));
            }
            let out = PyArray2::<f32>::zeros(py, [n, ad], false);
            {
                let mut w = out.readwrite();
                let dst = w.as_slice_mut().expect("fresh array");
                for (o, a) in a.as_slice().expect("contiguous").chunks_exact(od).zip(dst.chunks_exact_mut(ad)) {
                    act(o, a);
                }
            }
            return Ok(out.into_any());
        }
        Err(ActionError::new_err("observations are one observation (1-D) or a batch (2-D)"))
    }
}

#[pymethods]
impl PolicyCore {
    /// Loads a policy: a run directory, the stem `.../policy`, or either file.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let p = policy::Policy::load(&path).map_err(rl_err)?;
        Ok(Self { meta: p.meta.clone(), inner: std::sync::Mutex::new(p) })
    }

    /// The action in `[-1, 1]` for one observation (1-D) or a batch (2-D), float32.
    fn act<'py>(&mut self, py: Python<'py>, obs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.run(py, obs, false)
    }

    /// The action scaled to the task's physical bounds (what `uav.make`'s environments take
    /// by default).
    fn act_physical<'py>(&mut self, py: Python<'py>, obs: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.run(py, obs, true)
    }

    /// `policy.json` as a dict.
    #[getter]
    fn meta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(&self.meta).map_err(|e| crate::errors::InternalError::new_err(e.to_string()))?;
        json_to_py(py, &v)
    }

    /// Observation width.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.meta.obs_dim
    }

    /// Action width.
    #[getter]
    fn action_dim(&self) -> usize {
        self.meta.action_dim
    }
}

/// Adds the policy class to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PolicyCore>()
}
