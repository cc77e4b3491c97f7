//! `uav eval RUN_DIR`: a run's policy flown with deterministic actions on a scenario of its
//! task, beside the task's classical controllers on the same scenario and seeds, every step
//! logged (MCAP, Rerun) with trajectory and error plots and a `summary.json`.
//!
//! Any run directory works: a single run, a TILT run (its last stage's policy) or one of
//! its stages, a group (each member in turn, into `OUT/<member>/`).

use std::path::{Path, PathBuf};

use serde::Serialize;
use uav_rl::eval::{self, Episode, FlightObserver, Pilot, Summary};
use uav_rl::policy::Policy;
use uav_rl::task::Task;
use uav_rl::tasks::registry::{self, TaskVisitor};
use uav_rl::{Env, RlError};

use crate::config::{self, RunConfig};
use crate::error::{Result, RunError};
use crate::progress::{Items, Progress};
use crate::rundir::{self, RunKind};
use crate::sinks::Recorder;
use crate::train::single::run_meta;

/// Which classical controllers fly beside the policy.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum Baselines {
    /// Every one the task has (the default).
    #[default]
    All,
    /// None.
    None,
    /// These.
    Named(Vec<String>),
}

/// Episodes of a scenario whose references are drawn per episode (`loe@random`) when none
/// are asked: a held-out check needs more than one draw.
pub const DRAWN_EPISODES: u32 = 20;
/// The first seed of such a scenario when none is asked: away from every training seed (a
/// run draws from its own seed, 0, 1, ...) and from the trainer's evaluations (1e9), so
/// that the references are ones no training saw.
pub const DRAWN_SEED: u64 = 1_000_000;

/// Whether `scenario` draws its references per episode (the fault-tolerant tasks'
/// `FAULT@random`).
pub fn draws_references(scenario: Option<&str>) -> bool {
    scenario.is_some_and(|s| s.ends_with("@random"))
}

/// The scenario `named` (the task's default, `none`, when not named) on the references
/// `references` (`random`, `evaluation`): `FAULT@REFS`, what `uav eval --references` asks.
/// A scenario that already names its references (`loe@random`) is refused.
pub fn with_references(named: Option<&str>, references: &str) -> Result<String> {
    match named {
        Some(n) if n.contains('@') => Err(RunError::usage(format!(
            "'--references' cannot be used with a scenario that names its references ({n:?}): give one of them"
        ))),
        n => Ok(format!("{}@{references}", n.unwrap_or("none"))),
    }
}

/// The seed an evaluation of `scenario` starts from when none is asked: [`DRAWN_SEED`] for
/// drawn references, otherwise 0.
pub fn default_seed(scenario: Option<&str>) -> u64 {
    if draws_references(scenario) { DRAWN_SEED } else { 0 }
}

/// What `uav eval` is asked.
#[derive(Debug, Clone, Default)]
pub struct EvalOptions {
    /// Episodes to fly (>= 1); `None`: the task's default (10; landing 100; ftc 1;
    /// [`DRAWN_EPISODES`] for drawn references).
    pub episodes: Option<u32>,
    /// Seed of the first episode; episode `i` uses `seed + i`.
    pub seed: u64,
    /// A scenario of the task (`curve`, `scenario-2`, `shuttle-real`, `loe`); `None`: the
    /// task's default scenario, or the run's own settings.
    pub scenario: Option<String>,
    /// The classical controllers beside the policy.
    pub baselines: Baselines,
    /// Write every step's info scalars of the policy's first episode to this CSV.
    pub trace: Option<PathBuf>,
    /// Directory of the logs, plots and `summary.json`; `None`: `RUN_DIR/eval/<scenario>`.
    pub out: Option<PathBuf>,
    /// Write nothing but the trace.
    pub no_log: bool,
    /// Where progress goes (a counter of episodes per controller).
    pub progress: Option<Progress>,
    /// Keep the info scalars of every step of each controller's first episode
    /// ([`Flown::steps`]).
    pub keep_steps: bool,
}

/// The figures of one controller.
#[derive(Debug, Clone, Serialize)]
pub struct ControllerSummary {
    /// `policy` or the baseline's name.
    pub controller: String,
    /// Its figures.
    #[serde(flatten)]
    pub summary: Summary,
}

impl EvalSummary {
    /// The figures of the baseline `name`, which these options asked for.
    pub fn baseline(&self, name: &str) -> Result<&Summary> {
        self.baselines
            .iter()
            .find(|b| b.controller == name)
            .map(|b| &b.summary)
            .ok_or_else(|| RunError::failed(format!("internal: the {name} baseline was not flown")))
    }
}

/// The result of `uav eval` on one run: the policy's figures at the top (as before
/// baselines existed), the baselines' beside them.
#[derive(Debug, Clone, Serialize)]
pub struct EvalSummary {
    /// The task.
    pub task: String,
    /// The scenario, when one was asked (or is the task's default).
    pub scenario: Option<String>,
    /// The first episode's seed.
    pub seed: u64,
    /// What the policy is: its algorithm, and the task's variant tag if it has one
    /// (`sac-no-robust`).
    pub controller: String,
    /// The policy's figures.
    #[serde(flatten)]
    pub policy: Summary,
    /// The classical controllers' figures on the same episodes.
    pub baselines: Vec<ControllerSummary>,
}

/// The result of `uav eval` on any run directory.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum Evaluation {
    /// A run with one policy.
    Run(EvalSummary),
    /// A group: each member's evaluation.
    Group {
        /// Member name and its evaluation.
        members: Vec<(String, EvalSummary)>,
    },
}

/// Evaluates the run in `dir` as `opts` asks.
pub fn evaluate(dir: &Path, opts: &EvalOptions) -> Result<Evaluation> {
    if opts.episodes == Some(0) {
        return Err(RunError::usage("invalid value '0' for '--episodes' (accepted: an integer >= 1)"));
    }
    match rundir::read_kind(dir)? {
        RunKind::Group { members, .. } => {
            let base =
                opts.out.clone().unwrap_or_else(|| dir.join("eval").join(scenario_dir(opts.scenario.as_deref())));
            let mut out = Vec::new();
            for (sub, _) in members {
                let o = EvalOptions { out: Some(base.join(&sub)), ..opts.clone() };
                out.push((sub.clone(), evaluate_run(&dir.join(&sub), &o)?));
            }
            Ok(Evaluation::Group { members: out })
        }
        RunKind::Planner { .. } => Err(RunError::usage(format!(
            "'{}' is a planner's directory: evaluate it with `uav eval planner {}`",
            dir.display(),
            dir.display()
        ))),
        RunKind::Single { .. } | RunKind::Tilt { .. } => Ok(Evaluation::Run(evaluate_run(dir, opts)?)),
    }
}

fn scenario_dir(scenario: Option<&str>) -> String {
    scenario
        .unwrap_or("default")
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || "-_.".contains(c) { c } else { '_' })
        .collect()
}

/// Evaluates the policy of one run (a single run, a TILT run or stage).
pub fn evaluate_run(dir: &Path, opts: &EvalOptions) -> Result<EvalSummary> {
    let flights = fly_run(dir, opts)?;
    let summary = |f: &Flown| Summary::of(&f.episodes, &flights.metric_names, flights.outcomes);
    let mut controllers = flights.controllers.iter();
    let policy = controllers.next().map(summary).ok_or_else(|| RunError::failed("internal: no policy flight"))?;
    let baselines =
        controllers.map(|f| ControllerSummary { controller: f.controller.clone(), summary: summary(f) }).collect();
    let s = EvalSummary {
        task: flights.task.clone(),
        scenario: flights.scenario.clone(),
        seed: opts.seed,
        controller: flights.label.clone(),
        policy,
        baselines,
    };
    if let Some(out) = &flights.out {
        uav_rl::policy::write_atomic(&out.join("summary.json"), serde_json::to_string_pretty(&s)?.as_bytes())?;
    }
    Ok(s)
}

/// One controller's flown episodes.
#[derive(Debug, Clone)]
pub struct Flown {
    /// `policy` or the baseline's name.
    pub controller: String,
    /// Every episode, in seed order.
    pub episodes: Vec<Episode>,
    /// The info scalars after every step of the first episode, when asked
    /// ([`EvalOptions::keep_steps`]).
    pub steps: Option<StepTable>,
}

/// The info scalars of every step of an episode, by name.
#[derive(Debug, Clone, Default)]
pub struct StepTable {
    /// The names, as the task's `info` gives them.
    pub names: Vec<String>,
    /// One row per step, the values in the order of the names.
    pub rows: Vec<Vec<f64>>,
}

impl StepTable {
    /// The column `name` (empty when there is none).
    pub fn column(&self, name: &str) -> Vec<f64> {
        match self.names.iter().position(|n| n == name) {
            Some(i) => self.rows.iter().map(|r| r[i]).collect(),
            None => Vec::new(),
        }
    }
}

/// What an evaluation flew.
#[derive(Debug, Clone)]
pub struct Flights {
    /// The task.
    pub task: String,
    /// The scenario flown, if one was named (or is the task's default).
    pub scenario: Option<String>,
    /// The task's episode metrics, in the order of each episode's values.
    pub metric_names: Vec<&'static str>,
    /// How the task's episodes fall into classes.
    pub outcomes: Option<uav_rl::task::Outcomes>,
    /// What the policy is (`sac`, `sac-no-robust`).
    pub label: String,
    /// The policy first, then each baseline.
    pub controllers: Vec<Flown>,
    /// Where the logs went, if any were written.
    pub out: Option<PathBuf>,
}

/// Flies the policy of one run, and the asked baselines, as `opts` says; writes the logs
/// and plots (unless `no_log`), not the summary.
pub fn fly_run(dir: &Path, opts: &EvalOptions) -> Result<Flights> {
    let config = config::load_resolved(&dir.join("config.toml"))?;
    let mut policy = Policy::load(dir).map_err(|e| RunError::from(e).as_usage())?;
    registry::visit(&config.task, Evaluate { dir, config: &config, policy: &mut policy, opts })?
}

struct Evaluate<'a> {
    dir: &'a Path,
    config: &'a RunConfig,
    policy: &'a mut Policy,
    opts: &'a EvalOptions,
}

/// The settings of `config`'s task with `scenario` applied (the task's default scenario
/// when `None`), and the scenario's name.
pub fn scenario_settings<T: Task>(config: &RunConfig, scenario: Option<&str>) -> Result<(T::Config, Option<String>)> {
    let base = config.setup::<T>()?.task;
    match scenario.or(T::DEFAULT_SCENARIO) {
        Some(name) => {
            // The flag is the part of the scenario the task names (`--fault`, `--platform`).
            let c = T::scenario(&base, name).map_err(|e| match &e {
                RlError::InvalidConfig { key, .. } if key != "scenario" => RunError::usage(format!("--{key}: {e}")),
                // `FAULT@REFS` is how `--references` reaches the fault-tolerant tasks.
                _ if name.contains('@') => RunError::usage(format!(
                    "--references: task {} has no references to choose (only the fault-tolerant tasks ftc-lon and ftc-lat fly the evaluation profile or drawn ones)",
                    T::NAME
                )),
                _ => RunError::usage(format!("--scenario: {e}")),
            })?;
            Ok((c, Some(name.to_string())))
        }
        None => Ok((base, None)),
    }
}

/// Refuses a policy whose task or widths are not the run's environment's.
pub fn check_policy(policy: &Policy, task: &str, env: &impl Env, dir: &Path) -> Result<()> {
    let (od, ad, _) = uav_rl::trainer::agent_dims(env)?;
    let m = &policy.meta;
    if m.task != task || m.obs_dim != od || m.action_dim != ad {
        return Err(RunError::usage(format!(
            "{}: the policy is for task {} with {} observations and {} actions; the run's task {task} has {od} and {ad}",
            dir.display(),
            m.task,
            m.obs_dim,
            m.action_dim
        )));
    }
    Ok(())
}

impl TaskVisitor for Evaluate<'_> {
    type Output = Result<Flights>;

    fn visit<T: Task>(self) -> Self::Output {
        let Evaluate { dir, config, policy, opts } = self;
        let (settings, scenario) = scenario_settings::<T>(config, opts.scenario.as_deref())?;
        let mut env = T::build(&settings, opts.seed).map_err(|e| RunError::from(e).as_usage())?;
        check_policy(policy, &config.task, &env, dir)?;
        let default = if draws_references(scenario.as_deref()) { DRAWN_EPISODES } else { T::EVAL_EPISODES };
        let episodes = opts.episodes.unwrap_or(default);
        let names = env.episode_metric_names();
        let baselines: Vec<String> = match &opts.baselines {
            Baselines::All => T::BASELINES.iter().map(|s| s.to_string()).collect(),
            Baselines::None => Vec::new(),
            Baselines::Named(v) => v.clone(),
        };
        let pilots = baselines
            .iter()
            .map(|b| T::baseline(b, &settings).map_err(|e| RunError::usage(format!("--baseline: {e}"))))
            .collect::<Result<Vec<_>>>()?;
        let out = opts.out.clone().unwrap_or_else(|| dir.join("eval").join(scenario_dir(scenario.as_deref())));
        let mut recorder = if opts.no_log {
            Recorder::none()
        } else {
            std::fs::create_dir_all(&out).map_err(|e| {
                RunError::usage(format!("cannot create the evaluation directory '{}': {e}", out.display()))
            })?;
            Recorder::open(&out, "log", &config.log, &run_meta(config, "eval"), 1, config.log.plots)?
        };
        let progress = opts.progress.clone().unwrap_or_else(crate::progress::silent);
        let mut trace = opts.trace.as_ref().map(|_| InfoTrace::default());
        let mut controllers = Vec::new();
        let result = (|| -> Result<()> {
            let mut observer = Observers {
                recorder: &mut recorder,
                trace: trace.as_mut(),
                steps: opts.keep_steps.then(StepTable::default),
                first_episode: 0,
                in_first: false,
            };
            let mut act = |o: &[f32], a: &mut [f32]| policy.act(o, a);
            let flown = fly_counted(&mut env, Pilot::Policy(&mut act), episodes, opts.seed, &mut observer, &progress)?;
            controllers.push(Flown { controller: "policy".into(), episodes: flown, steps: observer.steps.take() });
            for (name, pilot) in baselines.iter().zip(pilots) {
                observer.first_episode += u64::from(episodes);
                observer.trace = None;
                observer.steps = opts.keep_steps.then(StepTable::default);
                let flown =
                    fly_counted(&mut env, Pilot::Baseline(pilot), episodes, opts.seed, &mut observer, &progress)?;
                controllers.push(Flown { controller: name.clone(), episodes: flown, steps: observer.steps.take() });
            }
            Ok(())
        })();
        let closed = recorder.finish();
        result?;
        closed?;
        if let (Some(path), Some(t)) = (&opts.trace, &trace) {
            uav_rl::policy::write_atomic(path, t.text.as_bytes())?;
        }
        if !opts.no_log
            && let Some(tr) = &recorder.trace
        {
            let title = format!("{} {}", config.task, scenario.as_deref().unwrap_or("evaluation"));
            crate::run_plots::evaluation_plots(&out, tr, &title)?;
        }
        let variant = T::variant(&settings).map(|v| format!("-{v}")).unwrap_or_default();
        Ok(Flights {
            task: config.task.clone(),
            label: format!("{}{variant}", config.algo),
            scenario,
            metric_names: names,
            outcomes: T::OUTCOMES,
            controllers,
            out: (!opts.no_log).then_some(out),
        })
    }
}

fn fly_counted<E: Env>(
    env: &mut E,
    pilot: Pilot<'_, E>,
    episodes: u32,
    seed: u64,
    observer: &mut dyn FlightObserver<E>,
    progress: &Progress,
) -> Result<Vec<Episode>> {
    let mut bar = Items::new(progress, u64::from(episodes), "episodes");
    let flown = eval::fly(env, pilot, episodes, seed, observer, |e| bar.inc(&format!("return {:.1}", e.ret)));
    bar.finish();
    Ok(flown?)
}

/// The info scalars of one episode, as CSV (`step,<names>`): the state after the reset,
/// then after each step but the last (the rows a controller acted on).
#[derive(Debug, Default)]
pub struct InfoTrace {
    /// The CSV text.
    pub text: String,
    pending: Option<String>,
    rows: u64,
    done: bool,
}

impl InfoTrace {
    fn commit(&mut self) {
        if let Some(row) = self.pending.take() {
            self.text.push_str(&row);
            self.rows += 1;
        }
    }

    fn row<E: Env>(&mut self, env: &E) {
        if self.done {
            return;
        }
        self.commit();
        if self.rows == 0 && self.text.is_empty() {
            let header: Vec<&str> = env.info().iter().map(|(n, _)| *n).collect();
            self.text.push_str(&format!("step,{}\n", header.join(",")));
        }
        let row: Vec<String> = env.info().iter().map(|(_, v)| v.to_string()).collect();
        self.pending = Some(format!("{},{}\n", self.rows, row.join(",")));
    }

    fn end(&mut self) {
        // The state after the last step was acted on by no one.
        self.pending = None;
        self.done = true;
    }
}

/// The recorder (with its episode numbers offset so that several controllers' episodes
/// follow one another in one recording), the trace of the first episode and its steps.
struct Observers<'a> {
    recorder: &'a mut Recorder,
    trace: Option<&'a mut InfoTrace>,
    steps: Option<StepTable>,
    first_episode: u64,
    /// In the first episode of the current controller.
    in_first: bool,
}

fn sink(e: RunError) -> RlError {
    RlError::Io { path: "the evaluation's logs".into(), message: e.to_string() }
}

impl<E: Env> FlightObserver<E> for Observers<'_> {
    fn begin(&mut self, env: &E, episode: u64, step: u64) -> uav_rl::Result<()> {
        self.in_first = episode == 0;
        if let Some(t) = self.trace.as_deref_mut()
            && episode == 0
        {
            t.row(env);
        }
        let offset = self.first_episode * 100_000;
        self.recorder.begin(env, self.first_episode + episode, offset + step).map_err(sink)
    }

    fn step(&mut self, env: &E, step: u64) -> uav_rl::Result<()> {
        if let Some(t) = self.trace.as_deref_mut() {
            t.row(env);
        }
        if let Some(st) = self.steps.as_mut()
            && self.in_first
        {
            if st.names.is_empty() {
                st.names = env.info().iter().map(|(n, _)| n.to_string()).collect();
            }
            st.rows.push(env.info().iter().map(|(_, v)| *v).collect());
        }
        self.recorder.step(env, self.first_episode * 100_000 + step).map_err(sink)
    }

    fn end(&mut self, episode: u64, step: u64, values: &[(String, f64)]) -> uav_rl::Result<()> {
        self.in_first = false;
        if let Some(t) = self.trace.as_deref_mut() {
            t.end();
        }
        self.recorder.end(self.first_episode + episode, self.first_episode * 100_000 + step, values).map_err(sink)
    }
}
