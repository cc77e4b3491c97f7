//! The vehicle models of `uav-dynamics` for Python (`uav.dynamics`): each holds its
//! `state` as a float64 NumPy array, `derivative(x, u)` evaluates the model's right-hand
//! side, and `step(u, dt)` advances the state by `dt` seconds and returns it.

use nalgebra::{SVector, Vector3, Vector4};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use uav_dynamics::linear::{DiscreteLinear, LinearModel};
use uav_dynamics::models::fixed_wing_lateral::path_following_model;
use uav_dynamics::models::fixed_wing_linear::{
    LAT_INPUT_NAMES, LAT_STATE_NAMES, LON_INPUT_NAMES, LON_STATE_NAMES, lat_model, lon_model,
};
use uav_dynamics::models::formation::{FollowerConfig, FollowerModel};
use uav_dynamics::models::quadrotor::{self, QuadrotorInputs, QuadrotorState, STATE_LEN, Surface};
use uav_dynamics::models::quadrotor_params::QuadrotorParams;

use crate::envs::parse_json;
use crate::errors::{self, dyn_err};

fn vector<const N: usize>(what: &str, v: &[f64]) -> PyResult<SVector<f64, N>> {
    if v.len() != N {
        return Err(errors::StateError::new_err(format!("{what} has {} values, expected {N}", v.len())));
    }
    Ok(SVector::<f64, N>::from_column_slice(v))
}

fn check_dt(dt: f64) -> PyResult<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(errors::config(format!("invalid value for `dt`: {dt} (accepted: a finite number of seconds > 0)")))
    }
}

fn config<T: serde::de::DeserializeOwned + serde::Serialize + Default>(what: &str, json: &str) -> PyResult<T> {
    let given = parse_json(json)?;
    let mut merged = serde_json::to_value(T::default()).map_err(|e| errors::InternalError::new_err(e.to_string()))?;
    // The keys given override the defaults; unknown keys are refused by the config type.
    if let (Some(m), Some(g)) = (merged.as_object_mut(), given.as_object()) {
        for (k, v) in g {
            m.insert(k.clone(), v.clone());
        }
    }
    serde_json::from_value(merged).map_err(|e| errors::config(format!("{what} config: {e}")))
}

/// The 6-DOF quadrotor with first-order motors (eqs. 2.1-2.4). State (16): position NED
/// (m), attitude phi, theta, psi (rad), body velocity (m/s), body rates (rad/s), rotor
/// speeds (RPM). Input (4): rotor speed commands (RPM).
#[pyclass(module = "uav._uav")]
#[derive(Debug)]
pub struct Quadrotor {
    model: quadrotor::Quadrotor,
    state: QuadrotorState,
    ground: bool,
}

#[pymethods]
impl Quadrotor {
    /// A quadrotor with the parameters in `params_json` (the keys of `QuadrotorParams`;
    /// `{}` for the defaults), hovering at rest at the origin. With `ground`, the plane
    /// `z = 0` is solid (contact and touchdown).
    #[new]
    #[pyo3(signature = (params_json = "{}", ground = false))]
    fn new(params_json: &str, ground: bool) -> PyResult<Self> {
        let params: QuadrotorParams = config("quadrotor", params_json)?;
        let model = quadrotor::Quadrotor::new(params).map_err(dyn_err)?;
        let state = QuadrotorState::at_rest(Vector3::zeros(), 0.0, model.hover_rotor_speed());
        Ok(Self { model, state, ground })
    }

    /// The state, 16 values.
    #[getter]
    fn get_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.state.to_vector().as_slice())
    }

    #[setter]
    fn set_state(&mut self, x: Vec<f64>) -> PyResult<()> {
        self.state = QuadrotorState::from_vector(&vector::<STATE_LEN>("state", &x)?);
        Ok(())
    }

    /// The rotor speed that holds the vehicle in hover (RPM).
    #[getter]
    fn hover_rotor_speed(&self) -> f64 {
        self.model.hover_rotor_speed()
    }

    /// The default integration step (s).
    #[classattr]
    fn default_dt() -> f64 {
        quadrotor::DEFAULT_DT_S
    }

    /// `dx/dt` at state `x` with rotor speed commands `u`, in calm air.
    fn derivative<'py>(&self, py: Python<'py>, x: Vec<f64>, u: Vec<f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let s = QuadrotorState::from_vector(&vector::<STATE_LEN>("x", &x)?);
        let u: Vector4<f64> = vector::<4>("u", &u)?;
        let d = self.model.derivative(&s, &QuadrotorInputs::calm(u)).to_vector();
        Ok(PyArray1::from_slice(py, d.as_slice()))
    }

    /// One RK4 step of `dt` seconds with rotor speed commands `u`; returns the new state.
    fn step<'py>(&mut self, py: Python<'py>, u: Vec<f64>, dt: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        check_dt(dt)?;
        let u: Vector4<f64> = vector::<4>("u", &u)?;
        let surface = if self.ground { Surface::GROUND } else { Surface::NONE };
        self.model.step(&mut self.state, &QuadrotorInputs::calm(u), &surface, dt);
        Ok(self.get_state(py))
    }
}

/// A linear model with its exact discretisation for the last step length used.
#[derive(Debug, Clone)]
struct Lin<const N: usize, const M: usize> {
    model: LinearModel<N, M>,
    discrete: Option<DiscreteLinear<N, M>>,
    x: SVector<f64, N>,
}

impl<const N: usize, const M: usize> Lin<N, M> {
    fn new(model: LinearModel<N, M>) -> Self {
        Self { model, discrete: None, x: SVector::zeros() }
    }

    fn step(&mut self, u: &[f64], dt: f64) -> PyResult<()> {
        let u = vector::<M>("u", u)?;
        if self.discrete.as_ref().is_none_or(|d| d.dt != dt) {
            self.discrete = Some(self.model.discretize(dt).map_err(dyn_err)?);
        }
        self.x = self.discrete.as_ref().expect("set above").step(&self.x, &u);
        Ok(())
    }

    fn derivative(&self, x: &[f64], u: &[f64]) -> PyResult<Vec<f64>> {
        Ok(self.model.derivative(&vector::<N>("x", x)?, &vector::<M>("u", u)?).as_slice().to_vec())
    }

    fn matrices(&self) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let a = (0..N).map(|i| (0..N).map(|j| self.model.a[(i, j)]).collect()).collect();
        let b = (0..N).map(|i| (0..M).map(|j| self.model.b[(i, j)]).collect()).collect();
        (a, b)
    }
}

#[derive(Debug, Clone)]
enum AnyLin {
    L4x2(Lin<4, 2>),
    L5x2(Lin<5, 2>),
}

/// A linear fixed-wing model `x' = A x + B u`, stepped by its exact zero-order-hold
/// discretisation: `"fixed_wing_lateral"` (path following, eqs. 4.18-4.21), `"fixed_wing_lon"`
/// (eq. 5.32) or `"fixed_wing_lat"` (eq. 5.36). The state starts at zero (trim).
#[pyclass(module = "uav._uav")]
#[derive(Debug)]
pub struct LinearModelCore {
    lin: AnyLin,
    name: &'static str,
    state_names: Vec<&'static str>,
    input_names: Vec<&'static str>,
}

#[pymethods]
impl LinearModelCore {
    /// The model called `name`.
    #[new]
    fn new(name: &str) -> PyResult<Self> {
        let (lin, name, state_names, input_names) = match name {
            "fixed_wing_lateral" => (
                AnyLin::L4x2(Lin::new(path_following_model())),
                "fixed_wing_lateral",
                vec!["beta_rad", "p_rad_s", "r_rad_s", "psi_rad"],
                vec!["rudder_rad", "aileron_rad"],
            ),
            "fixed_wing_lon" => (
                AnyLin::L5x2(Lin::new(lon_model())),
                "fixed_wing_lon",
                LON_STATE_NAMES.to_vec(),
                LON_INPUT_NAMES.to_vec(),
            ),
            "fixed_wing_lat" => (
                AnyLin::L5x2(Lin::new(lat_model())),
                "fixed_wing_lat",
                LAT_STATE_NAMES.to_vec(),
                LAT_INPUT_NAMES.to_vec(),
            ),
            other => {
                return Err(errors::config(format!(
                    "unknown linear model {other:?} (accepted: fixed_wing_lateral, fixed_wing_lon, fixed_wing_lat)"
                )));
            }
        };
        Ok(Self { lin, name, state_names, input_names })
    }

    /// The model's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.name
    }

    /// The names (with units) of the state entries.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        self.state_names.clone()
    }

    /// The names of the inputs.
    #[getter]
    fn input_names(&self) -> Vec<&'static str> {
        self.input_names.clone()
    }

    /// The state.
    #[getter]
    fn get_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        match &self.lin {
            AnyLin::L4x2(l) => PyArray1::from_slice(py, l.x.as_slice()),
            AnyLin::L5x2(l) => PyArray1::from_slice(py, l.x.as_slice()),
        }
    }

    #[setter]
    fn set_state(&mut self, x: Vec<f64>) -> PyResult<()> {
        match &mut self.lin {
            AnyLin::L4x2(l) => l.x = vector::<4>("state", &x)?,
            AnyLin::L5x2(l) => l.x = vector::<5>("state", &x)?,
        }
        Ok(())
    }

    /// The state matrix `A`.
    #[getter]
    fn a<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (a, _) = self.matrices();
        PyArray2::from_vec2(py, &a).map_err(|e| errors::InternalError::new_err(e.to_string()))
    }

    /// The input matrix `B`.
    #[getter]
    fn b<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (_, b) = self.matrices();
        PyArray2::from_vec2(py, &b).map_err(|e| errors::InternalError::new_err(e.to_string()))
    }

    /// `A x + B u`.
    fn derivative<'py>(&self, py: Python<'py>, x: Vec<f64>, u: Vec<f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let d = match &self.lin {
            AnyLin::L4x2(l) => l.derivative(&x, &u)?,
            AnyLin::L5x2(l) => l.derivative(&x, &u)?,
        };
        Ok(PyArray1::from_vec(py, d))
    }

    /// Holds `u` for `dt` seconds (exact discretisation); returns the new state.
    fn step<'py>(&mut self, py: Python<'py>, u: Vec<f64>, dt: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        check_dt(dt)?;
        match &mut self.lin {
            AnyLin::L4x2(l) => l.step(&u, dt)?,
            AnyLin::L5x2(l) => l.step(&u, dt)?,
        }
        Ok(self.get_state(py))
    }
}

impl LinearModelCore {
    fn matrices(&self) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        match &self.lin {
            AnyLin::L4x2(l) => l.matrices(),
            AnyLin::L5x2(l) => l.matrices(),
        }
    }
}

/// A formation follower's point-mass kinematics (eqs. 4.22-4.33). State (6): position
/// x, y, z (m), speed (m/s), heading (rad), pitch (rad). Input (3): body acceleration
/// (m/s²), clipped to the follower's limits.
#[pyclass(module = "uav._uav")]
#[derive(Debug)]
pub struct Follower {
    model: FollowerModel,
    x: SVector<f64, 6>,
}

#[pymethods]
impl Follower {
    /// A follower with the config in `config_json` (the keys of `FollowerConfig`; `{}` for
    /// the defaults), at the origin heading north, level, at its lowest speed.
    #[new]
    #[pyo3(signature = (config_json = "{}"))]
    fn new(config_json: &str) -> PyResult<Self> {
        let c: FollowerConfig = config("follower", config_json)?;
        let model = FollowerModel::new(c).map_err(dyn_err)?;
        let x = FollowerModel::state(Vector3::zeros(), c.min_speed_mps, 0.0, 0.0);
        Ok(Self { model, x })
    }

    /// The state.
    #[getter]
    fn get_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.x.as_slice())
    }

    #[setter]
    fn set_state(&mut self, x: Vec<f64>) -> PyResult<()> {
        self.x = vector::<6>("state", &x)?;
        Ok(())
    }

    /// `dx/dt` at `x` with body acceleration `u`.
    fn derivative<'py>(&self, py: Python<'py>, x: Vec<f64>, u: Vec<f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let d = self.model.derivative(&vector::<6>("x", &x)?, &vector::<3>("u", &u)?);
        Ok(PyArray1::from_slice(py, d.as_slice()))
    }

    /// One RK4 step of `dt` seconds with `u` held; returns the new state.
    fn step<'py>(&mut self, py: Python<'py>, u: Vec<f64>, dt: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        check_dt(dt)?;
        self.x = self.model.step(&self.x, &vector::<3>("u", &u)?, dt);
        Ok(self.get_state(py))
    }
}

/// Adds the models to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Quadrotor>()?;
    m.add_class::<LinearModelCore>()?;
    m.add_class::<Follower>()?;
    Ok(())
}
