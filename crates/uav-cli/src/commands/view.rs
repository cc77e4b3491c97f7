//! `uav view` and `uav plot`: a run's recordings in the Rerun viewer, learning curves of
//! several runs in one PNG.

use std::path::PathBuf;

use clap::Args;
use uav_run::{Result, RunError};

#[derive(Debug, Args)]
pub struct ViewArgs {
    /// A run directory, an evaluation directory (RUN_DIR/eval/NAME), or an .rrd file (an
    /// .mcap file with --foxglove-layout).
    #[arg(value_name = "RUN_DIR")]
    target: PathBuf,
    /// Print the viewer command instead of starting it.
    #[arg(long)]
    print: bool,
    /// Print, for Foxglove, each MCAP log of the target with the layout file written beside
    /// it (`log.foxglove-layout.json`: Layouts -> Import from file), instead of starting
    /// the Rerun viewer.
    #[arg(long, conflicts_with = "print")]
    foxglove_layout: bool,
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Run directories (each with metrics.csv and config.toml).
    #[arg(value_name = "RUN_DIR", required = true, num_args = 1..)]
    runs: Vec<PathBuf>,
    /// The PNG to write.
    #[arg(long, default_value = "plot.png")]
    out: PathBuf,
    /// The metrics.csv column: return, success, length or a task metric.
    #[arg(long, default_value = "return")]
    column: String,
    /// Episodes in each run's moving average (>= 1).
    #[arg(long, default_value_t = uav_run::run_plots::WINDOW)]
    window: usize,
}

pub fn plot(args: PlotArgs) -> Result<()> {
    if args.window == 0 {
        return Err(RunError::usage("invalid value '0' for '--window' (accepted: an integer >= 1)"));
    }
    let out = uav_run::run_plots::overlay(&args.runs, &args.column, args.window, &args.out)?;
    println!("{}", out.display());
    Ok(())
}

/// `uav view`.
pub fn view(args: ViewArgs) -> Result<()> {
    if args.foxglove_layout {
        let logs = uav_run::view::foxglove_layouts(&args.target)?;
        let mut missing = 0;
        for (mcap, layout) in &logs {
            match layout {
                Some(layout) => println!("{}\t{}", mcap.display(), layout.display()),
                None => {
                    missing += 1;
                    eprintln!(
                        "warning: {} has no Foxglove layout beside it (it is written when the recording closes: was the run killed, or written by an older version?)",
                        mcap.display()
                    );
                }
            }
        }
        if missing == logs.len() {
            return Err(RunError::usage(format!("no MCAP log of '{}' has its Foxglove layout", args.target.display())));
        }
        return Ok(());
    }
    uav_run::view::view(&args.target, args.print)
}
