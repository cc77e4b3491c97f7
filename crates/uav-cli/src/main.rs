//! The `uav` command: argument parsing, printing and exit codes. The work is the run
//! machinery's (`uav_run`).
//!
//! Exit codes: 0 done, 1 a failure while running, 2 bad usage or bad input files, 130 a
//! training stopped by Ctrl-C, SIGTERM or SIGHUP (resumable from its checkpoint).

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use uav_run::Result;

mod commands;
mod progress;
mod signals;

use commands::{bench, eval, export, plan, reproduce, sim, sweep, train, view};

/// UAV path planning and control: simulate, train, evaluate and benchmark the thesis's systems.
#[derive(Debug, Parser)]
#[command(name = "uav", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a model under its classic controller and write its state as CSV.
    ///
    /// Scenarios per model (the first is the default):
    ///   quadrotor:           hover, waypoint
    ///   fixed-wing-lateral:  yaw-step (the path-following model, eqs. 4.18-4.21)
    ///   fixed-wing-lon:      altitude-step (eqs. 5.29-5.32), faults on `elevator`
    ///   fixed-wing-lat:      heading-step (eqs. 5.33-5.36), faults on `aileron` or `rudder`
    ///   formation:           circle, sine, random-2d, random-3d, growing-circle (leader path)
    #[command(verbatim_doc_comment)]
    Sim(sim::SimArgs),
    /// Train an agent and write a run directory (config, metrics, checkpoints, policy).
    ///
    /// Config precedence: the preset, then --config FILE, then --algo/--seed/--steps and
    /// the flags that stand for settings (--buffer, --tilt, --robust-terms), then each --set
    /// KEY=VALUE in order. Ctrl-C stops with a checkpoint (exit code 130); --resume DIR
    /// continues from it and ends with the same policy bytes as an uninterrupted run.
    Train(train::TrainArgs),
    /// Evaluate the policy of a run directory with deterministic actions beside its task's
    /// classical controllers, or, as `uav eval planner RUN_DIR`, a trained planner beside
    /// the guided planner, A* and APF on worlds of a family (--family, --count, --seed).
    Eval(eval::EvalArgs),
    /// Fly one scenario with a planner (chapter 3).
    ///
    /// SPEC is a scenario file (JSON), builtin:N (N = 1, 2, 3) or random:SEED.
    Plan(plan::PlanArgs),
    /// Reproduce a result of the thesis and print it beside the thesis's figures.
    Reproduce(reproduce::ReproduceArgs),
    /// Train a grid of settings times a list of seeds in parallel, one run per core.
    ///
    /// Each run is exactly what `uav train TASK --algo A --seed S --set K=V ...` writes.
    /// Running the same sweep again reuses complete runs and resumes interrupted ones.
    Sweep(sweep::SweepArgs),
    /// Measure throughput: physics steps per second of every model, training throughput,
    /// what logging costs.
    Bench(bench::BenchArgs),
    /// Open a run's Rerun recording (its `log.rrd`, or an evaluation's) in the Rerun viewer.
    ///
    /// The viewer is the `rerun` command of `pip install rerun-sdk==0.36.*`; when it is
    /// missing, this says how to install it. Foxglove opens the run's `log.mcap` directly.
    View(view::ViewArgs),
    /// Plot a metrics.csv column of several runs against the episode: runs that differ
    /// only by seed are one line (the mean) with a band (lowest to highest run).
    Plot(view::PlotArgs),
    /// Export a run's policy for a flight controller or another runtime: dependency-free
    /// C99, a no_std Rust module or an ONNX model, with test vectors.
    ///
    /// An ftc directory exports both agents, into OUT/lon and OUT/lat.
    Export(export::ExportArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Sim(args) => sim::run(args),
        Command::Train(args) => exit(train::run(args)),
        Command::Eval(args) => report(eval::run(args)),
        Command::Plan(args) => report(plan::run(args)),
        Command::Reproduce(args) => report(reproduce::run(args)),
        Command::Sweep(args) => report(sweep::run(args)),
        Command::Bench(args) => bench::run(args),
        Command::View(args) => report(view::view(args)),
        Command::Plot(args) => report(view::plot(args)),
        Command::Export(args) => export::run(args),
    }
}

fn report(result: Result<()>) -> ExitCode {
    exit(result.map(|()| ExitCode::SUCCESS))
}

fn exit(result: Result<ExitCode>) -> ExitCode {
    match result {
        Ok(code) => code,
        Err(e) if e.is_interrupted() => {
            eprintln!("{e}");
            ExitCode::from(signals::INTERRUPTED)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_usage() { 2 } else { 1 })
        }
    }
}
