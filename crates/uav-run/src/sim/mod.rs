//! `uav sim`: run a model under its classic controller and write its state as CSV.
//!
//! Each model has one file here that turns a [`SimRequest`] into a [`Trace`]; this file
//! holds what they share: the request, the trace, the errors and the CSV writer.

use std::fmt;
use std::io::Write;
use std::path::Path;

pub mod fixed_wing;
pub mod formation;
pub mod quadrotor;

/// The models `uav sim` can run, as named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimModel {
    /// The quadrotor 6-DOF model under its cascaded controller.
    Quadrotor,
    /// The fixed-wing lateral path-following model (4.18–4.21) under its PID yaw loop.
    FixedWingLateral,
    /// The fixed-wing longitudinal model (5.29–5.32) under the altitude PID.
    FixedWingLon,
    /// The fixed-wing lateral model (5.33–5.36) under the heading/roll PID.
    FixedWingLat,
    /// One leader and four followers in the triangle formation.
    Formation,
}

impl SimModel {
    /// Every model with its command-line name.
    pub const ALL: [(SimModel, &'static str); 5] = [
        (SimModel::Quadrotor, "quadrotor"),
        (SimModel::FixedWingLateral, "fixed-wing-lateral"),
        (SimModel::FixedWingLon, "fixed-wing-lon"),
        (SimModel::FixedWingLat, "fixed-wing-lat"),
        (SimModel::Formation, "formation"),
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(m, _)| *m == self).map(|(_, n)| *n).unwrap_or("?")
    }

    /// The scenarios this model accepts; the first is the default.
    pub fn scenarios(self) -> &'static [&'static str] {
        match self {
            SimModel::Quadrotor => quadrotor::SCENARIOS,
            SimModel::FixedWingLateral => fixed_wing::LATERAL_SCENARIOS,
            SimModel::FixedWingLon => fixed_wing::LON_SCENARIOS,
            SimModel::FixedWingLat => fixed_wing::LAT_SCENARIOS,
            SimModel::Formation => formation::SCENARIOS,
        }
    }

    /// Whether `--fault` and its companions apply to this model.
    pub fn accepts_faults(self) -> bool {
        matches!(self, SimModel::FixedWingLon | SimModel::FixedWingLat)
    }
}

/// An actuator fault requested on the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultRequest {
    /// `loe`, `stuck`, `hard-over` or `floating`.
    pub kind: String,
    /// The actuator: `elevator` for the lon model; `aileron` or `rudder` for the lat model.
    pub actuator: String,
    /// When the fault starts (s).
    pub time_s: f64,
    /// For `loe`: the remaining effectiveness in [0, 1] (0.25 means a 75 % loss).
    /// For `stuck`: the stuck deflection (deg). Unused for the other kinds.
    pub value: Option<f64>,
}

/// Everything `uav sim` was asked, already parsed; a model's `run` validates what is
/// specific to it.
#[derive(Debug, Clone, PartialEq)]
pub struct SimRequest {
    /// The model to run.
    pub model: SimModel,
    /// The scenario, one of [`SimModel::scenarios`].
    pub scenario: String,
    /// Simulated duration (s); `None` takes the scenario's default.
    pub duration_s: Option<f64>,
    /// Seed for every random draw (wind, noise, random leader trajectories).
    pub seed: u64,
    /// An actuator fault, for the models that accept one.
    pub fault: Option<FaultRequest>,
}

/// A simulated run: one row per logged instant, columns named with their units.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Column names such as `t_s`, `x_m`, `phi_rad`.
    pub columns: Vec<String>,
    /// Rows of `columns.len()` values each.
    pub rows: Vec<Vec<f64>>,
    /// A few figures that sum the run up (final error, settling time...), printed at the end.
    pub summary: Vec<(String, f64)>,
}

impl Trace {
    /// An empty trace with these columns.
    pub fn new(columns: &[&str]) -> Self {
        Self { columns: columns.iter().map(|c| c.to_string()).collect(), rows: Vec::new(), summary: Vec::new() }
    }

    /// Appends a row; its length must match the columns.
    pub fn push(&mut self, row: Vec<f64>) {
        debug_assert_eq!(row.len(), self.columns.len());
        self.rows.push(row);
    }

    /// Writes the trace as CSV with a header line. Values are written with Rust's
    /// shortest round-trip formatting, so reading them back gives the same bits.
    pub fn write_csv(&self, mut w: impl Write) -> std::io::Result<()> {
        writeln!(w, "{}", self.columns.join(","))?;
        let mut line = String::new();
        for row in &self.rows {
            line.clear();
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                line.push_str(&v.to_string());
            }
            writeln!(w, "{line}")?;
        }
        Ok(())
    }

    /// Writes the CSV to `path` through a temporary file and a rename, so an interrupted
    /// run never leaves a truncated file behind.
    pub fn write_csv_file(&self, path: &Path) -> std::io::Result<()> {
        let tmp = path.with_extension("csv.partial");
        {
            let f = std::fs::File::create(&tmp)?;
            let mut w = std::io::BufWriter::new(f);
            self.write_csv(&mut w)?;
            w.flush()?;
        }
        std::fs::rename(&tmp, path)
    }
}

/// Why a simulation could not run.
#[derive(Debug)]
pub enum SimError {
    /// A command-line value that this model does not accept (exit code 2).
    BadOption {
        /// The option as typed, e.g. `--fault`.
        option: &'static str,
        /// The value given.
        value: String,
        /// What is accepted.
        accepted: String,
    },
    /// A model refused its configuration (exit code 2: the input was wrong).
    Dynamics(uav_dynamics::DynamicsError),
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::BadOption { option, value, accepted } => {
                write!(f, "invalid value '{value}' for '{option}' (accepted: {accepted})")
            }
            SimError::Dynamics(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SimError {}

impl From<uav_dynamics::DynamicsError> for SimError {
    fn from(e: uav_dynamics::DynamicsError) -> Self {
        SimError::Dynamics(e)
    }
}

/// Checks a requested duration against `(0, max]`, or returns the default.
pub fn duration_or(req: &SimRequest, default_s: f64, max_s: f64) -> Result<f64, SimError> {
    match req.duration_s {
        None => Ok(default_s),
        Some(d) if d.is_finite() && d > 0.0 && d <= max_s => Ok(d),
        Some(d) => Err(SimError::BadOption {
            option: "--duration",
            value: d.to_string(),
            accepted: format!("a number of seconds in (0, {max_s}]"),
        }),
    }
}

/// Runs the requested simulation.
pub fn run(req: &SimRequest) -> Result<Trace, SimError> {
    if !req.model.scenarios().contains(&req.scenario.as_str()) {
        return Err(SimError::BadOption {
            option: "--scenario",
            value: req.scenario.clone(),
            accepted: format!("for {}: {}", req.model.name(), req.model.scenarios().join(", ")),
        });
    }
    if req.fault.is_some() && !req.model.accepts_faults() {
        return Err(SimError::BadOption {
            option: "--fault",
            value: req.fault.as_ref().map(|f| f.kind.clone()).unwrap_or_default(),
            accepted: "faults only on fixed-wing-lon and fixed-wing-lat".into(),
        });
    }
    match req.model {
        SimModel::Quadrotor => quadrotor::run(req),
        SimModel::FixedWingLateral => fixed_wing::run_lateral(req),
        SimModel::FixedWingLon => fixed_wing::run_lon(req),
        SimModel::FixedWingLat => fixed_wing::run_lat(req),
        SimModel::Formation => formation::run(req),
    }
}
