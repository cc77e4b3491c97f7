//! TILT (the thesis's Algorithm 5): imitation of an expert, TD3 polishing in simulation,
//! transfer to the "real" system. This module holds what each stage computes; the run
//! machinery lays the stages out as run directories (one per stage, each resumable).
//!
//! Any task with an expert ([`Task::expert`]) and a transfer target ([`Task::transfer`])
//! trains this way when its run config has a `[tilt]` section; dimensions come from the
//! task's spaces, episode classes from its [`Task::OUTCOMES`].
//!
//! Choices the thesis leaves open, and why:
//!
//! - Demonstrations: `demo_episodes` expert episodes. The executed action is the expert's
//!   plus Gaussian noise (`demo_noise`), the recorded label the expert's clean action
//!   (DART-style), so the clone also sees how the expert recovers from small errors it
//!   would otherwise never make.
//! - The behaviour-cloning loss is the mean squared error between the actor's and the
//!   expert's actions. Algorithm 5 prints `E[(Q(s, a) − y)²]`, a critic's TD loss with no
//!   target defined for imitation; the text ("learning the PID controller's policy with
//!   supervised learning") says the policy regresses on the demonstrated actions.
//! - Polishing starts with no random-action warm-up (`learning_starts = 0`: the cloned
//!   actor explores with Gaussian noise from the first step). Before its first update the
//!   fresh critics are fitted to the cloned actor (`warmup_updates` critic-only updates on
//!   `warmup_episodes` of its own noisy flights, a buffer that is then discarded), so that
//!   the first actor updates follow a critic that has seen the task rather than a random
//!   one, which would undo the cloning in a few hundred updates. The replay buffer TD3
//!   trains from starts empty, as Algorithm 5 says.
//! - Polishing and transfer use TD3 with the actor regulariser of TD3+BC (Fujimoto and Gu,
//!   2021; `td3.bc_weight`, here `tilt.bc_weight` = 0.02): the actor also regresses on the
//!   replayed actions. With plain TD3 (or TD3+BC's own α = 2.5) the cloned actor collapsed
//!   within 3,000 steps whatever its learning rate (1e-3 to 1e-5): the fresh critics'
//!   action gradients pointed out of the narrow band of good commands. TD3 from scratch
//!   stays plain TD3.
//! - Polishing updates the actor at `actor_lr` = 3e-5, a thirtieth of the thesis's 1e-3
//!   (kept for TD3 from scratch): fine-tuning a cloned actor, not learning one.
//! - Transfer: actor, critics, targets and optimiser states are carried over, and so is
//!   the polishing's replay buffer (`transfer_keep_buffer`; Algorithm 5 leaves what the
//!   transfer learns from open, the thesis selected its successful trials): the "real"
//!   transitions join the simulated ones rather than replacing them; the budget is the
//!   thesis's: 170 episodes (its 173 selected trials), one update per step (about 4,000).
//!   From an empty buffer with 18 updates per step (about 50,000, the thesis's
//!   "iterations" over its trials) the 170 episodes' few thousand transitions were
//!   overfitted: the "real" model's centre landings (seeds 0-2, shuttle) fell to 70.0 %
//!   against 88.0 % at one update per step and 92.0 % with the buffer kept.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::agent::Agent;
use crate::algo::{AlgoConfig, Bc, BcConfig, Td3};
use crate::env::{Env, ResetOptions};
use crate::error::{Result, RlError};
use crate::nn::{Activation, Mlp};
use crate::noise::{Noise, NoiseConfig};
use crate::replay::{Batch, Memory, MemoryConfig};
use crate::task::{Setup, Task};
use crate::trainer::{TrainConfig, TrainState};

/// What `[tilt] stages` accepts.
pub const STAGE_PLANS: [&str; 4] = ["none", "bc", "bc+td3", "bc+td3+transfer"];

/// One stage of a TILT run, with its directory name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// TD3 from a random actor (`stages = "none"`, the ablation).
    Scratch,
    /// Step 1: the expert's demonstrations cloned into the actor.
    Clone,
    /// Step 2: TD3 from the cloned actor in simulation.
    Polish,
    /// Step 3: the polished learner on the transfer target.
    Transfer,
}

impl Stage {
    /// The stage's sub-directory.
    pub fn dir(self) -> &'static str {
        match self {
            Stage::Scratch => "td3-scratch",
            Stage::Clone => "stage1-bc",
            Stage::Polish => "stage2-polish",
            Stage::Transfer => "stage3-transfer",
        }
    }
}

/// TILT's settings (Algorithm 5), the `[tilt]` section of a run config.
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
    /// TD3+BC's α for the polishing stage (`td3.bc_weight` there; TD3 from scratch keeps
    /// plain TD3). Default 0.02: with plain TD3 (α = 0) or TD3+BC's own 2.5 the cloned actor
    /// collapsed within 3,000 steps (every landing failed); 0.1 lost 8 of 99 centre
    /// landings in 20,000 steps, 0.02 kept them.
    pub bc_weight: f32,
    /// TD3+BC's α in the transfer stage. Default 0.02.
    pub transfer_bc_weight: f32,
    /// Whether the transfer keeps the polishing's replay buffer (its simulated
    /// transitions, the transfer's own added to them) instead of starting from an empty
    /// one. Default true: from an empty buffer the 170 episodes' few thousand transitions
    /// cost centre landings on the "real" model (seeds 0-2, polishing at 1e-4: polished
    /// 91.0 and 96.0 %, transferred 88.0 and 87.7 %, shuttle and circle); on top of the
    /// simulated ones they keep them (92.0 and 95.7 %; at the default 3e-5, 93.0 and
    /// 97.3 % against 87.7 and 89.7 % from an empty buffer).
    pub transfer_keep_buffer: bool,
    /// The actor's learning rate while polishing (`td3.actor_lr` there; its optimiser, and
    /// with it this rate, carries over to the transfer). Default 3e-5. At the thesis's
    /// 1e-3 polishing on drawn vehicles lost centre landings (seeds 0-2, simulated shuttle
    /// 65.0 ± 56.3 % against the clone's 98.7 %). At 1e-4 it kept them in simulation but
    /// lost some on the "real" model on seeds it was not chosen on (seeds 3-7, shuttle:
    /// the clone 92.5 and 93.0 %, polished 79.5 and 85.0 %); at 3e-5 89.7-92.7 %.
    pub actor_lr: f32,
    /// The transfer stage's training loop on the "real" system.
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
            actor_lr: 3e-5,
            transfer_keep_buffer: true,
            transfer: TrainConfig {
                total_steps: 10_000_000,
                max_episodes: 170,
                learning_starts: 0,
                train_freq: 1,
                gradient_steps: 1,
                batch_size: 64,
                buffer_size: 100_000,
                memory: MemoryConfig::Uniform,
                noise: NoiseConfig::Gaussian { sigma: 0.05 },
                eval_every: 0,
                eval_episodes: 10,
                eval_seed: 1_000_000_000,
                checkpoint_every: 5_000,
                eval_every_episodes: 0,
                eval_fixed_seeds: false,
            },
        }
    }
}

impl TiltConfig {
    /// Checks every value, naming the key (`tilt.demo_noise`).
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, value: String, accepted: &str| {
            Err(RlError::InvalidConfig { key: format!("tilt.{key}"), value, accepted: accepted.into() })
        };
        if !STAGE_PLANS.contains(&self.stages.as_str()) {
            return bad("stages", format!("{:?}", self.stages), &STAGE_PLANS.join(", "));
        }
        self.transfer.validate().map_err(|e| match e {
            RlError::InvalidConfig { key, value, accepted } => RlError::InvalidConfig {
                key: format!("tilt.transfer.{}", key.trim_start_matches("train.")),
                value,
                accepted,
            },
            other => other,
        })?;
        for (key, v) in [
            ("demo_episodes", u64::from(self.demo_episodes)),
            ("bc.epochs", self.bc.epochs as u64),
            ("bc.batch_size", self.bc.batch_size as u64),
        ] {
            if v == 0 {
                return bad(key, "0".into(), "an integer >= 1");
            }
        }
        if !(self.demo_noise.is_finite() && self.demo_noise >= 0.0) {
            return bad("demo_noise", self.demo_noise.to_string(), "a number >= 0");
        }
        if !(self.actor_lr.is_finite() && self.actor_lr > 0.0) {
            return bad("actor_lr", self.actor_lr.to_string(), "a number > 0");
        }
        for (key, v) in [("bc_weight", self.bc_weight), ("transfer_bc_weight", self.transfer_bc_weight)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(key, v.to_string(), "a number >= 0");
            }
        }
        if !(self.bc.lr.is_finite() && self.bc.lr > 0.0) {
            return bad("bc.lr", self.bc.lr.to_string(), "a number > 0");
        }
        Ok(())
    }

    /// The stages this plan runs, in order.
    pub fn stages(&self) -> Vec<Stage> {
        match self.stages.as_str() {
            "none" => vec![Stage::Scratch],
            "bc" => vec![Stage::Clone],
            "bc+td3" => vec![Stage::Clone, Stage::Polish],
            _ => vec![Stage::Clone, Stage::Polish, Stage::Transfer],
        }
    }
}

/// The setup a stage trains with (it is written to the stage's own `config.toml`): no
/// `[tilt]` section; TD3+BC's weight of the stage; polishing with no random warm-up;
/// transfer with its own loop on the task's transfer target.
pub fn stage_setup<T: Task>(top: &Setup<T::Config>, stage: Stage) -> Result<Setup<T::Config>> {
    let mut s = top.clone();
    let tilt = s.tilt.take().unwrap_or_default();
    if let AlgoConfig::Td3(t) = &mut s.learner {
        match stage {
            Stage::Polish => {
                t.bc_weight = tilt.bc_weight;
                t.actor_lr = tilt.actor_lr;
            }
            Stage::Transfer => t.bc_weight = tilt.transfer_bc_weight,
            Stage::Scratch | Stage::Clone => {}
        }
    }
    match stage {
        Stage::Polish => s.train.learning_starts = 0,
        Stage::Transfer => {
            s.train = tilt.transfer.clone();
            s.task = T::transfer(&s.task).ok_or_else(|| no_hook::<T>("a transfer target"))?;
        }
        Stage::Scratch | Stage::Clone => {}
    }
    Ok(s)
}

fn no_hook<T: Task>(what: &str) -> RlError {
    RlError::InvalidConfig {
        key: "tilt".into(),
        value: format!("a [tilt] section on task {}", T::NAME),
        accepted: format!("none: TILT needs {what}, which {} does not declare", T::NAME),
    }
}

fn td3_config(learner: &AlgoConfig) -> Result<crate::algo::Td3Config> {
    match learner {
        AlgoConfig::Td3(t) => Ok(t.clone()),
        other => Err(RlError::InvalidConfig {
            key: "algo".into(),
            value: format!("{:?}", other.section()),
            accepted: "td3 (TILT polishes with TD3, Algorithm 5)".into(),
        }),
    }
}

/// Step 1's result: the cloned actor and what it learned from.
#[derive(Debug, Clone)]
pub struct Cloned {
    /// The actor, its output in `[-1, 1]`.
    pub actor: Mlp,
    /// The mean squared error after each epoch.
    pub losses: Vec<f32>,
    /// Demonstration episodes.
    pub episodes: u32,
    /// Observation-action pairs.
    pub pairs: usize,
    /// The expert's episodes per class of [`Task::OUTCOMES`] (empty for a task without
    /// classes).
    pub expert_classes: Vec<(&'static str, u32)>,
}

/// Step 1: records the expert (noise on the executed action, clean labels) and clones it
/// into an actor of `td3.actor_hidden`.
pub fn clone_expert<T: Task>(setup: &Setup<T::Config>, tilt: &TiltConfig, seed: u64) -> Result<Cloned> {
    let mut expert = T::expert(&setup.task).ok_or_else(|| no_hook::<T>("an expert"))?;
    let td3 = td3_config(&setup.learner)?;
    let mut env = T::build(&setup.task, seed)?;
    let (od, ad) = (env.observation_space().dim(), env.action_space().dim());
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xb7e1_5162_8aed_2a6b);
    let (mut obs, mut next) = (vec![0.0f32; od], vec![0.0f32; od]);
    let (mut states, mut actions) = (Vec::new(), Vec::new());
    let mut label = vec![0.0f32; ad];
    let mut exec = vec![0.0f32; ad];
    let mut noise = Noise::new(NoiseConfig::Gaussian { sigma: tilt.demo_noise as f32 }, ad);
    let names = env.episode_metric_names();
    let classes = T::OUTCOMES.map(|o| (names.iter().position(|n| *n == o.metric), o.classes));
    let mut counts = vec![0u32; classes.map(|(_, c)| c.len()).unwrap_or(0)];
    for ep in 0..tilt.demo_episodes {
        env.reset(if ep == 0 { Some(seed) } else { None }, &ResetOptions::default(), &mut obs)?;
        expert.reset();
        loop {
            expert.act(&obs, &mut label);
            states.extend_from_slice(&obs);
            actions.extend_from_slice(&label);
            exec.copy_from_slice(&label);
            noise.perturb(&mut exec, &mut rng);
            let out = env.step(&exec, &mut next);
            std::mem::swap(&mut obs, &mut next);
            if out.done() {
                break;
            }
        }
        if let Some((Some(i), _)) = classes {
            let code = env.episode_info().metrics.get(i).copied().unwrap_or(f64::NAN);
            if code >= 0.0 && (code as usize) < counts.len() {
                counts[code as usize] += 1;
            }
        }
    }
    let bc_cfg = BcConfig { hidden: td3.actor_hidden.clone(), epochs: 1, ..tilt.bc.clone() };
    let mut init_rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let mut sizes = vec![od];
    sizes.extend_from_slice(&td3.actor_hidden);
    sizes.push(ad);
    let actor = Mlp::new(&sizes, Activation::Relu, Activation::Tanh, &mut init_rng);
    let mut bc = Bc::from_actor(bc_cfg, actor);
    let losses = (0..tilt.bc.epochs).map(|_| bc.fit(&states, &actions, &mut rng)).collect();
    Ok(Cloned {
        actor: bc.actor,
        losses,
        episodes: tilt.demo_episodes,
        pairs: states.len() / od.max(1),
        expert_classes: classes.map(|(_, c)| c.iter().copied().zip(counts).collect()).unwrap_or_default(),
    })
}

/// Step 2's start: the cloned actor, fresh critics fitted to it on its own noisy flights,
/// an empty buffer. `loop_rng` is the run's loop generator (the same stream a fresh run
/// of the stage would start with).
pub fn polish_state<T: Task>(
    actor: Mlp,
    setup: &Setup<T::Config>,
    tilt: &TiltConfig,
    seed: u64,
    mut rng: ChaCha8Rng,
) -> Result<TrainState<T::Env>> {
    let mut td3 = Td3::with_actor(td3_config(&setup.learner)?, actor, &mut rng);
    let warmup_seed = seed ^ 0x5851_f42d_4c95_7f2d;
    let mut env = T::build(&setup.task, warmup_seed)?;
    let (od, ad) = (env.observation_space().dim(), env.action_space().dim());
    let mut buffer = Memory::new(&MemoryConfig::Uniform, od, ad, setup.train.buffer_size, &[])?;
    let mut noise = Noise::new(setup.train.noise, ad);
    let (mut obs, mut next, mut action) = (vec![0.0f32; od], vec![0.0f32; od], vec![0.0f32; ad]);
    for ep in 0..tilt.warmup_episodes {
        env.reset(if ep == 0 { Some(warmup_seed) } else { None }, &ResetOptions::default(), &mut obs)?;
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
        buffer.sample(setup.train.batch_size, &mut rng, &mut batch);
        td3.update_critics(&batch, &mut rng);
    }
    let env = T::build(&setup.task, seed)?;
    TrainState::new(Agent::Td3(Box::new(td3)), env, &setup.train, seed, rng)
}

/// Step 3's start: the whole learner of step 2 (networks, targets, optimiser states) with
/// the transfer stage's TD3+BC weight, on the transfer target, with an empty buffer, or,
/// with `keep_buffer` (`tilt.transfer_keep_buffer`), the polishing's buffer, to which the
/// transfer's transitions are added.
pub fn transfer_state<T: Task>(
    polished: TrainState<T::Env>,
    setup: &Setup<T::Config>,
    keep_buffer: bool,
    seed: u64,
    rng: ChaCha8Rng,
) -> Result<TrainState<T::Env>> {
    let mut agent = polished.agent;
    if let (Agent::Td3(t), AlgoConfig::Td3(cfg)) = (&mut agent, &setup.learner) {
        t.config.bc_weight = cfg.bc_weight;
    }
    let env = T::build(&setup.task, seed)?;
    let mut state = TrainState::new(agent, env, &setup.train, seed, rng)?;
    if keep_buffer {
        state.buffer = polished.buffer;
    }
    Ok(state)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::landing::task::LandingTask;

    #[test]
    fn each_stage_trains_with_its_own_settings() {
        let top = LandingTask::preset("td3", "thesis");
        let tilt = top.tilt.clone().unwrap();
        let td3 = |s: &Setup<_>| match &s.learner {
            AlgoConfig::Td3(t) => t.clone(),
            other => panic!("{other:?}"),
        };
        let polish = stage_setup::<LandingTask>(&top, Stage::Polish).unwrap();
        assert_eq!((td3(&polish).actor_lr, td3(&polish).bc_weight), (tilt.actor_lr, tilt.bc_weight));
        assert_eq!(polish.train.learning_starts, 0);
        assert!(polish.task.randomize.enabled && polish.tilt.is_none());
        let transfer = stage_setup::<LandingTask>(&top, Stage::Transfer).unwrap();
        assert_eq!(td3(&transfer).bc_weight, tilt.transfer_bc_weight);
        assert_eq!(transfer.train, tilt.transfer);
        assert!(!transfer.task.randomize.enabled);
        // TD3 from scratch keeps the thesis's learner.
        let scratch = stage_setup::<LandingTask>(&top, Stage::Scratch).unwrap();
        assert_eq!(td3(&scratch), td3(&top));
        assert_eq!(td3(&scratch).actor_lr, 1e-3);
    }

    #[test]
    fn the_transfer_keeps_the_polishing_buffer_only_when_asked() {
        let mut top = LandingTask::preset("td3", "thesis");
        top.train.buffer_size = 1_000;
        let tilt = TiltConfig { demo_episodes: 2, warmup_episodes: 1, warmup_updates: 5, ..TiltConfig::default() };
        let polish = stage_setup::<LandingTask>(&top, Stage::Polish).unwrap();
        let transfer = stage_setup::<LandingTask>(&top, Stage::Transfer).unwrap();
        let cloned = clone_expert::<LandingTask>(&polish, &tilt, 3).unwrap();
        let mut polished =
            polish_state::<LandingTask>(cloned.actor, &polish, &tilt, 3, ChaCha8Rng::seed_from_u64(1)).unwrap();
        // The polishing's warm-up buffer is discarded: the stage starts empty.
        assert_eq!(polished.buffer.len(), 0);
        let (obs, act) = ([0.1f32; 9], [0.0f32; 3]);
        for _ in 0..40 {
            polished.buffer.push(&obs, &act, 1.0, &obs, false);
        }
        for (keep, len) in [(true, 40), (false, 0)] {
            let state =
                transfer_state::<LandingTask>(polished.clone(), &transfer, keep, 3, ChaCha8Rng::seed_from_u64(2))
                    .unwrap();
            assert_eq!(state.buffer.len(), len, "keep {keep}");
        }
    }

    #[test]
    fn bad_values_name_the_key() {
        for (cfg, key) in [
            (TiltConfig { actor_lr: 0.0, ..TiltConfig::default() }, "tilt.actor_lr"),
            (TiltConfig { bc_weight: -1.0, ..TiltConfig::default() }, "tilt.bc_weight"),
            (TiltConfig { stages: "bc+magic".into(), ..TiltConfig::default() }, "tilt.stages"),
        ] {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(key), "{e}");
        }
    }
}
