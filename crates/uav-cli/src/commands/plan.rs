//! `uav plan`: one scenario flown by a chapter-3 planner.

use std::path::PathBuf;

use clap::Args;
use uav_run::Result;

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The scenario: a JSON file, builtin:N or random:SEED.
    #[arg(long, value_name = "SPEC")]
    scenario: String,
    /// The planner: qlearning, pedestrian, astar or apf.
    #[arg(long)]
    planner: String,
    /// The run directory of a trained planner (for qlearning and pedestrian).
    #[arg(long, value_name = "RUN_DIR")]
    policy: Option<PathBuf>,
    /// Print the flight as JSON (success, collided, timed_out, path_length_m,
    /// min_clearance_m, steps, mean_decision_us).
    #[arg(long)]
    json: bool,
    /// Write path.csv and flight.json into this directory.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

pub fn run(args: PlanArgs) -> Result<()> {
    let v = uav_run::planner::plan(&args.scenario, &args.planner, args.policy.as_deref(), args.out.as_deref())?;
    if args.json {
        println!("{v}");
    } else {
        println!(
            "{}: success {}, collided {}, timed out {}, path {:.1} m, min clearance {:.2} m, {} steps, {:.2} us per decision",
            args.planner,
            v["success"],
            v["collided"],
            v["timed_out"],
            v["path_length_m"].as_f64().unwrap_or(f64::NAN),
            v["min_clearance_m"].as_f64().unwrap_or(f64::NAN),
            v["steps"],
            v["mean_decision_us"].as_f64().unwrap_or(f64::NAN)
        );
    }
    Ok(())
}
