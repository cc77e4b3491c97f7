//! `uav bench`: throughput of the models, the learners and the logging, with the machine's
//! core count.

use std::process::ExitCode;

use clap::{Args, ValueEnum};

#[derive(Debug, Args)]
pub struct BenchArgs {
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
    /// rl, logging, tasks: the seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// tasks: the tasks to train.
    #[arg(long, value_delimiter = ',', default_value = "path-following,formation")]
    tasks: Vec<String>,
    /// tasks: train every task for this many episodes instead of its full budget.
    #[arg(long, value_name = "N")]
    episodes: Option<u64>,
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
    /// The slowest trainings as `uav train TASK` runs them (path following: 2,000
    /// episodes; formation: the curriculum of 3 x 2,000): wall time, episodes, steps/s.
    Tasks,
}

pub fn run(args: BenchArgs) -> ExitCode {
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
        BenchTarget::Tasks => {
            println!("{}", uav_run::bench::machine_line());
            let scratch = std::env::temp_dir().join(format!("uav-bench-tasks-{}", std::process::id()));
            let tasks: Vec<&str> = args.tasks.iter().map(String::as_str).collect();
            let control = super::control(false);
            let result = uav_run::bench_tasks::tasks(&tasks, args.seed, args.episodes, &scratch, &control, |row| {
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
