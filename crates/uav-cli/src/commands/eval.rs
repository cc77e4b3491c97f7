//! `uav eval RUN_DIR`: a run's policy beside its task's classical controllers on a
//! scenario; `uav eval planner RUN_DIR`: a trained planner beside the guided planner, A* and
//! APF over worlds of a family, with the failure analysis.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use uav_run::eval::{self, Baselines, EvalOptions, EvalSummary, Evaluation};
use uav_run::{Result, RunError};

/// The evaluation's arguments.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The run directory (or `planner` followed by a planner's run directory).
    #[arg(num_args = 1..=2, value_name = "RUN_DIR", required = true)]
    target: Vec<String>,
    /// For planners: which scenarios (random).
    #[arg(long, default_value = "random")]
    scenarios: String,
    /// For planners: how many random scenarios (1..=100000).
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true)]
    count: i64,
    /// For planners: the family of the random worlds (legacy, sparse, dense, city); world i
    /// is random:FAMILY:(seed + i).
    #[arg(long, default_value = "legacy")]
    family: String,
    /// For planners: which planners fly, names joined by ',' (qlearning, pedestrian,
    /// guided, astar, apf). Default: the run's own, guided (for a pedestrian table), astar,
    /// apf.
    #[arg(long)]
    planners: Option<String>,
    /// Episodes to fly per controller (default: the task's, 10; landing 100; ftc 1).
    #[arg(long, allow_negative_numbers = true)]
    episodes: Option<i64>,
    /// Seed of the first episode (episode i uses seed + i). Default 0, or 1000000 for drawn
    /// references (--references random): seeds no training draws from.
    #[arg(long, allow_negative_numbers = true)]
    seed: Option<u64>,
    /// The task's evaluation scenario (path-following: training, curve, complex;
    /// formation: curriculum, case-1, case-2, case-3, scenario-1, scenario-2; landing:
    /// both, shuttle, circle, each also -real; ftc: none, loe, rudder-stuck or
    /// ACTUATOR:loe=E / ACTUATOR:stuck=DEG joined by '+', each also @random for drawn
    /// references, as --references random). Default: the task's, or the run's own settings.
    #[arg(long)]
    scenario: Option<String>,
    /// The fault-tolerant controllers' fault from 10 s (the same as --scenario).
    #[arg(long, conflicts_with = "scenario")]
    fault: Option<String>,
    /// Fault-tolerant runs: the references flown, evaluation (the default: the fixed profile
    /// of Figs. 5.3-5.6) or random (drawn per episode as in training, from the evaluation's
    /// seeds: references the controllers were not tuned on; 20 episodes from seed 1000000
    /// unless --episodes and --seed say otherwise).
    #[arg(long, value_name = "REFS", conflicts_with_all = ["platform", "model"])]
    references: Option<String>,
    /// Landing runs: the platform motion, shuttle, circle or both (default both).
    #[arg(long, conflicts_with_all = ["scenario", "fault"])]
    platform: Option<String>,
    /// Landing runs: the vehicle, sim (nominal) or real (the mismatched stand-in for the
    /// flight tests); default sim.
    #[arg(long, conflicts_with_all = ["scenario", "fault"])]
    model: Option<String>,
    /// Landing runs: trials to fly (the same as --episodes).
    #[arg(long, allow_negative_numbers = true, conflicts_with = "episodes")]
    trials: Option<i64>,
    /// The classical controllers flown beside the policy: all (the default: every one the
    /// task has), none, or names joined by ','.
    #[arg(long, default_value = "all")]
    baseline: String,
    /// Write every step of the policy's first episode (the task's info scalars) to this CSV.
    #[arg(long, value_name = "FILE")]
    trace: Option<PathBuf>,
    /// Where the evaluation's logs (MCAP, Rerun, every step of every episode), plots and
    /// summary.json go. Default: RUN_DIR/eval/<scenario, or "default">.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write no logs or plots, only print the figures.
    #[arg(long)]
    no_log: bool,
    /// Print a JSON object (the policy's mean_return, std_return, episodes, returns,
    /// success_rate, metrics, outcomes; its baselines; a group's members).
    #[arg(long)]
    json: bool,
}

/// Evaluates and prints.
pub fn run(args: EvalArgs) -> Result<()> {
    if args.target.len() == 2 {
        return planner(&args);
    }
    let (episodes_flag, episodes) = match (args.episodes, args.trials) {
        (Some(n), _) => ("--episodes", Some(n)),
        (_, Some(n)) => ("--trials", Some(n)),
        _ => ("--episodes", None),
    };
    let episodes = episodes
        .map(|n| {
            u32::try_from(n).ok().filter(|n| (1..=1_000_000).contains(n)).ok_or_else(|| {
                RunError::usage(format!(
                    "invalid value '{n}' for '{episodes_flag}' (accepted: an integer in 1..=1000000)"
                ))
            })
        })
        .transpose()?;
    let scenario = match (&args.platform, &args.model) {
        (None, None) => {
            let named = args.scenario.clone().or(args.fault.clone());
            match &args.references {
                Some(r) => Some(eval::with_references(named.as_deref(), r)?),
                None => named,
            }
        }
        (p, m) => Some(format!("{}-{}", p.as_deref().unwrap_or("both"), m.as_deref().unwrap_or("sim"))),
    };
    let baselines = match args.baseline.as_str() {
        "all" => Baselines::All,
        "none" => Baselines::None,
        names => Baselines::Named(names.split(',').map(|s| s.trim().to_string()).collect()),
    };
    let opts = EvalOptions {
        episodes,
        seed: args.seed.unwrap_or_else(|| eval::default_seed(scenario.as_deref())),
        scenario,
        baselines,
        trace: args.trace.clone(),
        out: args.out.clone(),
        no_log: args.no_log,
        progress: Some(crate::progress::for_stderr(false)),
        keep_steps: false,
    };
    let run_dir = PathBuf::from(&args.target[0]);
    let e = eval::evaluate(&run_dir, &opts)?;
    if args.json {
        println!("{}", serde_json::to_string(&e)?);
    } else {
        print!("{}", text(&e));
    }
    Ok(())
}

fn planner(args: &EvalArgs) -> Result<()> {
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
    let opts = uav_run::planner::PlannerEvalOptions {
        family: uav_run::planner::family(&args.family)?,
        count: usize::try_from(args.count).unwrap_or(0),
        seed: args.seed.unwrap_or(0),
        planners: args.planners.as_deref().map(uav_run::planner::planner_list).transpose()?,
        threads: uav_run::parallel::default_jobs(),
    };
    let progress = crate::progress::for_stderr(false);
    let v = uav_run::planner::eval_planner(Path::new(&args.target[1]), &opts, &progress)?;
    if args.json {
        println!("{v}");
    } else {
        print!("{}", uav_run::planner::eval_table(&v));
    }
    Ok(())
}

/// An evaluation as text: the returns, success and classes of each controller, then every
/// metric with one column per controller.
pub fn text(e: &Evaluation) -> String {
    match e {
        Evaluation::Run(s) => summary_text(s),
        Evaluation::Group { members } => {
            let mut out = String::new();
            for (name, s) in members {
                let _ = writeln!(out, "== {name} ({}) ==", s.task);
                out.push_str(&summary_text(s));
            }
            out
        }
    }
}

fn summary_text(s: &EvalSummary) -> String {
    let mut out = String::new();
    let columns: Vec<(&str, &uav_rl::eval::Summary)> = std::iter::once(("policy", &s.policy))
        .chain(s.baselines.iter().map(|b| (b.controller.as_str(), &b.summary)))
        .collect();
    let scenario = s.scenario.as_ref().map(|n| format!(", scenario {n}")).unwrap_or_default();
    for (name, c) in &columns {
        let _ = write!(
            out,
            "{name}: mean return {:.2} ± {:.2} over {} episodes (seeds {}..{}){scenario}",
            c.mean_return,
            c.std_return,
            c.episodes,
            s.seed,
            s.seed + c.episodes as u64
        );
        if let Some(rate) = c.success_rate {
            let _ = write!(out, ", success rate {:.1} %", 100.0 * rate);
        }
        if !c.outcomes.is_empty() {
            let classes: Vec<String> = c.outcomes.iter().map(|(k, n)| format!("{k} {n}")).collect();
            let _ = write!(out, ", {}", classes.join(", "));
        }
        out.push('\n');
    }
    if s.policy.metrics.is_empty() {
        return out;
    }
    let width = s.policy.metrics.iter().map(|m| m.name.len()).max().unwrap_or(6).max(6);
    let _ = write!(out, "{:<width$}", "metric (mean / largest)");
    for (name, _) in &columns {
        let _ = write!(out, " {name:>22}");
    }
    out.push('\n');
    for (i, m) in s.policy.metrics.iter().enumerate() {
        let _ = write!(out, "{:<width$}", m.name);
        for (_, c) in &columns {
            let v = &c.metrics[i];
            let _ = write!(out, " {:>22}", format!("{:.3} / {:.3}", v.mean, v.worst));
        }
        out.push('\n');
    }
    out
}
