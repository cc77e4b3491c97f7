//! A TILT training (Algorithm 5, `uav_rl::tilt`) laid out as run directories:
//!
//! ```text
//! RUN/
//!   run.json               {"kind": "tilt", "task": ..., "stages": [...]}
//!   config.toml            everything as resolved, with the [tilt] section
//!   status.json            {"status": "running" | "interrupted" | "complete", "stage": ..., "stages": [...]}
//!   timing.json            {"wall_s": {STAGE: seconds of training, ...}}
//!   policy.safetensors     the last stage's policy (a copy)
//!   policy.json
//!   stage1-bc/             step 1: the expert's demonstrations cloned into the actor
//!     config.toml status.json policy.* metrics.csv (epoch, loss) demonstrations.json
//!   stage2-polish/         step 2: TD3 from the cloned actor, fresh critics, empty buffer
//!   stage3-transfer/       step 3: the whole learner and its buffer on the transfer target
//!   td3-scratch/           stages = "none": TD3 from a random actor
//! ```
//!
//! Stages 2, 3 and the scratch run are ordinary runs (checkpoints, metrics.csv,
//! evaluations.csv; `uav train --resume STAGE_DIR` works on them alone). Resuming the
//! whole run skips the complete stages, resumes an interrupted one and starts the rest.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use uav_rl::policy::{POLICY_FORMAT_VERSION, Policy, PolicyHead, PolicyMeta, save_policy};
use uav_rl::task::Task;
use uav_rl::tasks::registry::{self, TaskVisitor};
use uav_rl::tilt::{self, Stage};
use uav_rl::trainer::TrainState;
use uav_rl::{Env, checkpoint};

use super::single::{self, loop_rng};
use super::{Control, TrainSummary};
use crate::config::{self, RunConfig};
use crate::error::{Context, Result, RunError};
use crate::rundir::{self, RunKind};

/// Starts the TILT run of `config` (which has a `[tilt]` section) in the prepared `dir`.
pub fn start(dir: &Path, config: &RunConfig, control: &Control) -> Result<TrainSummary> {
    let plan = config.tilt.clone().unwrap_or_default();
    let stages = plan.stages().iter().map(|s| s.dir().to_string()).collect();
    rundir::write_kind(dir, &RunKind::Tilt { task: config.task.clone(), stages })?;
    crate::error::write(&dir.join("config.toml"), config.to_toml())?;
    run_stages(dir, config, control)
}

/// Continues the TILT run in `dir`.
pub fn resume(dir: &Path, control: &Control) -> Result<TrainSummary> {
    let config = config::load_resolved(&dir.join("config.toml"))?;
    run_stages(dir, &config, control)
}

fn run_stages(dir: &Path, config: &RunConfig, control: &Control) -> Result<TrainSummary> {
    struct Stages<'a>(&'a Path, &'a RunConfig, &'a Control);
    impl TaskVisitor for Stages<'_> {
        type Output = Result<TrainSummary>;
        fn visit<T: Task>(self) -> Self::Output {
            stages::<T>(self.0, self.1, self.2)
        }
    }
    registry::visit(&config.task, Stages(dir, config, control))?
}

/// The run config stage `stage` of `top` trains with.
pub fn stage_config<T: Task>(top: &RunConfig, stage: Stage) -> Result<RunConfig> {
    let setup = tilt::stage_setup::<T>(&top.setup::<T>()?, stage).map_err(|e| RunError::from(e).as_usage())?;
    Ok(RunConfig::from_setup::<T>(setup, top.seed, &top.preset, top.log.clone()))
}

fn write_status(dir: &Path, status: &str, stage: Stage, stages: &[&str]) -> Result<()> {
    rundir::write_status(dir, serde_json::json!({ "status": status, "stage": stage.dir(), "stages": stages }))
}

/// `timing.json`: each trained stage's wall time (s), kept across resumptions (a stage
/// trained in parts sums them). Apart from the recordings it is the one file two runs of
/// the same seed do not share byte for byte.
pub const TIMING_FILE: &str = "timing.json";

/// What `timing.json` holds.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct StageTimes {
    /// Seconds of training, by stage directory.
    pub wall_s: std::collections::BTreeMap<String, f64>,
}

impl StageTimes {
    /// The times recorded in `dir` (none when it has no readable `timing.json`).
    pub fn read(dir: &Path) -> Self {
        std::fs::read(dir.join(TIMING_FILE)).ok().and_then(|b| serde_json::from_slice(&b).ok()).unwrap_or_default()
    }

    fn write(&self, dir: &Path) -> Result<()> {
        uav_rl::policy::write_atomic(&dir.join(TIMING_FILE), &serde_json::to_vec_pretty(self)?)?;
        Ok(())
    }

    fn add(&mut self, stage: Stage, secs: f64) {
        *self.wall_s.entry(stage.dir().into()).or_insert(0.0) += secs;
    }
}

fn stages<T: Task>(dir: &Path, config: &RunConfig, control: &Control) -> Result<TrainSummary> {
    let t0 = Instant::now();
    let plan = config.tilt.clone().unwrap_or_default();
    let stages = plan.stages();
    let names: Vec<&str> = stages.iter().map(|s| s.dir()).collect();
    let (mut steps, mut last_eval, mut parts) = (0, None, Vec::new());
    let mut times = StageTimes::read(dir);
    for (i, &stage) in stages.iter().enumerate() {
        let sdir = dir.join(stage.dir());
        let scfg = stage_config::<T>(config, stage)?;
        let text = scfg.to_toml();
        write_status(dir, "running", stage, &names)?;
        if rundir::is_complete_with(&sdir, &text) {
            continue;
        }
        control.progress.note(&format!("{}: stage {} of {}: {}", T::NAME, i + 1, stages.len(), stage.dir()));
        if stage == Stage::Clone || !rundir::is_resumable_with(&sdir, &text) {
            times.wall_s.remove(stage.dir());
        }
        let summary = if stage == Stage::Clone {
            let t = Instant::now();
            rundir::prepare(&sdir, true)?;
            crate::error::write(&sdir.join("config.toml"), &text)?;
            clone_stage::<T>(&sdir, &scfg, &plan)?;
            times.add(stage, t.elapsed().as_secs_f64());
            times.write(dir)?;
            None
        } else if rundir::is_resumable_with(&sdir, &text) {
            Some(single::resume(&sdir, control)?)
        } else {
            rundir::prepare(&sdir, true)?;
            rundir::write_kind(&sdir, &RunKind::Single { task: T::NAME.into() })?;
            crate::error::write(&sdir.join("config.toml"), &text)?;
            let state = match stage {
                Stage::Polish => polish_state::<T>(&dir.join(Stage::Clone.dir()), &scfg, &plan)?,
                Stage::Transfer => transfer_state::<T>(&dir.join(Stage::Polish.dir()), &scfg, &plan)?,
                Stage::Scratch | Stage::Clone => single::fresh_state::<T>(&scfg)?,
            };
            Some(single::run_loop(&sdir, &scfg, state, control, false)?)
        };
        if let Some(s) = summary {
            steps += s.steps;
            last_eval = s.final_mean_return.or(last_eval);
            let complete = s.complete;
            times.add(stage, s.wall_s);
            times.write(dir)?;
            parts.push((stage.dir().to_string(), s));
            if !complete {
                write_status(dir, "interrupted", stage, &names)?;
                return Ok(TrainSummary {
                    run_dir: dir.to_path_buf(),
                    complete: false,
                    steps,
                    final_mean_return: last_eval,
                    wall_s: t0.elapsed().as_secs_f64(),
                    parts,
                });
            }
        }
    }
    let last = stages[stages.len() - 1];
    for ext in ["safetensors", "json"] {
        let from = dir.join(last.dir()).join(format!("policy.{ext}"));
        std::fs::copy(&from, dir.join(format!("policy.{ext}")))
            .with_context(|| format!("cannot copy the policy {}", from.display()))?;
    }
    write_status(dir, "complete", last, &names)?;
    Ok(TrainSummary {
        run_dir: dir.to_path_buf(),
        complete: true,
        steps,
        final_mean_return: last_eval,
        wall_s: t0.elapsed().as_secs_f64(),
        parts,
    })
}

/// Step 1: records the expert, clones it, writes the stage (its policy, the loss per epoch
/// in `metrics.csv`, what it learned from in `demonstrations.json`).
fn clone_stage<T: Task>(dir: &Path, c: &RunConfig, plan: &tilt::TiltConfig) -> Result<()> {
    let setup = c.setup::<T>()?;
    let cloned = tilt::clone_expert::<T>(&setup, plan, c.seed).map_err(|e| RunError::from(e).as_usage())?;
    let mut csv = String::from("epoch,loss\n");
    for (epoch, loss) in cloned.losses.iter().enumerate() {
        writeln!(csv, "{epoch},{loss}")?;
    }
    uav_rl::policy::write_atomic(&dir.join("metrics.csv"), csv.as_bytes())?;
    let mut demos = serde_json::Map::new();
    demos.insert("episodes".into(), cloned.episodes.into());
    demos.insert("pairs".into(), cloned.pairs.into());
    for (class, n) in &cloned.expert_classes {
        demos.insert(format!("expert_{class}"), (*n).into());
    }
    demos.insert("demo_noise".into(), plan.demo_noise.into());
    let demos = serde_json::to_vec_pretty(&serde_json::Value::Object(demos))?;
    uav_rl::policy::write_atomic(&dir.join("demonstrations.json"), &demos)?;
    let env = T::build(&setup.task, c.seed)?;
    let (action_low, action_high) = env.physical_action_bounds();
    let meta = PolicyMeta {
        format_version: POLICY_FORMAT_VERSION,
        task: c.task.clone(),
        algorithm: c.algo.clone(),
        seed: c.seed,
        obs_dim: cloned.actor.inputs(),
        action_dim: cloned.actor.outputs(),
        layers: cloned.actor.layers().to_vec(),
        head: PolicyHead::Deterministic,
        action_low,
        action_high,
        config: serde_json::to_value(c).unwrap_or(serde_json::Value::Null),
        weights_digest: None,
    };
    save_policy(&dir.join("policy"), &cloned.actor, &meta)?;
    rundir::write_status(dir, serde_json::json!({ "status": "complete", "step": 0 }))
}

fn polish_state<T: Task>(bc_dir: &Path, c: &RunConfig, plan: &tilt::TiltConfig) -> Result<TrainState<T::Env>> {
    let actor = Policy::load(bc_dir).map_err(|e| RunError::from(e).as_usage())?.network().clone();
    let setup = c.setup::<T>()?;
    Ok(tilt::polish_state::<T>(actor, &setup, plan, c.seed, loop_rng(c.seed))?)
}

fn transfer_state<T: Task>(polish_dir: &Path, c: &RunConfig, plan: &tilt::TiltConfig) -> Result<TrainState<T::Env>> {
    let ckpt = rundir::latest_checkpoint(polish_dir).context("the polished stage has no final checkpoint")?;
    let polished: TrainState<T::Env> = checkpoint::load(&ckpt)?;
    let setup = c.setup::<T>()?;
    let rng = loop_rng(c.seed ^ 0x2545_f491_4f6c_dd1d);
    Ok(tilt::transfer_state::<T>(polished, &setup, plan.transfer_keep_buffer, c.seed, rng)?)
}
