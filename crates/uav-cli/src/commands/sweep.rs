//! `uav sweep`: a grid of settings times a list of seeds, trained in parallel.

use std::path::PathBuf;

use clap::Args;
use uav_run::Result;

/// The sweep's arguments.
#[derive(Debug, Args)]
pub struct SweepArgs {
    #[arg(long, help = format!("The task or group: {}", super::task_names()))]
    task: String,
    /// The algorithm (default: the task's).
    #[arg(long)]
    algo: Option<String>,
    /// Seeds of every grid point: a range A..B (B excluded) or a list 0,3,7.
    #[arg(long, default_value = "0..5")]
    seeds: String,
    /// An axis of the grid, KEY=V1,V2,... (repeatable; values are TOML, an array's commas
    /// stay inside it), e.g. --set train.batch_size=64,128.
    #[arg(long = "set", value_name = "KEY=V1,V2")]
    sets: Vec<String>,
    /// Episodes of every run (sets train.max_episodes).
    #[arg(long)]
    episodes: Option<u64>,
    /// Environment steps of every run (sets train.total_steps).
    #[arg(long)]
    steps: Option<u64>,
    /// Runs trained at once (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// Where the runs go (default runs/sweep-<task>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print the rows as JSON.
    #[arg(long)]
    json: bool,
    /// No line per finished run.
    #[arg(long, short)]
    quiet: bool,
}

/// Runs the sweep and prints its table.
pub fn run(args: SweepArgs) -> Result<()> {
    let opts = uav_run::sweep::Options {
        out: args.out.unwrap_or_else(|| PathBuf::from("runs").join(format!("sweep-{}", args.task))),
        task: args.task,
        algo: args.algo,
        seeds: super::parse_seeds(&args.seeds, "--seeds")?,
        axes: args.sets,
        episodes: args.episodes,
        steps: args.steps,
        jobs: super::jobs(args.jobs)?,
        control: super::control(args.quiet),
    };
    let (rows, files) = uav_run::sweep::sweep(&opts)?;
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
    } else {
        print!("{}", uav_run::sweep::format_report(&rows, &files));
    }
    // Stopped early: the table and files are written for what finished, and the exit code
    // says the sweep is not done, as `uav train` and the reproductions say it.
    uav_run::grid::require_complete(rows.iter().map(|r| r.outcome))
}
