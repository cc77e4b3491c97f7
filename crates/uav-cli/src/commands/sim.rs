//! `uav sim`: a model under its classic controller, its state as CSV.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, ValueEnum};
use uav_run::sim::{self, FaultRequest, SimError, SimModel, SimRequest};

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ModelArg {
    Quadrotor,
    FixedWingLateral,
    FixedWingLon,
    FixedWingLat,
    Formation,
}

impl From<ModelArg> for SimModel {
    fn from(m: ModelArg) -> Self {
        match m {
            ModelArg::Quadrotor => SimModel::Quadrotor,
            ModelArg::FixedWingLateral => SimModel::FixedWingLateral,
            ModelArg::FixedWingLon => SimModel::FixedWingLon,
            ModelArg::FixedWingLat => SimModel::FixedWingLat,
            ModelArg::Formation => SimModel::Formation,
        }
    }
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum FaultKind {
    /// Loss of effectiveness: the deflection is scaled by --fault-value in [0, 1].
    Loe,
    /// Stuck at --fault-value degrees.
    Stuck,
    /// Driven to its limit at its rate limit.
    HardOver,
    /// No longer driven: relaxes toward zero deflection.
    Floating,
}

#[derive(Debug, Args)]
pub struct SimArgs {
    /// The model to run.
    #[arg(value_enum)]
    model: ModelArg,
    /// The scenario (see above); defaults to the model's first.
    #[arg(long)]
    scenario: Option<String>,
    /// Simulated duration in seconds; defaults to the scenario's own.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    duration: Option<f64>,
    /// Seed of every random draw (wind, sensor noise, random leader paths).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Write the CSV here (atomically); without it the CSV goes to standard output.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// An actuator fault (fixed-wing-lon and fixed-wing-lat only).
    #[arg(long, value_enum)]
    fault: Option<FaultKind>,
    /// The faulty actuator: elevator (lon), aileron or rudder (lat). Defaults to elevator
    /// for the lon model and rudder for the lat model.
    #[arg(long, requires = "fault")]
    fault_actuator: Option<String>,
    /// When the fault starts, in seconds.
    #[arg(long, default_value_t = 10.0, requires = "fault", value_name = "SECONDS")]
    fault_time: f64,
    /// For loe: the remaining effectiveness in [0, 1] (0.25 = 75 % loss); for stuck: the
    /// deflection in degrees. Defaults: the thesis's faults (elevator -80 %, aileron -75 %,
    /// rudder -70 %, rudder stuck at 5 deg).
    #[arg(long, requires = "fault")]
    fault_value: Option<f64>,
}

pub fn run(args: SimArgs) -> ExitCode {
    let model = SimModel::from(args.model);
    let fault = args.fault.map(|kind| FaultRequest {
        kind: match kind {
            FaultKind::Loe => "loe",
            FaultKind::Stuck => "stuck",
            FaultKind::HardOver => "hard-over",
            FaultKind::Floating => "floating",
        }
        .to_string(),
        actuator: args
            .fault_actuator
            .clone()
            .unwrap_or_else(|| if model == SimModel::FixedWingLon { "elevator" } else { "rudder" }.into()),
        time_s: args.fault_time,
        value: args.fault_value,
    });
    let req = SimRequest {
        model,
        scenario: args.scenario.unwrap_or_else(|| model.scenarios()[0].to_string()),
        duration_s: args.duration,
        seed: args.seed,
        fault,
    };
    let trace = match sim::run(&req) {
        Ok(t) => t,
        Err(e @ (SimError::BadOption { .. } | SimError::Dynamics(_))) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let written = match &args.out {
        Some(path) => trace.write_csv_file(path).map_err(|e| format!("cannot write '{}': {e}", path.display())),
        None => trace.write_csv(std::io::stdout().lock()).map_err(|e| format!("cannot write the CSV: {e}")),
    };
    if let Err(msg) = written {
        eprintln!("error: {msg}");
        return ExitCode::from(1);
    }
    eprintln!("{} / {}: {} rows", model.name(), req.scenario, trace.rows.len());
    for (k, v) in &trace.summary {
        eprintln!("  {k}: {v:.6}");
    }
    if let Some(path) = &args.out {
        eprintln!("wrote {}", path.display());
    }
    ExitCode::SUCCESS
}
