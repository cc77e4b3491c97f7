//! One training of one task: the loop of `uav_rl::trainer` with the run directory's
//! observer (metrics, evaluations, checkpoints, the policy, telemetry, progress).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use uav_rl::checkpoint;
use uav_rl::eval::episode_values;
use uav_rl::learner::Learner;
use uav_rl::policy::{POLICY_FORMAT_VERSION, PolicyMeta, save_policy};
use uav_rl::task::Task;
use uav_rl::tasks::registry::{self, TaskVisitor};
use uav_rl::trainer::{self, EpisodeRecord, EvalRecord, TrainObserver, TrainState};
use uav_rl::{Env, RlError};

use super::progress::TrainProgress;
use super::{Control, TrainSummary};
use crate::config::{self, RunConfig};
use crate::error::{Result, RunError};
use crate::rundir::{self, RunKind};
use crate::sinks::{Recorder, RunMeta};

/// The seed of the loop's generator, kept apart from the environment's stream.
pub fn loop_rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15)
}

/// Starts the run of `config` in the prepared directory `dir`.
pub fn start(dir: &Path, config: &RunConfig, control: &Control) -> Result<TrainSummary> {
    rundir::write_kind(dir, &RunKind::Single { task: config.task.clone() })?;
    crate::error::write(&dir.join("config.toml"), config.to_toml())?;
    struct Start<'a>(&'a Path, &'a RunConfig, &'a Control);
    impl TaskVisitor for Start<'_> {
        type Output = Result<TrainSummary>;
        fn visit<T: Task>(self) -> Self::Output {
            let (dir, config, control) = (self.0, self.1, self.2);
            let state =
                fresh_state::<T>(config).map_err(|e| e.context(dir.join("config.toml").display().to_string()))?;
            run_loop(dir, config, state, control, false)
        }
    }
    registry::visit(&config.task, Start(dir, config, control))?
}

/// The state a fresh run of `config` starts from: the environment reset with the run's
/// seed, a learner initialised from the loop's generator.
pub fn fresh_state<T: Task>(config: &RunConfig) -> Result<TrainState<T::Env>> {
    let setup = config.setup::<T>()?;
    let env = T::build(&setup.task, config.seed).map_err(|e| RunError::from(e).as_usage())?;
    let mut rng = loop_rng(config.seed);
    let (obs, act) = trainer::agent_spaces(&env)?;
    let agent = setup.learner.build(&obs, &act, &mut rng).map_err(|e| RunError::from(e).as_usage())?;
    TrainState::new(agent, env, &setup.train, config.seed, rng).map_err(|e| RunError::from(e).as_usage())
}

/// Continues the run in `dir` from its newest usable checkpoint: one that reads back
/// whole, was trained with the `config.toml` the directory holds, and whose rows
/// `metrics.csv` and `evaluations.csv` still have. A newer checkpoint that is corrupt or
/// ahead of the CSV files is passed over for the one before it, saying so.
pub fn resume(dir: &Path, control: &Control) -> Result<TrainSummary> {
    let config_path = dir.join("config.toml");
    let config = config::load_resolved(&config_path)?;
    let digest = rundir::config_digest(&crate::error::read_to_string(&config_path)?);
    // A complete run resumes too: its checkpoint is read (and checked), the loop has
    // nothing left to do.
    let candidates = rundir::resume_candidates(dir)?;
    struct Resume<'a>(&'a Path, &'a [std::path::PathBuf], &'a RunConfig, &'a str, &'a Control);
    impl TaskVisitor for Resume<'_> {
        type Output = Result<TrainSummary>;
        fn visit<T: Task>(self) -> Self::Output {
            let (dir, candidates, config, digest, control) = (self.0, self.1, self.2, self.3, self.4);
            let (metrics, evals) = (dir.join("metrics.csv"), dir.join("evaluations.csv"));
            let mut passed_over = Vec::new();
            for ckpt in candidates {
                let name = ckpt.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_string();
                let state: TrainState<T::Env> = match checkpoint::load(ckpt) {
                    Ok(state) => state,
                    Err(e) => {
                        passed_over.push(format!("{e}"));
                        continue;
                    }
                };
                if let Some(info) = rundir::checkpoint_info(ckpt)
                    && info.config_digest != digest
                {
                    return Err(RunError::usage(format!(
                        "{}: changed since checkpoint {name} was written (its digest is {digest}, the run's {}); \
                         a run resumes with the config it was trained with: restore the file, or start a new run",
                        dir.join("config.toml").display(),
                        info.config_digest
                    )));
                }
                let (have_m, have_e) = (rundir::csv_rows(&metrics), rundir::csv_rows(&evals));
                if have_m < state.episode || have_e < state.evaluations {
                    passed_over.push(format!(
                        "{name}: metrics.csv has {have_m} of its {} rows and evaluations.csv {have_e} of its {}",
                        state.episode, state.evaluations
                    ));
                    continue;
                }
                if !passed_over.is_empty() {
                    control.progress.note(&format!(
                        "resuming from the older checkpoint {name}; passed over: {}",
                        passed_over.join("; ")
                    ));
                }
                rundir::truncate_csv(&metrics, state.episode as usize)?;
                rundir::truncate_csv(&evals, state.evaluations as usize)?;
                return run_loop(dir, config, state, control, true);
            }
            Err(RunError::usage(format!(
                "{}: no checkpoint to resume from is usable: {}",
                dir.display(),
                passed_over.join("; ")
            )))
        }
    }
    registry::visit(&config.task, Resume(dir, &candidates, &config, &digest, control))?
}

/// What a recording says about the run that wrote it.
pub fn run_meta(config: &RunConfig, kind: &str) -> RunMeta {
    RunMeta {
        task: config.task.clone(),
        algo: config.algo.clone(),
        seed: config.seed,
        config_toml: config.to_toml(),
        kind: kind.into(),
    }
}

/// The policy file of `actor` trained by `config` on `env`. It describes one agent: for a
/// task whose agents share the policy it acts on one row of the joint observation.
pub fn policy_meta(config: &RunConfig, learner: &impl Learner, env: &impl Env) -> PolicyMeta {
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
        layers: learner.actor().layers().to_vec(),
        head: learner.head(),
        action_low,
        action_high,
        config: serde_json::to_value(config).unwrap_or(serde_json::Value::Null),
        weights_digest: None,
    }
}

struct RunObserver<'a> {
    dir: &'a Path,
    config: &'a RunConfig,
    recorder: Recorder,
    metrics: BufWriter<File>,
    evals: BufWriter<File>,
    control: &'a Control,
    progress: TrainProgress,
    last_eval: Option<f64>,
    metric_names: Vec<&'static str>,
    /// Of the `config.toml` the run trains with, for each checkpoint's record.
    config_digest: String,
}

fn io(path: &Path, e: std::io::Error) -> RlError {
    RlError::Io { path: path.display().to_string(), message: e.to_string() }
}

fn sink_error(dir: &Path, e: RunError) -> RlError {
    RlError::Io { path: dir.display().to_string(), message: e.to_string() }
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
        let mut values = episode_values(r.episode_return, r.length, &r.info, &self.metric_names);
        // The recordings' learning curves show the losses of the episode's last update too.
        if let Some(u) = r.last_update {
            values.push(("critic_loss".into(), f64::from(u.critic_loss)));
            if let Some(a) = u.actor_loss {
                values.push(("actor_loss".into(), f64::from(a)));
            }
        }
        self.recorder.end(r.episode, r.step, &values).map_err(|e| sink_error(self.dir, e))?;
        let (critic, actor) = match r.last_update {
            Some(u) => (u.critic_loss.to_string(), u.actor_loss.map(|a| a.to_string()).unwrap_or_default()),
            None => (String::new(), String::new()),
        };
        let success = r.info.success.map(|s| u8::from(s).to_string()).unwrap_or_default();
        let buffer = r.buffer_figure.map(|v| v.to_string()).unwrap_or_default();
        let path = self.dir.join("metrics.csv");
        write!(
            self.metrics,
            "{},{},{},{},{},{success},{critic},{actor},{buffer}",
            r.episode,
            r.step,
            r.episode_return,
            r.length,
            u8::from(r.terminated)
        )
        .map_err(|e| io(&path, e))?;
        for m in &r.info.metrics {
            write!(self.metrics, ",{m}").map_err(|e| io(&path, e))?;
        }
        writeln!(self.metrics).map_err(|e| io(&path, e))?;
        self.progress.episode(r);
        Ok(())
    }

    fn on_eval(&mut self, r: &EvalRecord) -> uav_rl::Result<()> {
        let returns: Vec<String> = r.returns.iter().map(|v| v.to_string()).collect();
        let success = r.success_rate().map(|v| v.to_string()).unwrap_or_default();
        writeln!(self.evals, "{},{},{},{},{},{success}", r.step, r.mean(), r.std(), returns.join(" "), r.episode)
            .map_err(|e| io(&self.dir.join("evaluations.csv"), e))?;
        self.last_eval = Some(r.mean());
        self.progress.eval(r);
        Ok(())
    }

    fn on_checkpoint(&mut self, state: &TrainState<E>) -> uav_rl::Result<()> {
        self.metrics.flush().map_err(|e| io(&self.dir.join("metrics.csv"), e))?;
        self.evals.flush().map_err(|e| io(&self.dir.join("evaluations.csv"), e))?;
        let bytes = checkpoint::encode(state)?;
        let info = rundir::CheckpointInfo {
            step: state.step,
            episodes: state.episode,
            evaluations: state.evaluations,
            config_digest: self.config_digest.clone(),
        };
        rundir::save_checkpoint(self.dir, &info, &bytes).map_err(|e| sink_error(self.dir, e))?;
        save_policy(
            &self.dir.join("policy"),
            state.agent.actor(),
            &policy_meta(self.config, &state.agent, &state.env),
        )?;
        Ok(())
    }

    fn should_stop(&mut self, state: &TrainState<E>) -> bool {
        self.progress.step(state.step);
        self.control.stop.is_stopped()
    }
}

/// Marks the run in `dir` failed at `step` with `e` as the reason (as far as the disk
/// allows) and gives `e` back.
fn failed(dir: &Path, step: u64, e: RunError) -> RunError {
    let _ = rundir::write_status(dir, serde_json::json!({ "status": "failed", "step": step, "reason": e.to_string() }));
    e
}

/// Trains `state` to the end of `config`'s budget (or until stopped) in `dir`: metrics,
/// evaluations, checkpoints and the policy as it goes, the logs closed whatever happens.
pub fn run_loop<E: Env + Clone + Serialize>(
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
    rundir::write_status(dir, serde_json::json!({ "status": "running", "step": state.step }))?;
    let names = state.env.episode_metric_names();
    let header = ["episode,step,return,length,terminated,success,critic_loss,actor_loss,buffer"]
        .into_iter()
        .chain(names.iter().copied())
        .collect::<Vec<_>>()
        .join(",");
    let mut observer = RunObserver {
        dir,
        config,
        recorder,
        metrics: rundir::open_csv(&dir.join("metrics.csv"), &header, resuming)?,
        evals: rundir::open_csv(
            &dir.join("evaluations.csv"),
            "step,mean_return,std_return,returns,episode,success_rate",
            resuming,
        )?,
        control,
        progress: TrainProgress::new(control, state.step, state.episode, &config.train),
        last_eval: None,
        metric_names: names,
        config_digest: rundir::config_digest(&crate::error::read_to_string(&dir.join("config.toml"))?),
    };
    let result = trainer::train(&mut state, &config.train, &mut observer);
    // Whatever happened, the logs are closed with their indexes, so what was recorded
    // stays readable.
    let closed = observer.recorder.finish();
    observer.progress.finish();
    let metrics_path = dir.join("metrics.csv");
    let evals_path = dir.join("evaluations.csv");
    let ended = result.map_err(RunError::from).and_then(|complete| {
        closed?;
        observer.metrics.flush().map_err(|e| RunError::io(&metrics_path, e))?;
        observer.evals.flush().map_err(|e| RunError::io(&evals_path, e))?;
        Ok(complete)
    });
    let final_mean_return = observer.last_eval;
    let complete = match ended {
        Ok(complete) => complete,
        Err(e) => {
            // What was recorded up to the fault stays: the rows, the logs, the last
            // checkpoint (from before it); the status says why the run ended.
            let _ = observer.metrics.flush();
            let _ = observer.evals.flush();
            return Err(failed(dir, state.step, e));
        }
    };
    drop(observer);
    if config.log.plots {
        crate::run_plots::learning_curves(dir).map_err(|e| failed(dir, state.step, e))?;
    }
    let status = if complete { "complete" } else { "interrupted" };
    rundir::write_status(dir, serde_json::json!({ "status": status, "step": state.step }))
        .map_err(|e| failed(dir, state.step, e))?;
    Ok(TrainSummary {
        run_dir: dir.to_path_buf(),
        complete,
        steps: state.step,
        final_mean_return,
        wall_s: t0.elapsed().as_secs_f64(),
        parts: Vec::new(),
    })
}
