//! `uav train`: a task, a group of tasks or the chapter-3 planner trained into a run
//! directory; `--resume` continues one.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use uav_run::config::{self, Overrides};
use uav_run::train::{self, TrainOptions, TrainSummary};
use uav_run::{Result, RunError};

/// The training's arguments.
#[derive(Debug, Args)]
pub struct TrainArgs {
    #[arg(
        required_unless_present = "resume",
        help = format!("The task: {} (a group trains its agents into one directory); or planner (the chapter-3 Q-learning planners, with --reward)", super::task_names())
    )]
    task: Option<String>,
    #[arg(long, help = super::algo_names())]
    algo: Option<String>,
    /// The replay buffer: uniform, per (prioritized), derb (path-following) or per-dcrb
    /// (prioritized with dynamic capacity); default the task's own (formation: per-dcrb).
    #[arg(long)]
    buffer: Option<String>,
    /// Environment steps in total (sets train.total_steps).
    #[arg(long, allow_negative_numbers = true)]
    steps: Option<String>,
    /// Episodes at most (sets train.max_episodes); the run ends at whichever budget comes
    /// first. For `planner`: episodes per training phase (default 30,000).
    #[arg(long, allow_negative_numbers = true)]
    episodes: Option<String>,
    /// For `planner`: the reward, basic (eq. 3.1) or pedestrian (eqs. 3.10-3.15).
    #[arg(long)]
    reward: Option<String>,
    /// For `planner`: the training phases, thesis (the default: the thesis's three phases,
    /// or one for the basic reward) or families (those, then mixed phases of the same size
    /// on sparse, dense and city worlds).
    #[arg(long)]
    curriculum: Option<String>,
    /// Seed of every random draw (default 0).
    #[arg(long, allow_negative_numbers = true)]
    seed: Option<String>,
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
    #[arg(long, value_name = "DIR", conflicts_with_all = ["task", "algo", "buffer", "steps", "episodes", "seed", "config", "sets", "preset", "out", "force", "tilt", "robust_terms", "reward", "curriculum"])]
    resume: Option<PathBuf>,
    /// For tasks trained by TILT (landing): the stages of Algorithm 5, none (TD3 from
    /// scratch), bc, bc+td3 or bc+td3+transfer (the default); one sub-directory per stage
    /// (sets tilt.stages).
    #[arg(long)]
    tilt: Option<String>,
    /// For ftc, ftc-lon and ftc-lat: keep the robust terms (eqs. 5.19-5.23) in the
    /// observation and the reward (true, the default) or leave them out (false, the
    /// ablation) (sets ftc.robust_terms).
    #[arg(long, value_name = "BOOL")]
    robust_terms: Option<bool>,
    /// No progress output.
    #[arg(long, short)]
    quiet: bool,
}

/// A whole number for `flag`, with the flag and what it accepts named when it is not one.
/// At most `i64::MAX`: the run's `config.toml` records it, and TOML's integers are 64-bit
/// signed.
fn count(flag: &str, value: Option<&str>, min: u64) -> Result<Option<u64>> {
    let max = i64::MAX as u64;
    value
        .map(|v| {
            v.trim().parse::<u64>().ok().filter(|n| (min..=max).contains(n)).ok_or_else(|| {
                RunError::usage(format!(
                    "invalid value '{v}' for '{flag}' (accepted: an integer in {min}..={max}, the range of a config file's integers)"
                ))
            })
        })
        .transpose()
}

/// Trains (or resumes) and prints what happened; an interrupted training exits with
/// [`crate::signals::INTERRUPTED`].
pub fn run(args: TrainArgs) -> Result<ExitCode> {
    let control = super::control(args.quiet);
    let seed = count("--seed", args.seed.as_deref(), 0)?;
    let steps = count("--steps", args.steps.as_deref(), 1)?;
    let episodes = count("--episodes", args.episodes.as_deref(), 1)?;
    if args.task.as_deref() == Some("planner") {
        let reward = args
            .reward
            .as_deref()
            .ok_or_else(|| RunError::usage("`uav train planner` needs --reward (accepted: basic, pedestrian)"))?;
        let run = uav_run::planner::train_planner(
            reward,
            args.curriculum.as_deref().unwrap_or("thesis"),
            episodes,
            seed.unwrap_or(0),
            args.out,
            args.force,
            &control.progress,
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
        return Ok(ExitCode::SUCCESS);
    }
    if args.curriculum.is_some() {
        return Err(RunError::usage("--curriculum applies only to `uav train planner`"));
    }
    if args.reward.is_some() {
        return Err(RunError::usage("--reward applies only to `uav train planner`"));
    }
    let summary = match (&args.resume, &args.task) {
        (Some(dir), _) => train::resume(dir, &control)?,
        (None, Some(task)) => {
            let mut flag_sets = Vec::new();
            if let Some(kind) = &args.buffer {
                flag_sets.push(("--buffer".to_string(), config::buffer_set(kind)?));
            }
            if let Some(stages) = &args.tilt {
                flag_sets.push(("--tilt".to_string(), format!("tilt.stages=\"{stages}\"")));
            }
            if let Some(r) = args.robust_terms {
                flag_sets.push(("--robust-terms".to_string(), format!("ftc.robust_terms={r}")));
            }
            let overrides = Overrides {
                file: args.config,
                algo: args.algo,
                preset: args.preset,
                seed,
                steps,
                episodes,
                sets: args.sets,
                flag_sets,
            };
            train::train(task, &overrides, &TrainOptions { out: args.out, force: args.force, control })?
        }
        (None, None) => return Err(RunError::usage("give a task or --resume DIR")),
    };
    print_summary(&summary);
    Ok(if summary.complete { ExitCode::SUCCESS } else { ExitCode::from(crate::signals::INTERRUPTED) })
}

fn print_summary(s: &TrainSummary) {
    for (name, part) in &s.parts {
        eprintln!("  {name}: {} steps in {:.1} s", part.steps, part.wall_s);
    }
    let ret = s.final_mean_return.map(|r| format!(", final evaluation mean return {r:.1}")).unwrap_or_default();
    if s.complete {
        eprintln!("trained {} steps in {:.1} s{ret}", s.steps, s.wall_s);
    } else {
        eprintln!(
            "interrupted at step {} with a checkpoint; continue with: uav train --resume {}",
            s.steps,
            s.run_dir.display()
        );
    }
    println!("{}", s.run_dir.display());
}
