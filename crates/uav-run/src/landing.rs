//! The landing task (section 4.3) on the command line: TILT training (Algorithm 5), the
//! landing evaluation of Fig. 4.27, and `uav reproduce fig-4.28`.
//!
//! `uav train landing --tilt STAGES` writes
//!
//! ```text
//! RUN/
//!   config.toml            everything as resolved, with the [tilt] section
//!   status.json            {"status": "running" | "interrupted" | "complete", "stage": ..., "stages": [...]}
//!   policy.safetensors     the last stage's policy (a copy)
//!   policy.json
//!   stage1-bc/             step 1: PID demonstrations cloned into the actor
//!     config.toml status.json policy.* metrics.csv (epoch, loss) demonstrations.json
//!   stage2-polish/         step 2: TD3 from the cloned actor, fresh critics, empty buffer (sim)
//!   stage3-transfer/       step 3: all networks copied, empty buffer, the "real" model
//!   td3-scratch/           --tilt none: TD3 from a random actor (sim)
//! ```
//!
//! Stages 2, 3 and the scratch run are ordinary runs (checkpoints, metrics.csv,
//! evaluations.csv, `uav train --resume STAGE_DIR` works on them alone); `uav train --resume
//! RUN` skips the complete stages, resumes an interrupted one and starts the rest.
//!
//! Choices the thesis leaves open, and why:
//!
//! - Demonstrations: `demo_episodes` expert episodes on the sim model with both platform
//!   motions. The executed action is the expert's plus Gaussian noise (`demo_noise`), the
//!   recorded label the expert's clean action (DART-style), so the clone also sees how the
//!   expert recovers from small errors it would otherwise never make.
//! - The behaviour-cloning loss is the mean squared error between the actor's and the
//!   expert's actions. Algorithm 5 prints `E[(Q(s, a) − y)²]`, a critic's TD loss with no
//!   target defined for imitation; the text ("learning the PID controller's policy with
//!   supervised learning") says the policy regresses on the demonstrated actions.
//! - Polishing starts with no random-action warm-up (`learning_starts = 0`: the cloned actor
//!   explores with Gaussian noise from the first step). Before its first update the fresh
//!   critics are fitted to the cloned actor (`warmup_updates` critic-only updates on
//!   `warmup_episodes` of its own noisy flights, a buffer that is then discarded), so that
//!   the first actor updates follow a critic that has seen the task rather than a random
//!   one, which would undo the cloning in a few hundred updates. The replay buffer TD3
//!   trains from starts empty, as Algorithm 5 says.
//! - Polishing and transfer use TD3 with the actor regulariser of TD3+BC (Fujimoto and Gu,
//!   2021; `td3.bc_weight`, here `tilt.bc_weight` = 0.02): the actor also regresses on the
//!   replayed actions. With plain TD3 (or TD3+BC's own α = 2.5) the cloned actor collapsed
//!   within 3,000 steps whatever its learning rate (1e-3 to 1e-5): the fresh critics'
//!   action gradients pointed out of the narrow band of good commands. Exploration noise
//!   is σ = 0.05 (see [`preset`]). TD3 from scratch stays plain TD3.
//! - Transfer: actor, critics, targets and optimiser states are carried over; the buffer is
//!   emptied; the budget is the thesis's: 170 episodes (its 173 selected trials) and about
//!   50,000 updates. On the "real" model the polished policy's episodes last about 16
//!   decisions (it comes down too fast), so 18 updates per step give about 50,000; longer
//!   episodes would give more (a run's `stage3-transfer/metrics.csv` has the steps).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Context, Result};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use uav_rl::agent::Agent;
use uav_rl::algo::{Bc, BcConfig, Td3};
use uav_rl::nn::{Activation, Mlp};
use uav_rl::noise::{Noise, NoiseConfig};
use uav_rl::policy::{POLICY_FORMAT_VERSION, Policy, PolicyHead, PolicyMeta, save_policy};
use uav_rl::replay::{Batch, Memory, MemoryConfig};
use uav_rl::tasks::landing::{ExpertConfig, LandingClass, ModelKind, MotionChoice, PidExpert};
use uav_rl::tasks::{Landing, LandingConfig};
use uav_rl::trainer::{TrainConfig, TrainState};
use uav_rl::{Env, ResetOptions};

use crate::config::{self, Overrides, RunConfig};
use crate::error::RunError;
use crate::plot::{BarGroup, BarPanel};
use crate::run::{self, TrainOptions, TrainSummary};
use crate::sinks::Recorder;

/// What `--tilt` accepts.
pub const TILT_NAMES: [&str; 4] = ["none", "bc", "bc+td3", "bc+td3+transfer"];

/// TILT's settings (Algorithm 5), the `[tilt]` section of a landing run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TiltConfig {
    /// The stages: none (TD3 from scratch), bc, bc+td3 or bc+td3+transfer (the default,
    /// the thesis's method).
    pub stages: String,
    /// Expert episodes recorded for cloning. Default 200.
    pub demo_episodes: u32,
    /// Standard deviation of the noise added to the executed expert action (normalised
    /// units). Default 0.1.
    pub demo_noise: f64,
    /// Behaviour cloning: learning rate 1e-3 (the thesis's), batch 64, 100 epochs; the
    /// actor's shape is `td3.actor_hidden` (`bc.hidden` is not used).
    pub bc: BcConfig,
    /// Episodes of the cloned actor's flights the fresh critics are fitted on. Default 20.
    pub warmup_episodes: u32,
    /// Critic-only updates before polishing. Default 5,000.
    pub warmup_updates: u32,
    /// TD3+BC's α for the polishing and transfer stages (`td3.bc_weight` there; TD3 from
    /// scratch keeps plain TD3). Default 0.02: with plain TD3 (α = 0) or TD3+BC's own 2.5
    /// the cloned actor collapsed within 3,000 steps (every landing failed); 0.1 lost 8
    /// of 99 centre landings in 20,000 steps, 0.02 kept them.
    pub bc_weight: f32,
    /// TD3+BC's α in the transfer stage. Default 0.02.
    pub transfer_bc_weight: f32,
    /// The transfer stage's training loop on the "real" model.
    pub transfer: TrainConfig,
}

impl Default for TiltConfig {
    fn default() -> Self {
        Self {
            stages: "bc+td3+transfer".into(),
            demo_episodes: 200,
            demo_noise: 0.1,
            bc: BcConfig { hidden: vec![32, 32, 32], lr: 1e-3, batch_size: 64, epochs: 100 },
            warmup_episodes: 20,
            warmup_updates: 5_000,
            bc_weight: 0.02,
            transfer_bc_weight: 0.02,
            transfer: TrainConfig {
                total_steps: 10_000_000,
                max_episodes: 170,
                learning_starts: 0,
                train_freq: 1,
                gradient_steps: 18,
                batch_size: 64,
                buffer_size: 100_000,
                memory: MemoryConfig::Uniform,
                noise: NoiseConfig::Gaussian { sigma: 0.05 },
                eval_every: 0,
                eval_episodes: 10,
                eval_seed: 1_000_000_000,
                checkpoint_every: 5_000,
            },
        }
    }
}

/// The stage directories of a TILT mode, in order.
fn stage_names(stages: &str) -> Vec<&'static str> {
    match stages {
        "none" => vec!["td3-scratch"],
        "bc" => vec!["stage1-bc"],
        "bc+td3" => vec!["stage1-bc", "stage2-polish"],
        _ => vec!["stage1-bc", "stage2-polish", "stage3-transfer"],
    }
}

/// The landing preset: TD3 with the thesis's networks (3 × 32, lr 1e-3, gamma 0.98, tau
/// 0.003). Not given by the thesis: 100,000 simulated steps for the sim TD3 stage (about
/// 1,000 episodes; the thesis's 10,000 episodes do not fit minutes on one core), batch 64,
/// Gaussian exploration sigma 0.05 (the thesis: "good control signal always lies in a
/// narrow range"; with 0.1 the cloned actor's first noisy flights already ended in faster,
/// off-centre touchdowns), 1,000 random steps before TD3 from scratch learns.
pub fn preset(c: &mut RunConfig) {
    c.train = TrainConfig {
        total_steps: 100_000,
        max_episodes: 0,
        learning_starts: 1_000,
        train_freq: 1,
        gradient_steps: 1,
        batch_size: 64,
        buffer_size: 200_000,
        memory: MemoryConfig::Uniform,
        noise: NoiseConfig::Gaussian { sigma: 0.05 },
        eval_every: 20_000,
        eval_episodes: 10,
        eval_seed: 1_000_000_000,
        checkpoint_every: 20_000,
    };
    c.td3 = Some(uav_rl::algo::Td3Config::default());
    c.landing = Some(LandingConfig::default());
    c.tilt = Some(TiltConfig::default());
}

/// Checks the landing sections of any run config: a landing run needs `[landing]`, other
/// tasks take neither `[landing]` nor `[tilt]`.
pub fn check_config(c: &RunConfig, source: &dyn Fn(&str) -> String) -> Result<(), RunError> {
    if c.task != "landing" {
        for (name, present) in [("landing", c.landing.is_some()), ("tilt", c.tilt.is_some())] {
            if present {
                return Err(RunError::usage(format!(
                    "{}: section [{name}] does not apply to task '{}'",
                    source(name),
                    c.task
                )));
            }
        }
        return Ok(());
    }
    let env = c.landing.as_ref().ok_or_else(|| RunError::usage("missing section [landing]"))?;
    env.validate().map_err(|e| RunError::usage(format!("{}: [landing] {e}", source("landing"))))?;
    if let Some(t) = &c.tilt {
        if !TILT_NAMES.contains(&t.stages.as_str()) {
            return Err(RunError::usage(format!(
                "{}: invalid value for 'tilt.stages': '{}' (accepted: {})",
                source("tilt.stages"),
                t.stages,
                TILT_NAMES.join(", ")
            )));
        }
        t.transfer.validate().map_err(|e| RunError::usage(format!("{}: [tilt.transfer] {e}", source("tilt"))))?;
        if t.demo_episodes == 0 || t.bc.epochs == 0 || t.bc.batch_size == 0 {
            return Err(RunError::usage(format!(
                "{}: tilt.demo_episodes, tilt.bc.epochs and tilt.bc.batch_size must be >= 1",
                source("tilt")
            )));
        }
        if !(t.demo_noise.is_finite() && t.demo_noise >= 0.0) {
            return Err(RunError::usage(format!(
                "{}: invalid value for 'tilt.demo_noise': {} (accepted: a number >= 0)",
                source("tilt.demo_noise"),
                t.demo_noise
            )));
        }
    }
    if c.train.memory.name() != "uniform" {
        return Err(RunError::usage(format!(
            "{}: buffer '{}' cannot be used on landing (accepted: uniform)",
            source("train.memory"),
            c.train.memory.name()
        )));
    }
    Ok(())
}

/// Whether `dir` is the top of a TILT run (its config has a `[tilt]` section).
pub fn is_tilt_run(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("config.toml"))
        .map(|t| t.contains("task = \"landing\"") && t.contains("[tilt]"))
        .unwrap_or(false)
}

/// Whether `dir` holds a landing run (a TILT top or one of its stages).
pub fn is_landing_run(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("config.toml")).map(|t| t.contains("task = \"landing\"")).unwrap_or(false)
}

/// `uav train landing`: resolves the config (with `--tilt` when given) and trains every
/// stage into a new run directory.
pub fn train(overrides: &Overrides, tilt: Option<&str>, opts: &TrainOptions) -> Result<TrainSummary> {
    let mut o = overrides.clone();
    if let Some(t) = tilt {
        if !TILT_NAMES.contains(&t) {
            return Err(RunError::usage(format!(
                "invalid value '{t}' for '--tilt' (accepted: {})",
                TILT_NAMES.join(", ")
            )));
        }
        o.sets.insert(0, format!("tilt.stages=\"{t}\""));
    }
    let config = config::resolve("landing", &o)?;
    let dir = opts.out.clone().unwrap_or_else(|| run::default_run_dir(&config));
    run::prepare_dir(&dir, opts.force)?;
    std::fs::remove_dir(dir.join("checkpoints")).ok();
    std::fs::write(dir.join("config.toml"), config::to_toml(&config))
        .with_context(|| format!("cannot write {}", dir.join("config.toml").display()))?;
    train_stages(&dir, &config, &opts.control)
}

/// Continues the TILT run in `dir`: complete stages are kept, an interrupted one resumes,
/// the rest start.
pub fn resume(dir: &Path, control: &run::Control) -> Result<TrainSummary> {
    let config = config::load_resolved(&dir.join("config.toml"))?;
    train_stages(dir, &config, control)
}

fn write_status(dir: &Path, status: &str, stage: &str, stages: &[&str]) -> Result<()> {
    let json = serde_json::json!({ "status": status, "stage": stage, "stages": stages });
    uav_rl::policy::write_atomic(&dir.join("status.json"), json.to_string().as_bytes())?;
    Ok(())
}

fn stage_status(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("status.json")).unwrap_or_default()
}

/// The config a stage runs with (written to its own `config.toml`).
fn stage_config(top: &RunConfig, stage: &str) -> RunConfig {
    let mut c = top.clone();
    let tilt = c.tilt.take().unwrap_or_default();
    if let Some(t) = c.td3.as_mut() {
        match stage {
            "stage2-polish" => t.bc_weight = tilt.bc_weight,
            "stage3-transfer" => t.bc_weight = tilt.transfer_bc_weight,
            _ => {}
        }
    }
    match stage {
        "stage2-polish" => c.train.learning_starts = 0,
        "stage3-transfer" => {
            c.train = tilt.transfer.clone();
            if let Some(l) = c.landing.as_mut() {
                l.model = ModelKind::Real;
            }
        }
        _ => {}
    }
    c
}

fn train_stages(dir: &Path, config: &RunConfig, control: &run::Control) -> Result<TrainSummary> {
    let t0 = Instant::now();
    let tilt = config.tilt.clone().unwrap_or_default();
    let stages = stage_names(&tilt.stages);
    let mut steps = 0;
    let mut last_eval = None;
    for (i, stage) in stages.iter().enumerate() {
        let sdir = dir.join(stage);
        let scfg = stage_config(config, stage);
        let text = config::to_toml(&scfg);
        write_status(dir, "running", stage, &stages)?;
        if run::is_complete_with(&sdir, &text) {
            continue;
        }
        control.progress.note(&format!("landing: stage {} of {}: {stage}", i + 1, stages.len()));
        let resumable = sdir.join("checkpoints").join("latest").is_file()
            && std::fs::read_to_string(sdir.join("config.toml")).map(|t| t == text).unwrap_or(false);
        let summary = if *stage == "stage1-bc" {
            run::prepare_dir(&sdir, true)?;
            std::fs::write(sdir.join("config.toml"), &text)?;
            clone_expert(&sdir, &scfg, &tilt)?;
            None
        } else if resumable {
            Some(run::resume(&sdir, control)?)
        } else {
            run::prepare_dir(&sdir, true)?;
            std::fs::write(sdir.join("config.toml"), &text)?;
            let state = match *stage {
                "stage2-polish" => polish_state(&dir.join("stage1-bc"), &scfg, &tilt)?,
                "stage3-transfer" => transfer_state(&dir.join("stage2-polish"), &scfg)?,
                _ => scratch_state(&scfg)?,
            };
            Some(run::run_loop(&sdir, &scfg, state, control, false)?)
        };
        if let Some(s) = summary {
            steps += s.steps;
            last_eval = s.final_mean_return.or(last_eval);
            if !s.complete {
                write_status(dir, "interrupted", stage, &stages)?;
                return Ok(TrainSummary {
                    run_dir: dir.to_path_buf(),
                    complete: false,
                    steps,
                    final_mean_return: last_eval,
                    wall_s: t0.elapsed().as_secs_f64(),
                });
            }
        }
    }
    let last = dir.join(stages[stages.len() - 1]);
    for ext in ["safetensors", "json"] {
        std::fs::copy(last.join(format!("policy.{ext}")), dir.join(format!("policy.{ext}")))
            .with_context(|| format!("cannot copy the policy of {}", last.display()))?;
    }
    write_status(dir, "complete", stages[stages.len() - 1], &stages)?;
    Ok(TrainSummary {
        run_dir: dir.to_path_buf(),
        complete: true,
        steps,
        final_mean_return: last_eval,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// The environment of a landing run's config, with `scenario` (a platform motion:
/// shuttle, circle or both) applied when given.
pub fn env_for_run(c: &RunConfig, seed: u64, scenario: Option<&str>) -> Result<Landing> {
    let mut cfg = c.landing.clone().unwrap_or_default();
    if let Some(name) = scenario {
        cfg.motion = MotionChoice::by_name(name).map_err(|e| RunError::usage(format!("--scenario: {e}")))?;
    }
    Landing::new(cfg, seed).map_err(|e| RunError::usage(format!("[landing] {e}")))
}

fn landing_env(c: &RunConfig, seed: u64) -> Result<Landing> {
    Landing::new(c.landing.clone().unwrap_or_default(), seed).map_err(|e| RunError::usage(format!("[landing] {e}")))
}

fn policy_meta(c: &RunConfig, actor: &Mlp, env: &Landing) -> PolicyMeta {
    let (action_low, action_high) = env.physical_action_bounds();
    PolicyMeta {
        format_version: POLICY_FORMAT_VERSION,
        task: c.task.clone(),
        algorithm: c.algo.clone(),
        seed: c.seed,
        obs_dim: actor.inputs(),
        action_dim: actor.outputs(),
        layers: actor.layers().to_vec(),
        head: PolicyHead::Deterministic,
        action_low,
        action_high,
        config: serde_json::to_value(c).unwrap_or(serde_json::Value::Null),
    }
}

/// Step 1: record the expert, clone it, write the stage.
fn clone_expert(dir: &Path, c: &RunConfig, tilt: &TiltConfig) -> Result<()> {
    let mut env = landing_env(c, c.seed)?;
    let env_cfg = env.config().clone();
    let mut expert = PidExpert::new(ExpertConfig::default(), &env_cfg);
    let mut rng = ChaCha8Rng::seed_from_u64(c.seed ^ 0xb7e1_5162_8aed_2a6b);
    let (mut obs, mut next) = (vec![0.0f32; 9], vec![0.0f32; 9]);
    let (mut states, mut actions) = (Vec::new(), Vec::new());
    let mut label = [0.0f32; 3];
    let mut noise = Noise::new(NoiseConfig::Gaussian { sigma: tilt.demo_noise as f32 }, 3);
    let mut classes = [0u32; 3];
    for ep in 0..tilt.demo_episodes {
        env.reset(if ep == 0 { Some(c.seed) } else { None }, &ResetOptions::default(), &mut obs)?;
        expert.reset();
        loop {
            expert.act(&obs, &mut label);
            states.extend_from_slice(&obs);
            actions.extend_from_slice(&label);
            let mut exec = label;
            noise.perturb(&mut exec, &mut rng);
            let out = env.step(&exec, &mut next);
            std::mem::swap(&mut obs, &mut next);
            if out.done() {
                break;
            }
        }
        classes[env.episode_info().metrics[0] as usize] += 1;
    }
    let td3 = c.td3.clone().unwrap_or_default();
    let bc_cfg = BcConfig { hidden: td3.actor_hidden.clone(), epochs: 1, ..tilt.bc.clone() };
    let mut init_rng = ChaCha8Rng::seed_from_u64(c.seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut sizes = vec![9];
    sizes.extend_from_slice(&td3.actor_hidden);
    sizes.push(3);
    let actor = Mlp::new(&sizes, Activation::Relu, Activation::Tanh, &mut init_rng);
    let mut bc = Bc::from_actor(bc_cfg, actor);
    let mut csv = String::from("epoch,loss\n");
    for epoch in 0..tilt.bc.epochs {
        let loss = bc.fit(&states, &actions, &mut rng);
        writeln!(csv, "{epoch},{loss}").expect("writing to a string");
    }
    uav_rl::policy::write_atomic(&dir.join("metrics.csv"), csv.as_bytes())?;
    let demos = serde_json::json!({
        "episodes": tilt.demo_episodes,
        "pairs": states.len() / 9,
        "expert_centre": classes[0],
        "expert_platform": classes[1],
        "expert_failure": classes[2],
        "demo_noise": tilt.demo_noise,
    });
    uav_rl::policy::write_atomic(&dir.join("demonstrations.json"), serde_json::to_vec_pretty(&demos)?.as_slice())?;
    save_policy(&dir.join("policy"), &bc.actor, &policy_meta(c, &bc.actor, &env))?;
    let json = serde_json::json!({ "status": "complete", "step": 0 });
    uav_rl::policy::write_atomic(&dir.join("status.json"), json.to_string().as_bytes())?;
    Ok(())
}

/// Step 2's start: the cloned actor, fresh critics fitted to it, an empty buffer.
fn polish_state(bc_dir: &Path, c: &RunConfig, tilt: &TiltConfig) -> Result<TrainState<Landing>> {
    let actor = Policy::load(bc_dir).map_err(|e| RunError::usage(e.to_string()))?.network().clone();
    let mut rng = run::loop_rng(c.seed);
    let mut td3 = Td3::with_actor(c.td3.clone().unwrap_or_default(), actor, &mut rng);
    let mut env = landing_env(c, c.seed ^ 0x5851_f42d_4c95_7f2d)?;
    let mut buffer = Memory::new(&MemoryConfig::Uniform, 9, 3, c.train.buffer_size, &[])?;
    let mut noise = Noise::new(c.train.noise, 3);
    let (mut obs, mut next, mut action) = (vec![0.0f32; 9], vec![0.0f32; 9], vec![0.0f32; 3]);
    for ep in 0..tilt.warmup_episodes {
        env.reset(
            if ep == 0 { Some(c.seed ^ 0x5851_f42d_4c95_7f2d) } else { None },
            &ResetOptions::default(),
            &mut obs,
        )?;
        loop {
            td3.act(&obs, &mut action);
            noise.perturb(&mut action, &mut rng);
            let out = env.step(&action, &mut next);
            buffer.push(&obs, &action, out.reward as f32, &next, out.terminated);
            std::mem::swap(&mut obs, &mut next);
            if out.done() {
                noise.reset();
                break;
            }
        }
    }
    let mut batch = Batch::default();
    for _ in 0..tilt.warmup_updates {
        buffer.sample(c.train.batch_size, &mut rng, &mut batch);
        td3.update_critics(&batch, &mut rng);
    }
    let env = landing_env(c, c.seed)?;
    TrainState::new(Agent::Td3(Box::new(td3)), env, &c.train, c.seed, rng).map_err(|e| RunError::usage(e.to_string()))
}

/// Step 3's start: the whole learner of step 2 on the "real" model, an empty buffer.
fn transfer_state(polish_dir: &Path, c: &RunConfig) -> Result<TrainState<Landing>> {
    let name = std::fs::read_to_string(polish_dir.join("checkpoints").join("latest"))
        .with_context(|| format!("{}: no final checkpoint", polish_dir.display()))?;
    let mut sim: TrainState<Landing> = uav_rl::checkpoint::load(&polish_dir.join("checkpoints").join(name.trim()))?;
    if let (Agent::Td3(t), Some(cfg)) = (&mut sim.agent, c.td3.as_ref()) {
        t.config.bc_weight = cfg.bc_weight;
    }
    let rng = run::loop_rng(c.seed ^ 0x2545_f491_4f6c_dd1d);
    let env = landing_env(c, c.seed)?;
    TrainState::new(sim.agent, env, &c.train, c.seed, rng).map_err(|e| RunError::usage(e.to_string()))
}

/// TD3 from a random actor.
fn scratch_state(c: &RunConfig) -> Result<TrainState<Landing>> {
    let mut rng = run::loop_rng(c.seed);
    let td3 = Td3::new(c.td3.clone().unwrap_or_default(), 9, 3, &mut rng);
    let env = landing_env(c, c.seed)?;
    TrainState::new(Agent::Td3(Box::new(td3)), env, &c.train, c.seed, rng).map_err(|e| RunError::usage(e.to_string()))
}

/// Landing counts of a batch of trials (Fig. 4.27's classes).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LandingEval {
    /// Who flew: pid, a run's stage, a directory.
    pub controller: String,
    /// sim or real.
    pub model: String,
    /// shuttle, circle or both.
    pub platform: String,
    /// Trials flown.
    pub trials: u32,
    /// Centre landings.
    pub centre: u32,
    /// Platform landings.
    pub platform_landings: u32,
    /// Failures.
    pub failure: u32,
    /// Mean horizontal error at touchdown over the landings on the deck (m).
    pub mean_horizontal_error_m: f64,
    /// Mean sink rate at touchdown over the landings on the deck (m/s).
    pub mean_sink_m_s: f64,
    /// Mean return.
    pub mean_return: f64,
}

impl LandingEval {
    /// Centre plus platform landings over the trials.
    pub fn success_rate(&self) -> f64 {
        f64::from(self.centre + self.platform_landings) / f64::from(self.trials.max(1))
    }
}

/// Parses `--platform`.
pub fn parse_platform(name: &str) -> Result<MotionChoice, RunError> {
    MotionChoice::by_name(name).map_err(|_| {
        RunError::usage(format!(
            "invalid value '{name}' for '--platform' (accepted: {})",
            MotionChoice::NAMES.join(", ")
        ))
    })
}

/// Parses `--model`.
pub fn parse_model(name: &str) -> Result<ModelKind, RunError> {
    ModelKind::by_name(name).map_err(|_| {
        RunError::usage(format!("invalid value '{name}' for '--model' (accepted: {})", ModelKind::NAMES.join(", ")))
    })
}

/// Flies `trials` episodes (seeds `seed + i`) of `cfg` with `motion` and `model`, choosing
/// actions with `act(observation, action, first step of an episode)`; every step goes to
/// `rec`'s sinks (`Recorder::none()` for none).
#[allow(clippy::too_many_arguments)]
pub fn fly_trials(
    controller: &str,
    cfg: &LandingConfig,
    motion: MotionChoice,
    model: ModelKind,
    trials: u32,
    seed: u64,
    mut act: impl FnMut(&[f32], &mut [f32], bool),
    rec: &mut Recorder,
) -> Result<LandingEval> {
    let cfg = LandingConfig { motion, model, ..cfg.clone() };
    let mut env = Landing::new(cfg, seed).map_err(|e| RunError::usage(format!("[landing] {e}")))?;
    let names = env.episode_metric_names();
    let (mut obs, mut action) = ([0.0f32; 9], [0.0f32; 3]);
    let mut counts = [0u32; 3];
    let (mut err, mut sink, mut landed, mut ret) = (0.0, 0.0, 0u32, 0.0);
    let mut step = 0u64;
    let progress = crate::progress::silent();
    let mut bar = crate::progress::Items::new(&progress, u64::from(trials), "trials");
    for i in 0..trials {
        env.reset(Some(seed + u64::from(i)), &ResetOptions::default(), &mut obs)?;
        rec.begin(&env, u64::from(i), step)?;
        let mut first = true;
        let mut episode_return = 0.0;
        loop {
            act(&obs, &mut action, first);
            first = false;
            let out = env.step(&action, &mut obs);
            step += 1;
            rec.step(&env, step)?;
            ret += out.reward;
            episode_return += out.reward;
            if out.done() {
                break;
            }
        }
        let info = env.episode_info();
        let mut values = vec![("return".to_string(), episode_return)];
        if let Some(s) = info.success {
            values.push(("success".into(), f64::from(u8::from(s))));
        }
        values.extend(names.iter().zip(&info.metrics).map(|(n, v)| (n.to_string(), *v)));
        rec.end(u64::from(i), step, &values)?;
        let m = info.metrics;
        bar.inc(&format!("{:?}", LandingClass::from_code(m[0])));
        let class = LandingClass::from_code(m[0]);
        counts[class.code() as usize] += 1;
        if class != LandingClass::Failure {
            err += m[3];
            sink += m[4];
            landed += 1;
        }
    }
    let name = |m: MotionChoice| match m {
        MotionChoice::Shuttle => "shuttle",
        MotionChoice::Circle => "circle",
        MotionChoice::Both => "both",
    };
    Ok(LandingEval {
        controller: controller.into(),
        model: if model == ModelKind::Real { "real".into() } else { "sim".into() },
        platform: name(motion).into(),
        trials,
        centre: counts[0],
        platform_landings: counts[1],
        failure: counts[2],
        mean_horizontal_error_m: if landed > 0 { err / f64::from(landed) } else { f64::NAN },
        mean_sink_m_s: if landed > 0 { sink / f64::from(landed) } else { f64::NAN },
        mean_return: ret / f64::from(trials.max(1)),
    })
}

/// Evaluates the policy in `dir` (a TILT run or one of its stages).
pub fn eval_dir(dir: &Path, motion: MotionChoice, model: ModelKind, trials: u32, seed: u64) -> Result<LandingEval> {
    let c = config::load_resolved(&dir.join("config.toml"))?;
    if c.task != "landing" {
        return Err(RunError::usage(format!(
            "--platform, --model and --trials apply only to landing runs; {} is a {} run",
            dir.display(),
            c.task
        )));
    }
    let mut policy = Policy::load(dir).map_err(|e| RunError::usage(e.to_string()))?;
    let cfg = c.landing.clone().unwrap_or_default();
    fly_trials(
        &dir.display().to_string(),
        &cfg,
        motion,
        model,
        trials,
        seed,
        |o, a, _| policy.act(o, a),
        &mut Recorder::none(),
    )
}

/// [`eval_dir`] with every step of every trial logged (MCAP, Rerun) into `out`, and the
/// first trial's trajectory and errors plotted there.
pub fn eval_dir_logged(
    dir: &Path,
    motion: MotionChoice,
    model: ModelKind,
    trials: u32,
    seed: u64,
    out: &Path,
) -> Result<LandingEval> {
    let c = config::load_resolved(&dir.join("config.toml"))?;
    if c.task != "landing" {
        return eval_dir(dir, motion, model, trials, seed);
    }
    std::fs::create_dir_all(out)
        .map_err(|e| RunError::usage(format!("cannot create the evaluation directory '{}': {e}", out.display())))?;
    let meta = crate::sinks::RunMeta {
        task: c.task.clone(),
        algo: c.algo.clone(),
        seed: c.seed,
        config_toml: config::to_toml(&c),
        kind: "eval".into(),
    };
    let mut rec = Recorder::open(out, "log", &c.log, &meta, 1, c.log.plots)?;
    let mut policy = Policy::load(dir).map_err(|e| RunError::usage(e.to_string()))?;
    let cfg = c.landing.clone().unwrap_or_default();
    let e = fly_trials(
        &dir.display().to_string(),
        &cfg,
        motion,
        model,
        trials,
        seed,
        |o, a, _| policy.act(o, a),
        &mut rec,
    )?;
    rec.finish()?;
    if let Some(trace) = &rec.trace {
        crate::run_plots::evaluation_plots(out, trace, &format!("landing, {} model", e.model))?;
    }
    uav_rl::policy::write_atomic(&out.join("summary.json"), serde_json::to_string_pretty(&e)?.as_bytes())?;
    Ok(e)
}

/// Evaluates the PID expert.
pub fn eval_expert(
    cfg: &LandingConfig,
    motion: MotionChoice,
    model: ModelKind,
    trials: u32,
    seed: u64,
) -> Result<LandingEval> {
    let mut expert = PidExpert::new(ExpertConfig::default(), cfg);
    let act = |o: &[f32], a: &mut [f32], first: bool| {
        if first {
            expert.reset();
        }
        expert.act(o, a)
    };
    fly_trials("pid", cfg, motion, model, trials, seed, act, &mut Recorder::none())
}

/// `uav eval RUN_DIR` for a landing run: prints the counts of each class.
/// Unless `no_log`, every step of every trial is logged into `out` (default
/// `RUN_DIR/eval/<platform>-<model>`), as `uav eval` does for the other tasks.
#[allow(clippy::too_many_arguments)]
pub fn eval_cli(
    dir: &Path,
    platform: Option<&str>,
    model: Option<&str>,
    trials: Option<i64>,
    seed: u64,
    json: bool,
    out: Option<&Path>,
    no_log: bool,
) -> Result<()> {
    let trials = match trials {
        Some(n) if (1..=1_000_000).contains(&n) => n as u32,
        Some(n) => {
            return Err(RunError::usage(format!(
                "invalid value '{n}' for '--trials' (accepted: an integer in 1..=1000000)"
            )));
        }
        None => 100,
    };
    let motion = parse_platform(platform.unwrap_or("both"))?;
    let model_kind = parse_model(model.unwrap_or("sim"))?;
    let e = if no_log {
        eval_dir(dir, motion, model_kind, trials, seed)?
    } else {
        let name = format!("{}-{}", platform.unwrap_or("both"), model.unwrap_or("sim"));
        let out = out.map(Path::to_path_buf).unwrap_or_else(|| dir.join("eval").join(name));
        eval_dir_logged(dir, motion, model_kind, trials, seed, &out)?
    };
    if json {
        println!("{}", serde_json::to_string(&e)?);
    } else {
        println!(
            "{} trials ({} platform, {} model, seeds {}..{}): centre {}, platform {}, failure {}",
            e.trials,
            e.platform,
            e.model,
            seed,
            seed + u64::from(trials),
            e.centre,
            e.platform_landings,
            e.failure
        );
        println!(
            "landing success {:.1} % (centre {:.1} %), mean horizontal error at touchdown {:.3} m, mean sink rate {:.3} m/s, mean return {:.2}",
            100.0 * e.success_rate(),
            100.0 * f64::from(e.centre) / f64::from(e.trials),
            e.mean_horizontal_error_m,
            e.mean_sink_m_s,
            e.mean_return
        );
    }
    Ok(())
}

/// What `uav reproduce fig-4.28` runs.
#[derive(Debug, Clone)]
pub struct ReproduceOptions {
    /// Seed of both trainings.
    pub seed: u64,
    /// Trials per evaluation (the thesis's 100).
    pub trials: u32,
    /// Where the runs, CSV, PNGs and summary.json go.
    pub out: PathBuf,
    /// Trainings at once.
    pub jobs: usize,
    /// `--set` overrides of both trainings.
    pub sets: Vec<String>,
    /// Progress and stopping.
    pub control: run::Control,
}

/// The whole comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Every evaluation.
    pub rows: Vec<LandingEval>,
    /// Wall time of each training (s; 0 when reused), by run.
    pub training_wall_s: Vec<(String, f64)>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// The thesis's findings, quoted.
    pub thesis: Vec<String>,
    /// Whether each finding holds in ours.
    pub findings: Vec<(String, bool)>,
}

/// The thesis's words on Figs. 4.28 and 4.29 (the figures' bar heights are not printed).
pub const THESIS_FINDINGS: [&str; 4] = [
    "Fig. 4.28 (simulation, 100 landings per stage): the PID controller, the imitating target, has a good performance",
    "Fig. 4.28: after imitation learning the trained algorithm performs very close to the PID controller",
    "Fig. 4.28: with polishing learning the algorithm has the highest landing success rate in simulation",
    "Fig. 4.29 (real flights, 10 trials): trained in simulation it performs poorly in real flights; after transfer learning the overall performance improved greatly",
];

fn train_or_reuse(dir: &Path, stages: &str, sets: &[String], seed: u64, control: &run::Control) -> Result<f64> {
    let mut all = vec![format!("tilt.stages=\"{stages}\"")];
    all.extend(sets.iter().cloned());
    let o = Overrides { seed: Some(seed), sets: all, ..Overrides::default() };
    let config = config::resolve("landing", &o)?;
    let text = config::to_toml(&config);
    let same = std::fs::read_to_string(dir.join("config.toml")).map(|t| t == text).unwrap_or(false);
    if same && stage_status(dir).contains("\"complete\"") {
        return Ok(0.0);
    }
    let t0 = Instant::now();
    if same {
        resume(dir, &control.quiet())?;
    } else {
        run::prepare_dir(dir, true)?;
        std::fs::remove_dir(dir.join("checkpoints")).ok();
        crate::error::write(&dir.join("config.toml"), &text)?;
        let s = train_stages(dir, &config, &control.quiet())?;
        if !s.complete {
            return Err(RunError::failed(format!(
                "{}: interrupted; run the reproduction again to continue",
                dir.display()
            )));
        }
    }
    Ok(t0.elapsed().as_secs_f64())
}

/// `uav reproduce fig-4.28`: TILT and TD3 from scratch trained once each, then PID, BC,
/// BC+TD3, the transferred policy and TD3 from scratch flown `trials` times on each model
/// and platform motion.
pub fn reproduce(o: &ReproduceOptions) -> Result<Report> {
    if o.trials == 0 {
        return Err(RunError::usage("invalid value '0' for '--trials' (accepted: an integer >= 1)"));
    }
    std::fs::create_dir_all(&o.out).with_context(|| format!("cannot create {}", o.out.display()))?;
    let runs = [("tilt", "bc+td3+transfer"), ("td3-scratch", "none")];
    let walls = crate::parallel::run(
        &runs,
        o.jobs,
        |_, (name, stages)| {
            let t0 = Instant::now();
            let r = train_or_reuse(&o.out.join(name), stages, &o.sets, o.seed, &o.control);
            o.control.progress.note(&format!("landing: {name} trained in {:.1} s", t0.elapsed().as_secs_f64()));
            r
        },
        |_, _| {},
    );
    let mut training_wall_s = Vec::new();
    for ((name, _), w) in runs.iter().zip(walls) {
        training_wall_s.push((name.to_string(), w?));
    }
    // The stage wall times, from each stage's own summary where the trainer wrote one.
    let tilt = o.out.join("tilt");
    let cfg = config::load_resolved(&tilt.join("config.toml"))?.landing.unwrap_or_default();
    let eval_seed = 2_000_000_000;
    let mut rows = Vec::new();
    for model in [ModelKind::Sim, ModelKind::Real] {
        for motion in [MotionChoice::Shuttle, MotionChoice::Circle] {
            rows.push(eval_expert(&cfg, motion, model, o.trials, eval_seed)?);
            for (label, dir) in [
                ("bc", tilt.join("stage1-bc")),
                ("bc+td3", tilt.join("stage2-polish")),
                ("bc+td3+transfer", tilt.join("stage3-transfer")),
                ("td3-scratch", o.out.join("td3-scratch").join("td3-scratch")),
            ] {
                let mut e = eval_dir(&dir, motion, model, o.trials, eval_seed)?;
                e.controller = label.into();
                rows.push(e);
            }
        }
    }
    let mut files = Vec::new();
    let mut csv = String::from(
        "controller,model,platform,trials,centre,platform_landings,failure,success_rate,mean_horizontal_error_m,mean_sink_m_s,mean_return\n",
    );
    for r in &rows {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{}",
            r.controller,
            r.model,
            r.platform,
            r.trials,
            r.centre,
            r.platform_landings,
            r.failure,
            r.success_rate(),
            r.mean_horizontal_error_m,
            r.mean_sink_m_s,
            r.mean_return
        )
        .expect("writing to a string");
    }
    let csv_path = o.out.join("landing_success.csv");
    uav_rl::policy::write_atomic(&csv_path, csv.as_bytes())?;
    files.push(csv_path);
    for (fig, model, controllers) in [
        ("fig-4.28.png", "sim", vec!["pid", "bc", "bc+td3", "td3-scratch"]),
        ("fig-4.29.png", "real", vec!["pid", "bc", "bc+td3", "bc+td3+transfer", "td3-scratch"]),
    ] {
        let panels: Vec<BarPanel> = ["shuttle", "circle"]
            .iter()
            .map(|m| BarPanel {
                title: format!("{} model, {m} platform ({} trials)", model, o.trials),
                y_label: "landings (%)".into(),
                segment_names: vec!["centre".into(), "platform".into()],
                y_max: 100.0,
                groups: controllers
                    .iter()
                    .filter_map(|c| rows.iter().find(|r| r.controller == *c && r.model == model && r.platform == *m))
                    .map(|r| {
                        let pct = |n: u32| 100.0 * f64::from(n) / f64::from(r.trials);
                        BarGroup {
                            label: r.controller.clone(),
                            segments: vec![pct(r.centre), pct(r.platform_landings)],
                        }
                    })
                    .collect(),
            })
            .collect();
        let path = o.out.join(fig);
        crate::plot::write_bars_png(&path, &panels, 1400, 520)?;
        files.push(path);
    }
    let find = |c: &str, model: &str, m: &str| {
        rows.iter()
            .find(|r| r.controller == c && r.model == model && r.platform == m)
            .map(|r| r.success_rate())
            .unwrap_or(f64::NAN)
    };
    let mut findings = Vec::new();
    for m in ["shuttle", "circle"] {
        let (pid, bc, pol) = (find("pid", "sim", m), find("bc", "sim", m), find("bc+td3", "sim", m));
        findings.push((format!("{m}: PID lands in simulation (success >= 90 %)"), pid >= 0.9));
        findings.push((format!("{m}: BC within 10 points of PID in simulation"), (bc - pid).abs() <= 0.10));
        findings.push((format!("{m}: BC+TD3 highest in simulation (>= PID and BC)"), pol >= pid && pol >= bc));
        let (before, after) = (find("bc+td3", "real", m), find("bc+td3+transfer", "real", m));
        findings.push((format!("{m}: on the real model BC+TD3 is worse than in simulation"), before < pol));
        findings.push((format!("{m}: transfer improves the real-model success"), after > before));
    }
    let report = Report {
        rows,
        training_wall_s,
        files: files.clone(),
        thesis: THESIS_FINDINGS.iter().map(|s| s.to_string()).collect(),
        findings,
    };
    let summary = o.out.join("summary.json");
    let mut report = report;
    report.files.push(summary.clone());
    uav_rl::policy::write_atomic(&summary, serde_json::to_vec_pretty(&report)?.as_slice())?;
    Ok(report)
}

/// The report as text: the counts, then the thesis's findings beside ours.
pub fn format_report(r: &Report) -> String {
    let mut s = String::new();
    writeln!(s, "Landing success (Figs. 4.28-4.29): counts of centre / platform / failure").ok();
    writeln!(
        s,
        "{:<17} {:<5} {:<8} {:>7} {:>9} {:>8} {:>8} {:>10}",
        "controller", "model", "platform", "centre", "platform", "failure", "success", "h.err (m)"
    )
    .ok();
    for e in &r.rows {
        writeln!(
            s,
            "{:<17} {:<5} {:<8} {:>7} {:>9} {:>8} {:>7.0}% {:>10.3}",
            e.controller,
            e.model,
            e.platform,
            e.centre,
            e.platform_landings,
            e.failure,
            100.0 * e.success_rate(),
            e.mean_horizontal_error_m
        )
        .ok();
    }
    for (name, w) in &r.training_wall_s {
        writeln!(s, "training {name}: {}", if *w == 0.0 { "reused".to_string() } else { format!("{w:.1} s") }).ok();
    }
    writeln!(s, "\nThe thesis (its bar heights are not printed, only the text):").ok();
    for t in &r.thesis {
        writeln!(s, "  - {t}").ok();
    }
    writeln!(s, "Ours:").ok();
    for (f, holds) in &r.findings {
        writeln!(s, "  - {f}: {}", if *holds { "holds" } else { "does not hold" }).ok();
    }
    for f in &r.files {
        writeln!(s, "wrote {}", f.display()).ok();
    }
    s
}
