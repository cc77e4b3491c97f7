//! Run orchestration: a resolved config becomes a run directory.
//!
//! ```text
//! runs/<task>__<algo>__<seed>__<UTC time>/
//!   config.toml          the config exactly as resolved
//!   status.json          "running", "interrupted" (resumable) or "complete"
//!   metrics.csv          one row per training episode
//!   evaluations.csv      one row per periodic deterministic evaluation
//!   checkpoints/         step_<N>.ckpt (the whole training state) and `latest`
//!   policy.safetensors   the actor's weights
//!   policy.json          how to run them
//!   log.mcap             telemetry for Foxglove (see `sinks::mcap`)
//!   log.rrd              the same for the Rerun viewer (see `sinks::rerun`)
//!   log-from-step-N.*    the logs of a run resumed at step N (a file cannot be continued
//!                        once closed, so each invocation writes its own)
//!   plots/learning.png   return, success rate, task metric, evaluations
//!   eval/<scenario>/     what `uav eval` wrote: summary.json, logs, trajectory and error plots
//! ```

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Context, Result};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use uav_rl::Env;
use uav_rl::ResetOptions;
use uav_rl::agent::{Agent, Learner};
use uav_rl::checkpoint;
use uav_rl::policy::{POLICY_FORMAT_VERSION, Policy, PolicyMeta, save_policy};
use uav_rl::tasks::formation::FormationScenario;
use uav_rl::tasks::path_following::Scenario;
use uav_rl::tasks::{FormationEnv, PathFollowing, Pendulum};
use uav_rl::trainer::{self, EpisodeRecord, EvalRecord, TrainObserver, TrainState};

use crate::config::{self, Overrides, RunConfig};
use crate::error::RunError;
use crate::progress::{Counter, CounterSpec, Progress};
use crate::sinks::{Recorder, RunMeta};
use crate::stop::StopToken;

/// How many checkpoints a run keeps (the newest ones).
const KEEP_CHECKPOINTS: usize = 2;

/// The seed of the loop's generator, kept apart from the environment's stream.
pub(crate) fn loop_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15)
}

fn make_agent(c: &RunConfig, env: &impl Env, rng: &mut ChaCha8Rng) -> Result<Agent> {
    let (obs_space, action_space) = trainer::agent_spaces(env)?;
    let algo = c.algo_config().expect("validated");
    algo.build(&obs_space, &action_space, rng).map_err(|e| RunError::usage(format!("{}: {e}", c.task)))
}

/// The task's environment as the run's config describes it, with `scenario` (a task's
/// evaluation scenario name) applied when given.
fn path_following_env(c: &RunConfig, seed: u64, scenario: Option<&str>) -> Result<PathFollowing> {
    let mut cfg = c.path_following.clone().unwrap_or_default();
    if let Some(name) = scenario {
        cfg.scenario = Scenario::by_name(name).map_err(|e| RunError::usage(format!("--scenario: {e}")))?;
    }
    PathFollowing::new(cfg, seed).map_err(|e| RunError::usage(format!("[path_following] {e}")))
}

fn formation_env(c: &RunConfig, seed: u64, scenario: Option<&str>) -> Result<FormationEnv> {
    let mut cfg = c.formation.clone().unwrap_or_default();
    if let Some(name) = scenario {
        cfg.scenario = FormationScenario::by_name(name).map_err(|e| RunError::usage(format!("--scenario: {e}")))?;
    }
    FormationEnv::new(cfg, seed).map_err(|e| RunError::usage(format!("[formation] {e}")))
}

/// Calls `$body` with `$env` bound to the run's environment, whatever its type.
macro_rules! with_env {
    ($config:expr, $seed:expr, $scenario:expr, |$env:ident| $body:expr) => {
        match $config.task.as_str() {
            "path-following" => {
                let $env = path_following_env($config, $seed, $scenario)?;
                $body
            }
            "formation" => {
                let $env = formation_env($config, $seed, $scenario)?;
                $body
            }
            "ftc-lon" | "ftc-lat" => {
                let $env = crate::ftc::env_for_run($config, $seed, $scenario)?;
                $body
            }
            "landing" => {
                let $env = crate::landing::env_for_run($config, $seed, $scenario)?;
                $body
            }
            _ => {
                if let Some(s) = $scenario {
                    return Err(RunError::usage(format!(
                        "--scenario '{s}' does not apply to task {} (it has one scenario)",
                        $config.task
                    ))
                    .into());
                }
                let $env = Pendulum::new($seed);
                $body
            }
        }
    };
}

/// The default run directory name: `<task>__<algo>__<seed>__<YYYYmmddTHHMMSSZ>`.
pub fn default_run_dir(c: &RunConfig) -> PathBuf {
    PathBuf::from("runs").join(format!("{}__{}__{}__{}", c.task, c.algo, c.seed, utc_stamp()))
}

fn utc_stamp() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z", rem / 3600, (rem / 60) % 60, rem % 60)
}

/// How the caller follows and stops long work: where progress goes, the label that names
/// this piece of work among others (a run of a grid), and the token that stops it.
#[derive(Debug, Clone)]
pub struct Control {
    /// Where progress goes.
    pub progress: Progress,
    /// Names this work among others in the progress display; empty when it is alone.
    pub label: String,
    /// Raised, it stops the work at the next step with a checkpoint.
    pub stop: StopToken,
}

impl Default for Control {
    fn default() -> Self {
        Self { progress: crate::progress::silent(), label: String::new(), stop: StopToken::new() }
    }
}

impl Control {
    /// The same progress and stop token, another label.
    pub fn labelled(&self, label: impl Into<String>) -> Self {
        Self { label: label.into(), ..self.clone() }
    }

    /// The same stop token, no progress display.
    pub fn quiet(&self) -> Self {
        Self { progress: crate::progress::silent(), label: String::new(), stop: self.stop.clone() }
    }
}

/// Options of `uav train`.
#[derive(Debug, Clone, Default)]
pub struct TrainOptions {
    /// Where to write the run; `None` picks [`default_run_dir`].
    pub out: Option<PathBuf>,
    /// Overwrite an existing run directory.
    pub force: bool,
    /// Progress and stopping.
    pub control: Control,
}

/// What a finished (or interrupted) training reports.
#[derive(Debug, Clone, Serialize)]
pub struct TrainSummary {
    /// The run directory.
    pub run_dir: PathBuf,
    /// Whether the whole budget ran (false: interrupted, resumable).
    pub complete: bool,
    /// Environment steps taken.
    pub steps: u64,
    /// Mean return of the last evaluation.
    pub final_mean_return: Option<f64>,
    /// Wall-clock seconds of this invocation.
    pub wall_s: f64,
}

/// Starts a new run.
pub fn train_new(task: &str, overrides: &Overrides, opts: &TrainOptions) -> Result<TrainSummary> {
    let config = config::resolve(task, overrides)?;
    let dir = opts.out.clone().unwrap_or_else(|| default_run_dir(&config));
    prepare_dir(&dir, opts.force)?;
    std::fs::write(dir.join("config.toml"), config::to_toml(&config))
        .with_context(|| format!("cannot write {}", dir.join("config.toml").display()))?;
    with_env!(&config, config.seed, None::<&str>, |env| {
        let mut rng = loop_rng(config.seed);
        let agent = make_agent(&config, &env, &mut rng)?;
        let state = TrainState::new(agent, env, &config.train, config.seed, rng)
            .map_err(|e| RunError::usage(format!("{}: {e}", dir.join("config.toml").display())))?;
        run_loop(&dir, &config, state, &opts.control, false)
    })
}

/// Continues the run in `dir` from its newest checkpoint.
pub fn resume(dir: &Path, control: &Control) -> Result<TrainSummary> {
    let ckpt = latest_checkpoint(dir)?;
    let config = config::load_resolved(&dir.join("config.toml"))?;
    match config.task.as_str() {
        "path-following" => resume_with::<PathFollowing>(dir, &ckpt, &config, control),
        "formation" => resume_with::<FormationEnv>(dir, &ckpt, &config, control),
        "ftc-lon" | "ftc-lat" => resume_with::<uav_rl::tasks::FtcEnv>(dir, &ckpt, &config, control),
        "landing" => resume_with::<uav_rl::tasks::Landing>(dir, &ckpt, &config, control),
        _ => resume_with::<Pendulum>(dir, &ckpt, &config, control),
    }
}

fn resume_with<E: Env + Clone + Serialize + serde::de::DeserializeOwned>(
    dir: &Path,
    ckpt: &Path,
    config: &RunConfig,
    control: &Control,
) -> Result<TrainSummary> {
    let state: TrainState<E> = checkpoint::load(ckpt).map_err(|e| RunError::usage(e.to_string()))?;
    truncate_csv(&dir.join("metrics.csv"), state.episode as usize)?;
    truncate_csv(&dir.join("evaluations.csv"), state.evaluations as usize)?;
    run_loop(dir, config, state, control, true)
}

/// Whether `dir` holds a complete run whose `config.toml` is exactly `config_text` (so a
/// reproduction can reuse it instead of training again).
pub fn is_complete_with(dir: &Path, config_text: &str) -> bool {
    let status = std::fs::read_to_string(dir.join("status.json")).unwrap_or_default();
    let same = std::fs::read_to_string(dir.join("config.toml")).map(|t| t == config_text).unwrap_or(false);
    same && status.contains("\"complete\"")
}

/// The named columns of a run's `metrics.csv`, one vector per name (empty cells and `NaN`
/// read as NaN).
pub fn read_metric_columns(dir: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    read_csv_columns(&dir.join("metrics.csv"), names)
}

/// The named columns of a numeric CSV this crate writes (`metrics.csv`, `uav eval --trace`),
/// one vector per name; a missing column is an error naming the file.
pub fn read_csv_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let cols = names
        .iter()
        .map(|n| {
            header
                .iter()
                .position(|h| h == n)
                .ok_or_else(|| RunError::failed(format!("{}: no column {n}", path.display())))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut out = vec![Vec::new(); names.len()];
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        for (o, &c) in out.iter_mut().zip(&cols) {
            o.push(f.get(c).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN));
        }
    }
    Ok(out)
}

fn latest_checkpoint(dir: &Path) -> Result<PathBuf> {
    if !dir.join("config.toml").is_file() {
        return Err(RunError::usage(format!("'{}' is not a run directory (no config.toml)", dir.display())));
    }
    let marker = dir.join("checkpoints").join("latest");
    let name = std::fs::read_to_string(&marker).map_err(|_| {
        RunError::usage(format!("{}: no checkpoint to resume from (missing {})", dir.display(), marker.display()))
    })?;
    let path = dir.join("checkpoints").join(name.trim());
    if !path.is_file() {
        return Err(RunError::usage(format!("{}: the latest checkpoint {} is missing", dir.display(), path.display())));
    }
    Ok(path)
}

pub(crate) fn prepare_dir(dir: &Path, force: bool) -> Result<()> {
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir).map(|mut d| d.next().is_some()).unwrap_or(true);
        if non_empty && !force {
            return Err(RunError::usage(format!(
                "run directory '{}' already exists and is not empty (use --force to overwrite it, or --resume {} to continue it)",
                dir.display(),
                dir.display()
            )));
        }
        if non_empty {
            std::fs::remove_dir_all(dir).with_context(|| format!("cannot clear {}", dir.display()))?;
        }
    }
    std::fs::create_dir_all(dir.join("checkpoints"))
        .map_err(|e| RunError::usage(format!("cannot create run directory '{}': {e}", dir.display())))?;
    // Find out now, not after an hour of training, whether the directory is writable.
    let probe = dir.join(".write-test");
    std::fs::write(&probe, b"ok")
        .map_err(|e| RunError::usage(format!("run directory '{}' is not writable: {e}", dir.display())))?;
    std::fs::remove_file(&probe).ok();
    Ok(())
}

/// Keeps the header and the first `rows` data rows of a CSV (rows written after the
/// checkpoint a run resumes from are written again).
fn truncate_csv(path: &Path, rows: usize) -> Result<()> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(()) };
    let kept: Vec<&str> = text.lines().take(rows + 1).collect();
    let mut out = kept.join("\n");
    out.push('\n');
    std::fs::write(path, out).with_context(|| format!("cannot rewrite {}", path.display()))
}

/// What a recording says about the run that wrote it.
fn run_meta(config: &RunConfig, kind: &str) -> RunMeta {
    RunMeta {
        task: config.task.clone(),
        algo: config.algo.clone(),
        seed: config.seed,
        config_toml: config::to_toml(config),
        kind: kind.into(),
    }
}

fn write_status(dir: &Path, status: &str, step: u64) -> Result<()> {
    let json = serde_json::json!({ "status": status, "step": step });
    uav_rl::policy::write_atomic(&dir.join("status.json"), json.to_string().as_bytes())?;
    Ok(())
}

/// The policy file describes one agent: for a task whose agents share the policy it acts
/// on one row of the joint observation.
fn policy_meta(config: &RunConfig, agent: &Agent, env: &impl Env) -> PolicyMeta {
    let (mut action_low, mut action_high) = env.physical_action_bounds();
    let (obs_dim, action_dim, _) = trainer::agent_dims(env).unwrap_or((0, 0, 1));
    action_low.truncate(action_dim);
    action_high.truncate(action_dim);
    PolicyMeta {
        format_version: POLICY_FORMAT_VERSION,
        task: config.task.clone(),
        algorithm: config.algo.clone(),
        seed: config.seed,
        obs_dim,
        action_dim,
        layers: agent.actor().layers().to_vec(),
        head: agent.head(),
        action_low,
        action_high,
        config: serde_json::to_value(config).unwrap_or(serde_json::Value::Null),
    }
}

struct RunObserver<'a> {
    dir: &'a Path,
    config: &'a RunConfig,
    recorder: Recorder,
    metrics: BufWriter<File>,
    evals: BufWriter<File>,
    stop: StopToken,
    progress: TrainProgress,
    last_eval: Option<f64>,
    metric_names: Vec<&'static str>,
}

fn open_csv(path: &Path, header: &str, append: bool) -> Result<BufWriter<File>> {
    let exists = append && path.is_file();
    let f = OpenOptions::new()
        .create(true)
        .append(exists)
        .write(true)
        .truncate(!exists)
        .open(path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    let mut w = BufWriter::new(f);
    if !exists {
        writeln!(w, "{header}")?;
    }
    Ok(w)
}

/// The figures of an episode that every sink gets.
fn episode_values(r: &EpisodeRecord, metric_names: &[&'static str]) -> Vec<(String, f64)> {
    let mut v = vec![("return".to_string(), r.episode_return), ("length".to_string(), r.length as f64)];
    if let Some(s) = r.info.success {
        v.push(("success".into(), f64::from(u8::from(s))));
    }
    v.extend(metric_names.iter().zip(&r.info.metrics).map(|(n, m)| (n.to_string(), *m)));
    v
}

fn sink_error(dir: &Path, e: RunError) -> uav_rl::RlError {
    uav_rl::RlError::Io { path: dir.display().to_string(), message: format!("{e:#}") }
}

impl<E: Env + Clone + Serialize> TrainObserver<E> for RunObserver<'_> {
    fn on_episode_start(&mut self, env: &E, episode: u64, step: u64) -> uav_rl::Result<()> {
        self.recorder.begin(env, episode, step).map_err(|e| sink_error(self.dir, e))
    }

    #[inline]
    fn on_step(&mut self, env: &E, step: u64) -> uav_rl::Result<()> {
        self.recorder.step(env, step).map_err(|e| sink_error(self.dir, e))
    }

    fn on_episode(&mut self, r: &EpisodeRecord) -> uav_rl::Result<()> {
        self.recorder
            .end(r.episode, r.step, &episode_values(r, &self.metric_names))
            .map_err(|e| sink_error(self.dir, e))?;
        let (critic, actor) = match r.last_update {
            Some(u) => (u.critic_loss.to_string(), u.actor_loss.map(|a| a.to_string()).unwrap_or_default()),
            None => (String::new(), String::new()),
        };
        let success = r.info.success.map(|s| u8::from(s).to_string()).unwrap_or_default();
        let buffer = r.buffer_figure.map(|v| v.to_string()).unwrap_or_default();
        write!(
            self.metrics,
            "{},{},{},{},{},{success},{critic},{actor},{buffer}",
            r.episode,
            r.step,
            r.episode_return,
            r.length,
            u8::from(r.terminated)
        )
        .map_err(|e| io(self.dir, e))?;
        for m in &r.info.metrics {
            write!(self.metrics, ",{m}").map_err(|e| io(self.dir, e))?;
        }
        writeln!(self.metrics).map_err(|e| io(self.dir, e))?;
        self.progress.episode(r);
        Ok(())
    }

    fn on_eval(&mut self, r: &EvalRecord) -> uav_rl::Result<()> {
        let returns: Vec<String> = r.returns.iter().map(|v| v.to_string()).collect();
        writeln!(self.evals, "{},{},{},{}", r.step, r.mean(), r.std(), returns.join(" "))
            .map_err(|e| io(self.dir, e))?;
        self.last_eval = Some(r.mean());
        self.progress.eval(r);
        Ok(())
    }

    fn on_checkpoint(&mut self, state: &TrainState<E>) -> uav_rl::Result<()> {
        self.metrics.flush().map_err(|e| io(self.dir, e))?;
        self.evals.flush().map_err(|e| io(self.dir, e))?;
        let ckdir = self.dir.join("checkpoints");
        let name = format!("step_{:010}.ckpt", state.step);
        checkpoint::save(&ckdir.join(&name), state)?;
        uav_rl::policy::write_atomic(&ckdir.join("latest"), name.as_bytes())?;
        // Older checkpoints beyond the newest few are dropped to bound disk use.
        if let Ok(entries) = std::fs::read_dir(&ckdir) {
            let mut ckpts: Vec<PathBuf> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "ckpt"))
                .collect();
            ckpts.sort();
            for old in ckpts.iter().rev().skip(KEEP_CHECKPOINTS) {
                std::fs::remove_file(old).ok();
            }
        }
        save_policy(
            &self.dir.join("policy"),
            state.agent.actor(),
            &policy_meta(self.config, &state.agent, &state.env),
        )?;
        Ok(())
    }

    fn should_stop(&mut self, state: &TrainState<E>) -> bool {
        self.progress.step(state.step);
        self.stop.is_stopped()
    }
}

fn io(dir: &Path, e: std::io::Error) -> uav_rl::RlError {
    uav_rl::RlError::Io { path: dir.display().to_string(), message: e.to_string() }
}

pub(crate) fn run_loop<E: Env + Clone + Serialize>(
    dir: &Path,
    config: &RunConfig,
    mut state: TrainState<E>,
    control: &Control,
    resuming: bool,
) -> Result<TrainSummary> {
    let t0 = Instant::now();
    // The log files are opened before the first step, so that an unwritable directory or
    // disk is reported now rather than after hours of training.
    let stem = if resuming { format!("log-from-step-{}", state.step) } else { "log".to_string() };
    let recorder =
        Recorder::open(dir, &stem, &config.log, &run_meta(config, "train"), config.log.trajectory_every, false)?;
    write_status(dir, "running", state.step)?;
    let mut observer = RunObserver {
        dir,
        config,
        recorder,
        metric_names: state.env.episode_metric_names(),
        metrics: open_csv(
            &dir.join("metrics.csv"),
            &["episode,step,return,length,terminated,success,critic_loss,actor_loss,buffer".to_string()]
                .into_iter()
                .chain(state.env.episode_metric_names().into_iter().map(String::from))
                .collect::<Vec<_>>()
                .join(","),
            resuming,
        )?,
        evals: open_csv(&dir.join("evaluations.csv"), "step,mean_return,std_return,returns", resuming)?,
        stop: control.stop.clone(),
        progress: TrainProgress::new(control, state.step, state.episode, &config.train),
        last_eval: None,
    };
    let result = trainer::train(&mut state, &config.train, &mut observer);
    // Whatever happened, the logs are closed with their indexes, so what was recorded
    // stays readable.
    let closed = observer.recorder.finish();
    let complete = result?;
    closed?;
    observer.progress.finish();
    observer.metrics.flush().map_err(|e| RunError::io(&dir.join("metrics.csv"), e))?;
    observer.evals.flush().map_err(|e| RunError::io(&dir.join("evaluations.csv"), e))?;
    let final_mean_return = observer.last_eval;
    drop(observer);
    if config.log.plots {
        crate::run_plots::learning_curves(dir)?;
    }
    write_status(dir, if complete { "complete" } else { "interrupted" }, state.step)?;
    Ok(TrainSummary {
        run_dir: dir.to_path_buf(),
        complete,
        steps: state.step,
        final_mean_return,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// A training's progress: steps (or episodes, when the budget is in episodes) with
/// steps/s, the episode, the recent return (and success rate, for tasks that define
/// success); evaluations as notes.
struct TrainProgress {
    counter: Box<dyn Counter>,
    /// The budget counts episodes (`max_episodes`), not steps.
    by_episode: bool,
    start_step: u64,
    t0: Instant,
    step: u64,
    episodes: u64,
    recent: std::collections::VecDeque<(f64, Option<bool>)>,
}

impl TrainProgress {
    fn new(control: &Control, step: u64, episode: u64, train: &uav_rl::trainer::TrainConfig) -> Self {
        let by_episode = train.max_episodes > 0;
        let counter = control.progress.counter(CounterSpec {
            label: control.label.clone(),
            total: if by_episode { train.max_episodes } else { train.total_steps },
            unit: if by_episode { "episodes" } else { "steps" },
            position: if by_episode { episode } else { step },
        });
        Self {
            counter,
            by_episode,
            start_step: step,
            t0: Instant::now(),
            step,
            episodes: episode,
            recent: Default::default(),
        }
    }

    fn rate(&self) -> f64 {
        (self.step - self.start_step) as f64 / self.t0.elapsed().as_secs_f64().max(1e-9)
    }

    /// "recent return -150.2, success 80 %" over the last 10 episodes.
    fn recent(&self) -> String {
        let n = self.recent.len().max(1) as f64;
        let ret = self.recent.iter().map(|(r, _)| r).sum::<f64>() / n;
        let flags: Vec<bool> = self.recent.iter().filter_map(|(_, s)| *s).collect();
        let success = if flags.is_empty() {
            String::new()
        } else {
            format!(", success {:.0} %", 100.0 * flags.iter().filter(|&&f| f).count() as f64 / flags.len() as f64)
        };
        format!("recent return {ret:.1}{success}")
    }

    fn message(&self) -> String {
        format!("{:.0} steps/s, episode {}, {}", self.rate(), self.episodes, self.recent())
    }

    fn step(&mut self, step: u64) {
        self.step = step;
        // A message costs a format; a thousand steps apart is several times a second.
        if !self.by_episode && step.is_multiple_of(1024) {
            let message = self.message();
            self.counter.update(step, &message);
        }
    }

    fn episode(&mut self, r: &EpisodeRecord) {
        self.episodes = r.episode + 1;
        self.step = r.step;
        self.recent.push_back((r.episode_return, r.info.success));
        if self.recent.len() > 10 {
            self.recent.pop_front();
        }
        if self.by_episode {
            let message = self.message();
            self.counter.update(self.episodes, &message);
        }
    }

    fn eval(&mut self, r: &EvalRecord) {
        self.counter.note(&format!("eval at step {}: mean return {:.1} ± {:.1}", r.step, r.mean(), r.std()));
    }

    fn finish(&mut self) {
        self.counter.finish();
    }
}

/// The result of `uav eval`.
#[derive(Debug, Clone, Serialize)]
pub struct EvalSummary {
    /// Mean return.
    pub mean_return: f64,
    /// Population standard deviation of the returns.
    pub std_return: f64,
    /// Number of episodes.
    pub episodes: usize,
    /// Every episode's return, in seed order.
    pub returns: Vec<f64>,
    /// The first episode's seed.
    pub seed: u64,
    /// The scenario, for tasks that have several.
    pub scenario: Option<String>,
    /// Share of successful episodes, for tasks that define success.
    pub success_rate: Option<f64>,
    /// The task's episode metrics: name, mean over the episodes, worst (largest) episode.
    pub metrics: Vec<(String, f64, f64)>,
}

/// What `uav eval` is asked.
#[derive(Debug, Clone, Default)]
pub struct EvalOptions {
    /// Episodes to run (>= 1).
    pub episodes: u32,
    /// Seed of the first episode; episode `i` uses `seed + i`.
    pub seed: u64,
    /// The task's evaluation scenario (path-following: training, curve, complex).
    pub scenario: Option<String>,
    /// Write every step's info scalars of the first episode to this CSV.
    pub trace: Option<PathBuf>,
    /// Directory of the evaluation's logs, plots and `summary.json`; `None`:
    /// `RUN_DIR/eval/<scenario or "default">`.
    pub out: Option<PathBuf>,
    /// Write nothing but the trace.
    pub no_log: bool,
    /// Where progress goes (a counter of episodes).
    pub progress: Option<Progress>,
}

/// Evaluates the policy of the run in `dir` for `episodes` episodes from seed `seed`, on the
/// task's default scenario.
pub fn eval(dir: &Path, episodes: u32, seed: u64) -> Result<EvalSummary> {
    eval_with(dir, &EvalOptions { episodes, seed, ..EvalOptions::default() })
}

/// Evaluates the policy of the run in `dir` as `opts` asks.
pub fn eval_with(dir: &Path, opts: &EvalOptions) -> Result<EvalSummary> {
    if opts.episodes == 0 {
        return Err(RunError::usage("invalid value '0' for '--episodes' (accepted: an integer >= 1)"));
    }
    let config = config::load_resolved(&dir.join("config.toml"))?;
    let mut policy = Policy::load(dir).map_err(|e| RunError::usage(e.to_string()))?;
    let out = opts.out.clone().unwrap_or_else(|| dir.join("eval").join(opts.scenario.as_deref().unwrap_or("default")));
    let mut recorder = if opts.no_log {
        Recorder::none()
    } else {
        std::fs::create_dir_all(&out)
            .map_err(|e| RunError::usage(format!("cannot create the evaluation directory '{}': {e}", out.display())))?;
        Recorder::open(&out, "log", &config.log, &run_meta(&config, "eval"), 1, config.log.plots)?
    };
    let summary =
        with_env!(&config, opts.seed, opts.scenario.as_deref(), |env| eval_env(env, &mut policy, opts, &mut recorder))?;
    recorder.finish()?;
    if !opts.no_log {
        if let Some(trace) = &recorder.trace {
            let title = format!("{} {}", config.task, opts.scenario.as_deref().unwrap_or("evaluation"));
            crate::run_plots::evaluation_plots(&out, trace, &title)?;
        }
        uav_rl::policy::write_atomic(&out.join("summary.json"), serde_json::to_string_pretty(&summary)?.as_bytes())?;
    }
    Ok(summary)
}

fn eval_env(
    mut env: impl Env,
    policy: &mut Policy,
    opts: &EvalOptions,
    recorder: &mut Recorder,
) -> Result<EvalSummary> {
    let k = env.shared_agents().max(1);
    let mut obs = vec![0.0; env.observation_space().dim()];
    let mut action = vec![0.0; env.action_space().dim()];
    let names = env.episode_metric_names();
    let mut returns = Vec::new();
    let mut successes = Vec::new();
    let mut per_metric: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut trace = opts.trace.as_ref().map(|path| (path.clone(), String::new()));
    let progress = opts.progress.clone().unwrap_or_else(crate::progress::silent);
    let mut bar = crate::progress::Items::new(&progress, u64::from(opts.episodes), "episodes");
    let mut global_step = 0u64;
    for i in 0..opts.episodes {
        env.reset(Some(opts.seed + u64::from(i)), &ResetOptions::default(), &mut obs)?;
        recorder.begin(&env, u64::from(i), global_step)?;
        let mut total = 0.0;
        let mut t = 0u64;
        loop {
            if let Some((_, text)) = trace.as_mut().filter(|_| i == 0) {
                if t == 0 {
                    let header: Vec<&str> = env.info().iter().map(|(n, _)| *n).collect();
                    text.push_str(&format!("step,{}\n", header.join(",")));
                }
                let row: Vec<String> = env.info().iter().map(|(_, v)| v.to_string()).collect();
                text.push_str(&format!("{t},{}\n", row.join(",")));
            }
            trainer::act_rows(k, &obs, &mut action, |o, a| policy.act(o, a));
            let out = env.step(&action, &mut obs);
            total += out.reward;
            t += 1;
            global_step += 1;
            recorder.step(&env, global_step)?;
            if out.done() {
                break;
            }
        }
        returns.push(total);
        let info = env.episode_info();
        let mut values = vec![("return".to_string(), total), ("length".to_string(), t as f64)];
        if let Some(s) = info.success {
            values.push(("success".into(), f64::from(u8::from(s))));
        }
        values.extend(names.iter().zip(&info.metrics).map(|(n, m)| (n.to_string(), *m)));
        recorder.end(u64::from(i), global_step, &values)?;
        bar.inc(&format!("return {total:.1}"));
        if let Some(s) = info.success {
            successes.push(s);
        }
        for (m, v) in per_metric.iter_mut().zip(info.metrics) {
            m.push(v);
        }
    }
    bar.finish();
    if let Some((path, text)) = trace {
        uav_rl::policy::write_atomic(&path, text.as_bytes())?;
    }
    let rec = EvalRecord { step: 0, returns };
    Ok(EvalSummary {
        mean_return: rec.mean(),
        std_return: rec.std(),
        episodes: rec.returns.len(),
        returns: rec.returns,
        seed: opts.seed,
        scenario: opts.scenario.clone(),
        success_rate: (!successes.is_empty())
            .then(|| successes.iter().filter(|&&s| s).count() as f64 / successes.len() as f64),
        metrics: names
            .iter()
            .zip(&per_metric)
            .map(|(n, v)| {
                (
                    n.to_string(),
                    v.iter().sum::<f64>() / v.len().max(1) as f64,
                    v.iter().copied().fold(f64::MIN, f64::max),
                )
            })
            .collect(),
    })
}
