//! The `uav` command. Parsing only: the work lives in the `uav_cli` library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use uav_run::config::Overrides;
use uav_run::run::{self, Control, TrainOptions};
use uav_run::sim::{self, FaultRequest, SimError, SimModel, SimRequest};
use uav_run::{Result, RunError};

mod progress;
mod signals;

/// How this process's work reports and stops: bars or plain lines on standard error
/// (nothing when `quiet`), stopped by Ctrl-C.
fn control(quiet: bool) -> Control {
    Control { progress: progress::for_stderr(quiet), label: String::new(), stop: signals::stop_token() }
}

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
    Sim(SimArgs),
    /// Train an agent and write a run directory (config, metrics, checkpoints, policy).
    ///
    /// Config precedence: the preset, then --config FILE, then --algo/--seed/--steps,
    /// then each --set KEY=VALUE in order. Ctrl-C stops with a checkpoint; --resume DIR
    /// continues from it and ends with the same policy bytes as an uninterrupted run.
    Train(TrainArgs),
    /// Evaluate the policy of a run directory with deterministic actions, or, as
    /// `uav eval planner RUN_DIR`, a trained planner beside A* and APF on random scenarios.
    Eval(EvalArgs),
    /// Fly one scenario with a planner (chapter 3).
    ///
    /// SPEC is a scenario file (JSON), builtin:N (N = 1, 2, 3) or random:SEED.
    Plan(PlanArgs),
    /// Reproduce a result of the thesis and print it beside the thesis's figures.
    Reproduce(ReproduceArgs),
    /// Train a grid of settings times a list of seeds in parallel, one run per core.
    ///
    /// Each run is exactly what `uav train TASK --algo A --seed S --set K=V ...` writes.
    /// Running the same sweep again reuses complete runs and resumes interrupted ones.
    Sweep(SweepArgs),
    /// Measure physics steps per second of every model on one core.
    Bench(BenchArgs),
    /// Open a run's Rerun recording (its `log.rrd`, or an evaluation's) in the Rerun viewer.
    ///
    /// The viewer is the `rerun` command of `pip install rerun-sdk==0.36.*`; when it is
    /// missing, this says how to install it. Foxglove opens the run's `log.mcap` directly.
    View(ViewArgs),
    /// Plot a metrics.csv column of several runs against the episode: runs that differ
    /// only by seed are one line (the mean) with a band (lowest to highest run).
    Plot(PlotArgs),
    /// Export a run's policy for a flight controller or another runtime: dependency-free
    /// C99, a no_std Rust module or an ONNX model, with test vectors.
    ///
    /// An ftc directory exports both agents, into OUT/lon and OUT/lat.
    Export(ExportArgs),
}

#[derive(Debug, Args)]
struct ExportArgs {
    /// A run directory of `uav train` (policy.safetensors and policy.json), or an ftc
    /// directory (lon/ and lat/).
    #[arg(value_name = "RUN_DIR")]
    run: PathBuf,
    /// What to write.
    #[arg(long, value_enum)]
    format: ExportFormatArg,
    /// The directory to write into (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum ExportFormatArg {
    /// NAME.h, NAME.c and NAME_test.c (C99, no libm, no heap).
    C,
    /// NAME.rs (no_std, no alloc) and NAME_test.rs.
    Rust,
    /// NAME.onnx (opset 13).
    Onnx,
}

#[derive(Debug, Args)]
struct ViewArgs {
    /// A run directory, an evaluation directory (RUN_DIR/eval/NAME) or an .rrd file.
    #[arg(value_name = "RUN_DIR")]
    target: PathBuf,
    /// Print the viewer command instead of starting it.
    #[arg(long)]
    print: bool,
}

#[derive(Debug, Args)]
struct PlotArgs {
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
struct SimArgs {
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

#[derive(Debug, Args)]
struct TrainArgs {
    /// The task: pendulum, path-following, formation, or planner (the chapter-3 Q-learning planners,
    /// with --reward).
    #[arg(required_unless_present = "resume")]
    task: Option<String>,
    /// The algorithm: pendulum td3 (default), ddpg or sac; path-following derb-ddpg
    /// (default), ddpg or dqn; formation td3 (default) or ddpg.
    #[arg(long)]
    algo: Option<String>,
    /// The replay buffer: uniform, per (prioritized), derb (path-following) or per-dcrb
    /// (prioritized with dynamic capacity); default the task's own (formation: per-dcrb).
    #[arg(long)]
    buffer: Option<String>,
    /// Environment steps in total (sets train.total_steps).
    #[arg(long)]
    steps: Option<u64>,
    /// Episodes at most (sets train.max_episodes); the run ends at whichever budget comes
    /// first. For `planner`: episodes per training phase (default 30,000).
    #[arg(long)]
    episodes: Option<u64>,
    /// For `planner`: the reward, basic (eq. 3.1) or pedestrian (eqs. 3.10-3.15).
    #[arg(long)]
    reward: Option<String>,
    /// Seed of every random draw (default 0).
    #[arg(long)]
    seed: Option<u64>,
    /// A TOML file of settings over the preset's.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override one setting, e.g. --set train.batch_size=64 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Named hyperparameters: zoo (RL Zoo's, the default for pendulum) or thesis (3 x 32,
    /// batch 20; the only preset of the thesis's tasks).
    #[arg(long)]
    preset: Option<String>,
    /// The run directory (default runs/<task>__<algo>__<seed>__<UTC time>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Overwrite the run directory if it exists.
    #[arg(long)]
    force: bool,
    /// Continue the run in DIR from its newest checkpoint.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["task", "algo", "buffer", "steps", "episodes", "seed", "config", "sets", "preset", "out", "force", "tilt"])]
    resume: Option<PathBuf>,
    /// For `landing`: the TILT stages (Algorithm 5): none (TD3 from scratch), bc, bc+td3
    /// or bc+td3+transfer (the default); one sub-directory per stage.
    #[arg(long)]
    tilt: Option<String>,
    /// For ftc, ftc-lon and ftc-lat: keep the robust terms (eqs. 5.19-5.23) in the
    /// observation and the reward (true, the default) or leave them out (false, the ablation).
    #[arg(long, value_name = "BOOL")]
    robust_terms: Option<bool>,
    /// No progress output.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Debug, Args)]
struct EvalArgs {
    /// The run directory (or `planner` followed by a planner's run directory).
    #[arg(num_args = 1..=2, value_name = "RUN_DIR", required = true)]
    target: Vec<String>,
    /// For planners: which scenarios (random).
    #[arg(long, default_value = "random")]
    scenarios: String,
    /// For planners: how many random scenarios.
    #[arg(long, default_value_t = 1000)]
    count: usize,
    /// Episodes to run.
    #[arg(long, default_value_t = 10)]
    episodes: u32,
    /// Seed of the first episode (episode i uses seed + i).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The task's evaluation scenario (path-following: training, curve, complex;
    /// formation: curriculum, case-1, case-2, case-3, scenario-1, scenario-2).
    #[arg(long)]
    scenario: Option<String>,
    /// Write every step of the first episode (the task's info scalars) to this CSV.
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// For `uav train ftc` directories: the fault from 10 s: none (the default), loe,
    /// rudder-stuck, or ACTUATOR:loe=E / ACTUATOR:stuck=DEG joined by '+'.
    #[arg(long)]
    fault: Option<String>,
    /// Where the evaluation's logs (MCAP, Rerun, every step of every episode), plots and
    /// summary.json go. Default: RUN_DIR/eval/<scenario, or "default">.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write no logs or plots, only print the figures.
    #[arg(long)]
    no_log: bool,
    /// For landing runs: the platform motion, shuttle, circle or both (default both).
    #[arg(long)]
    platform: Option<String>,
    /// For landing runs: the vehicle, sim (nominal) or real (the mismatched stand-in for
    /// the flight tests); default sim.
    #[arg(long)]
    model: Option<String>,
    /// For landing runs: landing trials to fly (default 100); prints the centre, platform
    /// and failure counts (Fig. 4.27).
    #[arg(long, allow_negative_numbers = true)]
    trials: Option<i64>,
    /// Print a JSON object (mean_return, std_return, episodes, returns, seed, scenario,
    /// success_rate, metrics).
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
struct PlanArgs {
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

#[derive(Debug, Args)]
struct ReproduceArgs {
    /// What to reproduce: table-3.3 (path lengths of both planners on the built-in
    /// scenarios), fig-4.4 (DQN vs DDPG vs DERB-DDPG path following, Figs. 4.4-4.8) or
    /// table-4.1 (formation: the curriculum, the buffer ablation, scenarios 1 and 2).
    what: String,
    /// Training episodes per phase (table-3.3, default 30,000), per run (fig-4.4, default
    /// 2,000) or per curriculum case (table-4.1, default 2,000), the thesis's.
    #[arg(long)]
    episodes: Option<u64>,
    /// Seed of the training runs (table-3.3).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Seeds of every algorithm or variant (fig-4.4, default 0..5; table-4.1, default
    /// 0..3): a range A..B (B excluded) or a list 0,3,7.
    #[arg(long)]
    seeds: Option<String>,
    /// table-4.1: curriculum cases to train, 1 to 3 (default 3, the thesis's).
    #[arg(long, default_value_t = 3)]
    cases: u64,
    /// table-4.1: the variants, algo:buffer pairs (default all: td3:per-dcrb, td3:per,
    /// td3:uniform, ddpg:uniform).
    #[arg(long)]
    variants: Option<String>,
    /// Override a setting of every run, e.g. --set train.batch_size=64 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Where the runs, CSVs and PNGs go (default runs/<what>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Runs trained at once (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// fig-4.28: landing trials per controller, model and platform motion (default 100,
    /// the thesis's).
    #[arg(long, allow_negative_numbers = true)]
    trials: Option<i64>,
    /// Print JSON rows.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
struct SweepArgs {
    /// The task (pendulum, path-following, formation).
    #[arg(long)]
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

#[derive(Debug, Args)]
struct BenchArgs {
    /// What to measure.
    #[arg(value_enum, default_value = "dynamics")]
    target: BenchTarget,
    /// dynamics: wall-clock seconds spent measuring each model.
    #[arg(long, default_value_t = 1.0, value_name = "SECONDS")]
    seconds: f64,
    /// rl: the configurations to run (thesis: 3 x 32, batch 20; zoo: [400, 300], batch 100;
    /// rltools: [64, 64], batch 100, 10,000 steps).
    #[arg(long, value_delimiter = ',', default_value = "thesis,zoo,rltools")]
    configs: Vec<String>,
    /// rl: the algorithms to run.
    #[arg(long, value_delimiter = ',', default_value = "td3,sac,ddpg")]
    algos: Vec<String>,
    /// rl: the seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum BenchTarget {
    /// Physics steps per second of each model.
    Dynamics,
    /// Pendulum training throughput (env steps/s, gradient updates/s) and the return reached.
    Rl,
    /// What logging costs training: each task without logs, with the default logging and
    /// with every episode logged; wall time, steps/s, overhead and log sizes.
    Logging,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Sim(args) => sim_command(args),
        Command::Train(args) => report(train_command(args)),
        Command::Eval(args) => report(eval_command(args)),
        Command::Plan(args) => report(plan_command(args)),
        Command::Reproduce(args) => report(reproduce_command(args)),
        Command::Sweep(args) => report(sweep_command(args)),
        Command::Bench(args) => bench_command(args),
        Command::View(args) => report(uav_run::view::view(&args.target, args.print)),
        Command::Plot(args) => report(plot_command(args)),
        Command::Export(args) => export_command(args),
    }
}

fn export_command(args: ExportArgs) -> ExitCode {
    use uav_rl::export::{ExportFormat, export_run};
    let format = match args.format {
        ExportFormatArg::C => ExportFormat::C,
        ExportFormatArg::Rust => ExportFormat::Rust,
        ExportFormatArg::Onnx => ExportFormat::Onnx,
    };
    match export_run(&args.run, format, &args.out) {
        Ok(report) => {
            for p in &report.policies {
                println!(
                    "{}: {} ({} -> {}, {} parameters; max |exported - host| {:.3e})",
                    p.name,
                    p.source.display(),
                    p.obs_dim,
                    p.action_dim,
                    p.parameters,
                    p.max_deviation
                );
                for f in &p.files {
                    println!("  {}", f.display());
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            // Anything wrong with the input (a missing, corrupt or unexportable policy) is
            // bad input; failing to write the output is a failure.
            let bad_input = matches!(e, uav_rl::RlError::BadFile { .. } | uav_rl::RlError::InvalidConfig { .. });
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}

fn plot_command(args: PlotArgs) -> Result<()> {
    if args.window == 0 {
        return Err(RunError::usage("invalid value '0' for '--window' (accepted: an integer >= 1)"));
    }
    let out = uav_run::run_plots::overlay(&args.runs, &args.column, args.window, &args.out)?;
    println!("{}", out.display());
    Ok(())
}

fn report(result: Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_usage() { 2 } else { 1 })
        }
    }
}

fn train_command(args: TrainArgs) -> Result<()> {
    if let Some(t) = &args.tilt
        && args.task.as_deref() != Some("landing")
    {
        return Err(RunError::usage(format!(
            "--tilt '{t}' applies only to the landing task (uav train landing --tilt ...), not to {}",
            args.task.as_deref().unwrap_or("a resumed run")
        )));
    }
    if args.task.as_deref() == Some("planner") {
        let reward = args
            .reward
            .as_deref()
            .ok_or_else(|| RunError::usage("`uav train planner` needs --reward (accepted: basic, pedestrian)"))?;
        let run = uav_run::planner::train_planner(
            reward,
            args.episodes,
            args.seed.unwrap_or(0),
            args.out,
            args.force,
            &progress::for_stderr(args.quiet),
        )?;
        eprintln!(
            "trained the {} planner: {} episodes in {:.1} s, miss rate of the last 10,000 {:.2} %, Q-table {} rows, {} bytes",
            run.reward,
            run.episodes,
            run.train_seconds,
            100.0 * run.final_miss_rate,
            run.table_rows,
            run.table_bytes
        );
        println!("{}", run.run_dir.display());
        return Ok(());
    }
    if args.reward.is_some() {
        return Err(RunError::usage("--reward applies only to `uav train planner`"));
    }
    let robust_set = uav_run::ftc::robust_terms_set(args.task.as_deref(), args.robust_terms)?;
    let args = TrainArgs { sets: robust_set.into_iter().chain(args.sets).collect(), ..args };
    if args.task.as_deref() == Some("ftc") {
        return ftc_train_command(args);
    }
    let landing = args.task.as_deref() == Some("landing");
    let summary = match args.resume.clone() {
        Some(dir) if uav_run::landing::is_tilt_run(&dir) => uav_run::landing::resume(&dir, &control(args.quiet))?,
        Some(dir) => run::resume(&dir, &control(args.quiet))?,
        None => {
            let (task, tilt) = (args.task.clone().unwrap_or_default(), args.tilt.clone());
            let (overrides, opts) = train_inputs(args)?;
            if landing {
                uav_run::landing::train(&overrides, tilt.as_deref(), &opts)?
            } else {
                run::train_new(&task, &overrides, &opts)?
            }
        }
    };
    let ret = summary.final_mean_return.map(|r| format!(", final evaluation mean return {r:.1}")).unwrap_or_default();
    if summary.complete {
        eprintln!("trained {} steps in {:.1} s{ret}", summary.steps, summary.wall_s);
    } else {
        eprintln!(
            "interrupted at step {} with a checkpoint; continue with: uav train --resume {}",
            summary.steps,
            summary.run_dir.display()
        );
    }
    println!("{}", summary.run_dir.display());
    Ok(())
}

fn eval_command(args: EvalArgs) -> Result<()> {
    if args.target.len() == 2 {
        if args.target[0] != "planner" {
            return Err(RunError::usage(format!(
                "unexpected '{}' before the run directory (accepted: `uav eval RUN_DIR` or `uav eval planner RUN_DIR`)",
                args.target[0]
            )));
        }
        if args.scenarios != "random" {
            return Err(RunError::usage(format!(
                "invalid value '{}' for '--scenarios' (accepted: random)",
                args.scenarios
            )));
        }
        let v = uav_run::planner::eval_planner(std::path::Path::new(&args.target[1]), args.count, args.seed)?;
        if args.json {
            println!("{v}");
        } else {
            println!("{}", serde_json::to_string_pretty(&v)?);
        }
        return Ok(());
    }
    let run_dir = PathBuf::from(&args.target[0]);
    if args.fault.is_some() || uav_run::ftc::is_ftc_run(&run_dir) {
        return ftc_eval_command(&run_dir, args.fault.as_deref(), args.json, args.out.as_deref(), args.no_log);
    }
    let landing_flags = args.platform.is_some() || args.model.is_some() || args.trials.is_some();
    if landing_flags || (uav_run::landing::is_landing_run(&run_dir) && args.scenario.is_none()) {
        return uav_run::landing::eval_cli(
            &run_dir,
            args.platform.as_deref(),
            args.model.as_deref(),
            args.trials,
            args.seed,
            args.json,
            args.out.as_deref(),
            args.no_log,
        );
    }
    let opts = run::EvalOptions {
        episodes: args.episodes,
        seed: args.seed,
        scenario: args.scenario,
        trace: args.trace,
        out: args.out,
        no_log: args.no_log,
        progress: Some(progress::for_stderr(false)),
    };
    let s = run::eval_with(&run_dir, &opts)?;
    if args.json {
        println!("{}", serde_json::to_string(&s)?);
    } else {
        println!(
            "mean return {:.2} ± {:.2} over {} episodes (seeds {}..{}){}",
            s.mean_return,
            s.std_return,
            s.episodes,
            s.seed,
            s.seed + s.episodes as u64,
            s.scenario.as_ref().map(|n| format!(", scenario {n}")).unwrap_or_default()
        );
        if let Some(rate) = s.success_rate {
            println!("success rate {:.1} %", 100.0 * rate);
        }
        for (name, mean, worst) in &s.metrics {
            println!("{name}: mean {mean:.3}, largest {worst:.3}");
        }
    }
    Ok(())
}

fn plan_command(args: PlanArgs) -> Result<()> {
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

fn sweep_command(args: SweepArgs) -> Result<()> {
    let jobs = args.jobs.unwrap_or_else(uav_run::parallel::default_jobs);
    if jobs == 0 {
        return Err(RunError::usage("invalid value '0' for '--jobs' (accepted: an integer >= 1)"));
    }
    let opts = uav_run::sweep::Options {
        out: args.out.unwrap_or_else(|| PathBuf::from("runs").join(format!("sweep-{}", args.task))),
        task: args.task,
        algo: args.algo,
        seeds: parse_seeds(&args.seeds)?,
        axes: args.sets,
        episodes: args.episodes,
        steps: args.steps,
        jobs,
        control: control(args.quiet),
    };
    let (rows, files) = uav_run::sweep::sweep(&opts)?;
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
    } else {
        print!("{}", uav_run::sweep::format_report(&rows, &files));
    }
    Ok(())
}

/// `A..B` (B excluded) or `a,b,c`.
fn parse_seeds(text: &str) -> Result<Vec<u64>, RunError> {
    let bad = || {
        RunError::usage(format!(
            "invalid value '{text}' for '--seeds' (accepted: a range A..B with A < B, or a list like 0,3,7)"
        ))
    };
    if let Some((a, b)) = text.split_once("..") {
        let (a, b): (u64, u64) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
        if a >= b {
            return Err(bad());
        }
        return Ok((a..b).collect());
    }
    text.split(',').map(|s| s.trim().parse().map_err(|_| bad())).collect()
}

fn reproduce_command(args: ReproduceArgs) -> Result<()> {
    let jobs = args.jobs.unwrap_or_else(uav_run::parallel::default_jobs);
    if jobs == 0 {
        return Err(RunError::usage("invalid value '0' for '--jobs' (accepted: an integer >= 1)"));
    }
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("runs").join(&args.what));
    if args.what == "fig-5.3" {
        return ftc_reproduce_command(args, out, jobs);
    }
    if args.what == "table-4.1" {
        let opts = uav_run::formation::Options {
            seeds: parse_seeds(args.seeds.as_deref().unwrap_or("0..3"))?,
            episodes_per_case: args.episodes.unwrap_or(2_000),
            cases: args.cases,
            variants: uav_run::formation::parse_variants(
                args.variants.as_deref().unwrap_or("td3:per-dcrb,td3:per,td3:uniform,ddpg:uniform"),
            )?,
            out,
            jobs,
            control: control(false),
            sets: args.sets,
        };
        let report = uav_run::formation::reproduce_table_4_1(&opts)?;
        if args.json {
            println!("{}", serde_json::to_string(&report)?);
        } else {
            print!("{}", uav_run::formation::format_report(&report));
        }
        return Ok(());
    }
    if args.what == "fig-4.28" {
        if args.variants.is_some() || args.cases != 3 || args.episodes.is_some() || args.seeds.is_some() {
            return Err(RunError::usage(
                "--variants, --cases, --episodes and --seeds do not apply to fig-4.28 (it takes --seed, --trials, --set and --jobs)",
            ));
        }
        let trials = match args.trials {
            None => 100,
            Some(n) if (1..=1_000_000).contains(&n) => n as u32,
            Some(n) => {
                return Err(RunError::usage(format!(
                    "invalid value '{n}' for '--trials' (accepted: an integer in 1..=1000000)"
                )));
            }
        };
        let opts = uav_run::landing::ReproduceOptions {
            seed: args.seed,
            trials,
            out,
            jobs,
            sets: args.sets,
            control: control(false),
        };
        let report = uav_run::landing::reproduce(&opts)?;
        if args.json {
            println!("{}", serde_json::to_string(&report)?);
        } else {
            print!("{}", uav_run::landing::format_report(&report));
        }
        return Ok(());
    }
    if args.trials.is_some() {
        return Err(RunError::usage("--trials applies only to fig-4.28"));
    }
    if args.variants.is_some() || !args.sets.is_empty() || args.cases != 3 {
        return Err(RunError::usage("--variants, --set and --cases apply only to table-4.1"));
    }
    if args.what == "fig-4.4" {
        let opts = uav_run::path_following::Options {
            seeds: parse_seeds(args.seeds.as_deref().unwrap_or("0..5"))?,
            episodes: args.episodes.unwrap_or(2_000),
            out,
            jobs,
            eval_episodes: 10,
            control: control(false),
        };
        let report = uav_run::path_following::reproduce_fig_4_4(&opts)?;
        if args.json {
            println!("{}", serde_json::to_string(&report)?);
        } else {
            print!("{}", uav_run::path_following::format_report(&report, opts.episodes));
        }
        return Ok(());
    }
    if args.what != "table-3.3" {
        return Err(RunError::usage(format!(
            "invalid value '{}' for what to reproduce (accepted: table-3.3, fig-4.4, table-4.1, fig-4.28, fig-5.3)",
            args.what
        )));
    }
    let rows = uav_run::planner::reproduce_table_3_3(args.episodes, args.seed)?;
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
        return Ok(());
    }
    let show = |f: &uav_planner::FlightResult| {
        if f.success {
            format!("{:.1}", f.path_length_m)
        } else if f.collided {
            "collided".to_string()
        } else {
            "timed out".to_string()
        }
    };
    println!("Table 3.3: path length (m) on the built-in scenarios");
    println!(
        "{:>8} {:>10} {:>10} {:>12} {:>12} {:>10}",
        "scenario", "thesis Q", "ours Q", "thesis ped", "ours ped", "finding"
    );
    for r in &rows {
        println!(
            "{:>8} {:>10.1} {:>10} {:>12.1} {:>12} {:>10}",
            r.scenario,
            r.thesis_qlearning_m,
            show(&r.qlearning),
            r.thesis_pedestrian_m,
            show(&r.pedestrian),
            if r.reproduces_finding() { "holds" } else { "differs" }
        );
    }
    Ok(())
}

fn sim_command(args: SimArgs) -> ExitCode {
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

fn bench_command(args: BenchArgs) -> ExitCode {
    if !(args.seconds.is_finite() && args.seconds > 0.0 && args.seconds <= 600.0) {
        eprintln!("error: invalid value '{}' for '--seconds' (accepted: a number in (0, 600])", args.seconds);
        return ExitCode::from(2);
    }
    match args.target {
        BenchTarget::Dynamics => {
            let report = uav_run::bench::dynamics(args.seconds);
            print!("{report}");
        }
        BenchTarget::Rl => {
            let known: Vec<&str> = uav_run::bench::RL_CONFIGS.iter().map(|c| c.name).collect();
            for c in &args.configs {
                if !known.contains(&c.as_str()) {
                    eprintln!("error: invalid value '{c}' for '--configs' (accepted: {})", known.join(", "));
                    return ExitCode::from(2);
                }
            }
            for a in &args.algos {
                if !["td3", "sac", "ddpg"].contains(&a.as_str()) {
                    eprintln!("error: invalid value '{a}' for '--algos' (accepted: td3, sac, ddpg)");
                    return ExitCode::from(2);
                }
            }
            println!("{}", uav_run::bench::machine_line());
            let configs: Vec<&str> = args.configs.iter().map(String::as_str).collect();
            let algos: Vec<&str> = args.algos.iter().map(String::as_str).collect();
            uav_run::bench::rl(&configs, &algos, args.seed, |row| println!("{row}"));
        }
        BenchTarget::Logging => {
            println!("{}", uav_run::bench::machine_line());
            let scratch = std::env::temp_dir().join(format!("uav-bench-logging-{}", std::process::id()));
            let result = uav_run::bench_logging::logging(uav_run::bench_logging::CASES, args.seed, &scratch, |row| {
                println!("{row}")
            });
            std::fs::remove_dir_all(&scratch).ok();
            if let Err(e) = result {
                eprintln!("error: {e}");
                return ExitCode::from(if e.is_usage() { 2 } else { 1 });
            }
        }
    }
    ExitCode::SUCCESS
}

/// The config overrides and run options that `uav train`'s flags give.
fn train_inputs(args: TrainArgs) -> Result<(Overrides, TrainOptions)> {
    let overrides = Overrides {
        file: args.config,
        algo: args.algo,
        preset: args.preset,
        seed: args.seed,
        steps: args.steps,
        episodes: args.episodes,
        sets: match &args.buffer {
            Some(kind) => std::iter::once(uav_run::config::buffer_set(kind)?).chain(args.sets).collect(),
            None => args.sets,
        },
    };
    Ok((overrides, TrainOptions { out: args.out, force: args.force, control: control(args.quiet) }))
}

fn ftc_train_command(args: TrainArgs) -> Result<()> {
    let (overrides, opts) = train_inputs(args)?;
    let r = uav_run::ftc::train(&overrides, &opts)?;
    for (name, s) in [("lon", &r.lon), ("lat", &r.lat)] {
        eprintln!("trained the {name} agent: {} steps in {:.1} s", s.steps, s.wall_s);
    }
    println!("{}", r.run_dir.display());
    Ok(())
}

fn ftc_eval_command(
    dir: &std::path::Path,
    fault: Option<&str>,
    json: bool,
    out: Option<&std::path::Path>,
    no_log: bool,
) -> Result<()> {
    // Unless --no-log, every step of the four flights is logged as the other tasks'
    // evaluations are, into RUN_DIR/eval/fault-<name> by default.
    let e = if no_log {
        uav_run::ftc::evaluate(dir, fault)?
    } else {
        let name = format!("fault-{}", fault.unwrap_or("none").replace([':', '=', ',', '/'], "_"));
        let out = out.map(PathBuf::from).unwrap_or_else(|| dir.join("eval").join(name));
        uav_run::ftc::evaluate_logged(dir, fault, &out)?
    };
    if json {
        println!("{}", serde_json::to_string(&e)?);
    } else {
        print!("{}", uav_run::ftc::format_evaluation(&e));
    }
    Ok(())
}

fn ftc_reproduce_command(args: ReproduceArgs, out: PathBuf, jobs: usize) -> Result<()> {
    let opts = uav_run::ftc::ReproduceOptions {
        seeds: parse_seeds(args.seeds.as_deref().unwrap_or("0..3"))?,
        episodes: args.episodes,
        out,
        jobs,
        control: control(false),
        sets: args.sets,
    };
    let report = uav_run::ftc::reproduce(&opts)?;
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print!("{}", uav_run::ftc::format_report(&report));
    }
    Ok(())
}
