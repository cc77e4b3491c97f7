//! `uav reproduce NAME`: a result of the thesis beside ours.

use std::path::PathBuf;

use clap::Args;
use uav_run::Result;
use uav_run::reproduce::{self, Options};

/// The reproduction's arguments; each reproduction takes the ones its help names.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// What to reproduce: table-3.3 (path lengths of both planners on the built-in
    /// scenarios), fig-4.4 (DQN vs DDPG vs DERB-DDPG path following, Figs. 4.4-4.8),
    /// table-4.1 (formation: the curriculum, the buffer ablation, scenarios 1 and 2),
    /// fig-4.28 (TILT auto-landing, Figs. 4.28-4.29) or fig-5.3 (fault-tolerant control,
    /// Figs. 5.3-5.6).
    what: String,
    /// Training episodes per phase (table-3.3, default 30,000), per run (fig-4.4, default
    /// 2,000), per curriculum case (table-4.1, default 2,000), the thesis's, or per agent
    /// (fig-5.3: default each variant's preset, 1,000 tuned and 200 thesis-literal).
    #[arg(long)]
    episodes: Option<u64>,
    /// table-3.3 and fig-4.28: the seed of the training runs (default 1; fig-4.28 also
    /// takes --seeds).
    #[arg(long)]
    seed: Option<u64>,
    /// fig-4.4 (default 0..5), table-4.1 and fig-5.3 (default 0..3), fig-4.28 (default: the
    /// one --seed): the seeds of every algorithm, variant or TILT run, a range A..B (B
    /// excluded) or a list 0,3,7.
    #[arg(long)]
    seeds: Option<String>,
    /// table-4.1: curriculum cases to train, 1 to 3 (default 3, the thesis's).
    #[arg(long)]
    cases: Option<u64>,
    /// table-4.1: the variants, algo:buffer pairs (default all: td3:per-dcrb, td3:per,
    /// td3:uniform, ddpg:uniform).
    #[arg(long)]
    variants: Option<String>,
    /// Override a setting of every run (table-4.1, fig-4.28, fig-5.3), e.g. --set
    /// train.batch_size=64 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// fig-5.3: also train and fly a peer implementation on the same settings, budget,
    /// seeds and scenarios as the thesis-literal SAC: sb3 (Stable-Baselines3's SAC through
    /// the Python wheel; `$UAV_PYTHON` or python3 with the wheel and stable-baselines3).
    #[arg(long, value_name = "PEER")]
    peer: Option<String>,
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
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

/// Runs the reproduction and prints its report.
pub fn run(args: ReproduceArgs) -> Result<()> {
    let trials = match args.trials {
        None => None,
        Some(n) if (1..=1_000_000).contains(&n) => Some(n as u32),
        Some(n) => {
            return Err(uav_run::RunError::usage(format!(
                "invalid value '{n}' for '--trials' (accepted: an integer in 1..=1000000)"
            )));
        }
    };
    let seeds = args.seeds.as_deref().map(|s| super::parse_seeds(s, "--seeds")).transpose()?;
    let options = Options {
        seeds,
        seed: args.seed,
        episodes: args.episodes,
        cases: args.cases,
        variants: args.variants,
        trials,
        sets: args.sets,
        peer: args.peer,
        out: args.out.unwrap_or_else(|| PathBuf::from("runs").join(&args.what)),
        jobs: super::jobs(args.jobs)?,
        control: super::control(false),
    };
    let report = reproduce::reproduce(&args.what, &options)?;
    if args.json {
        println!("{}", report.json());
    } else {
        print!("{}", report.text());
    }
    Ok(())
}
