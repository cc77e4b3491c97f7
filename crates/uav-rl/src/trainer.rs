//! The off-policy training loop: collect a step, store it, update, evaluate, checkpoint.
//!
//! Everything the loop carries from one step to the next lives in [`TrainState`], which
//! is serialisable: a checkpoint is that struct, and resuming from it continues the run
//! bit for bit as if it had never stopped.
//!
//! The replay buffer is any [`Memory`] kind; an environment whose agents share a policy
//! ([`Env::shared_agents`] `K > 1`) stores `K` transitions a step, one per agent, and the
//! learner sees one agent's row.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::agent::Agent;
use crate::env::{Env, EpisodeInfo, ResetOptions, Space};
use crate::error::{Result, RlError};
use crate::learner::{Exploration, Learner, UpdateStats};
use crate::noise::{Noise, NoiseConfig};
use crate::replay::{Batch, Memory, MemoryConfig};

/// The loop's settings. Defaults are RL Zoo's for Pendulum (TD3/DDPG).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Environment steps to take in total. Default 20,000.
    pub total_steps: u64,
    /// Episodes to finish at most; 0 for no episode budget (the step budget alone ends
    /// the run). Default 0.
    pub max_episodes: u64,
    /// Steps of uniformly random actions before learning starts. Default 10,000.
    pub learning_starts: u64,
    /// Environment steps between rounds of updates. Default 1.
    pub train_freq: u64,
    /// Gradient updates per round. Default 1.
    pub gradient_steps: u32,
    /// Mini-batch size. Default 256.
    pub batch_size: usize,
    /// Replay buffer capacity (transitions) of the uniform and prioritized kinds. Default
    /// 200,000.
    pub buffer_size: usize,
    /// The kind of replay buffer. Default uniform.
    pub memory: MemoryConfig,
    /// Exploration noise added to the actor's action. Default Gaussian, sigma 0.1.
    pub noise: NoiseConfig,
    /// Steps between deterministic evaluations; 0 evaluates only at the end. Default 5,000.
    pub eval_every: u64,
    /// Episodes per evaluation. Default 10.
    pub eval_episodes: u32,
    /// Seed of the first evaluation episode; episode `i` uses `eval_seed + i`. Training
    /// episodes draw from the run seed's stream, so the two never share an episode.
    /// Default 1,000,000,000.
    pub eval_seed: u64,
    /// Steps between checkpoints; 0 writes none. Default 5,000.
    pub checkpoint_every: u64,
    /// Training episodes between deterministic evaluations, beside `eval_every`'s steps; 0
    /// for none. An episode-based period gives learning curves against episodes (the
    /// thesis's axis) whatever the episodes' lengths. Default 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub eval_every_episodes: u64,
    /// Whether every evaluation flies the same episodes (seeds `eval_seed ..
    /// eval_seed + eval_episodes`), so that a learning curve compares the policy with itself
    /// on the same paths, winds and starts, rather than fresh draws each time. Default false.
    #[serde(skip_serializing_if = "is_false")]
    pub eval_fixed_seeds: bool,
}

// The two evaluation keys above are left out of a written config at their defaults, so a
// config written before they existed reads back as the same text (a complete run is reused
// only when its config.toml is exactly what would be written now).
fn is_zero(v: &u64) -> bool {
    *v == 0
}

fn is_false(v: &bool) -> bool {
    !*v
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            total_steps: 20_000,
            max_episodes: 0,
            learning_starts: 10_000,
            train_freq: 1,
            gradient_steps: 1,
            batch_size: 256,
            buffer_size: 200_000,
            memory: MemoryConfig::Uniform,
            noise: NoiseConfig::Gaussian { sigma: 0.1 },
            eval_every: 5_000,
            eval_episodes: 10,
            eval_seed: 1_000_000_000,
            checkpoint_every: 5_000,
            eval_every_episodes: 0,
            eval_fixed_seeds: false,
        }
    }
}

/// Largest `batch_size`: a batch is allocated once, `batch × (2·obs + action + 2)` floats.
pub const MAX_BATCH: usize = 65_536;
/// Largest `buffer_size`, in transitions: at the widest observation of the tasks (the
/// formation's 48 values) about 20 GB, so memory is checked against the machine too
/// ([`TrainConfig::check_memory`]).
pub const MAX_BUFFER: usize = 50_000_000;
/// Largest `eval_episodes` (an evaluation runs in full at every `eval_every` steps).
pub const MAX_EVAL_EPISODES: u32 = 100_000;
/// Largest `gradient_steps` per update.
pub const MAX_GRADIENT_STEPS: u32 = 10_000;

impl TrainConfig {
    /// Checks that a replay buffer of `buffer_size` transitions of `obs_dim` observations
    /// and `act_dim` actions fits in the memory this machine has available (Linux's
    /// `MemAvailable`; elsewhere the check passes), before it is allocated.
    pub fn check_memory(&self, obs_dim: usize, act_dim: usize, rows: usize) -> Result<()> {
        let per = (2 * obs_dim + act_dim + 3) * 4;
        let bytes = (self.buffer_size as u128) * (per as u128) * (rows.max(1) as u128);
        let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
            m.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u128>().ok())
                .map(|kb| kb * 1024)
        });
        match available {
            Some(avail) if bytes > avail => Err(RlError::InvalidConfig {
                key: "train.buffer_size".into(),
                value: format!("{} (about {:.1} GB of transitions)", self.buffer_size, bytes as f64 / 1e9),
                accepted: format!("a buffer that fits in the {:.1} GB this machine has available", avail as f64 / 1e9),
            }),
            _ => Ok(()),
        }
    }

    /// Checks every value, naming the key (as `train.KEY`) when one is out of range.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, value: String, accepted: &str| {
            Err(RlError::InvalidConfig { key: format!("train.{key}"), value, accepted: accepted.into() })
        };
        if self.total_steps == 0 {
            return bad("total_steps", "0".into(), "an integer >= 1");
        }
        if self.train_freq == 0 {
            return bad("train_freq", "0".into(), "an integer >= 1");
        }
        if self.batch_size == 0 || self.batch_size > MAX_BATCH {
            return bad("batch_size", self.batch_size.to_string(), "an integer in 1..=65536");
        }
        if self.buffer_size == 0 || self.buffer_size > MAX_BUFFER {
            return bad("buffer_size", self.buffer_size.to_string(), "an integer in 1..=50000000");
        }
        if self.eval_episodes == 0 || self.eval_episodes > MAX_EVAL_EPISODES {
            return bad("eval_episodes", self.eval_episodes.to_string(), "an integer in 1..=100000");
        }
        if self.gradient_steps > MAX_GRADIENT_STEPS {
            return bad("gradient_steps", self.gradient_steps.to_string(), "an integer in 0..=10000");
        }
        self.memory.validate()?;
        match self.noise {
            NoiseConfig::Gaussian { sigma } if !(sigma.is_finite() && sigma >= 0.0) => {
                bad("noise.sigma", sigma.to_string(), "a number >= 0")
            }
            // The discretised process `x += theta (mu - x) dt + sigma sqrt(dt) N` stays
            // bounded only while |1 - theta dt| <= 1: past theta dt = 2 it oscillates with a
            // growing amplitude, and a non-finite dt makes every action NaN.
            NoiseConfig::OrnsteinUhlenbeck { sigma, theta, dt }
                if !(sigma >= 0.0
                    && theta >= 0.0
                    && dt > 0.0
                    && sigma.is_finite()
                    && theta.is_finite()
                    && dt.is_finite()
                    && theta * dt <= 2.0) =>
            {
                bad(
                    "noise",
                    format!("sigma {sigma}, theta {theta}, dt {dt}"),
                    "finite numbers with sigma >= 0, theta >= 0, dt > 0 and theta dt <= 2",
                )
            }
            _ => Ok(()),
        }
    }
}

/// Everything the loop carries between steps.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TrainState<E> {
    /// The learner.
    pub agent: Agent,
    /// The replay buffer.
    pub buffer: Memory,
    /// The exploration noise process.
    pub noise: Noise,
    /// The generator behind every random draw of training (actions, noise, sampling).
    pub rng: ChaCha8Rng,
    /// The training environment, mid-episode.
    pub env: E,
    /// The current observation.
    pub obs: Vec<f32>,
    /// Environment steps taken.
    pub step: u64,
    /// Episodes finished.
    pub episode: u64,
    /// Return of the episode in progress.
    pub episode_return: f64,
    /// Length of the episode in progress.
    pub episode_len: u64,
    /// Evaluations done.
    pub evaluations: u64,
}

/// One finished training episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    /// Episode index (from 0).
    pub episode: u64,
    /// Environment steps taken when it ended.
    pub step: u64,
    /// Undiscounted return.
    pub episode_return: f64,
    /// Steps in the episode.
    pub length: u64,
    /// Whether it ended in a terminal state (rather than a time limit).
    pub terminated: bool,
    /// The last update's figures, if learning has started.
    pub last_update: Option<UpdateStats>,
    /// The task's success flag and episode metrics.
    pub info: EpisodeInfo,
    /// The buffer's adaptive figure after the episode ([`Memory::adaptive_figure`]):
    /// DERB's share of its second buffer, DCRB's capacity.
    pub buffer_figure: Option<f64>,
}

/// One evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct EvalRecord {
    /// Environment steps of training when it ran.
    pub step: u64,
    /// Training episodes finished when it ran.
    pub episode: u64,
    /// Return of every evaluation episode.
    pub returns: Vec<f64>,
    /// Whether each evaluation episode met the task's goal; empty for tasks without one.
    pub successes: Vec<bool>,
}

impl EvalRecord {
    /// The share of evaluation episodes that met the task's goal, for tasks with one.
    pub fn success_rate(&self) -> Option<f64> {
        (!self.successes.is_empty())
            .then(|| self.successes.iter().filter(|&&s| s).count() as f64 / self.successes.len() as f64)
    }

    /// Mean return.
    pub fn mean(&self) -> f64 {
        self.returns.iter().sum::<f64>() / self.returns.len().max(1) as f64
    }

    /// Population standard deviation of the returns.
    pub fn std(&self) -> f64 {
        let m = self.mean();
        (self.returns.iter().map(|r| (r - m).powi(2)).sum::<f64>() / self.returns.len().max(1) as f64).sqrt()
    }
}

/// What the loop tells the outside world, and how the outside world stops it.
pub trait TrainObserver<E> {
    /// A training episode `episode` has just been reset (`env` holds its initial state);
    /// `step` is the global step count. Called for the episode in progress when a fresh
    /// run starts, not when a run resumes mid-episode.
    fn on_episode_start(&mut self, _env: &E, _episode: u64, _step: u64) -> Result<()> {
        Ok(())
    }
    /// The training environment took step number `step` (from 1) and holds the state it
    /// reached; called before the episode's end is reported.
    fn on_step(&mut self, _env: &E, _step: u64) -> Result<()> {
        Ok(())
    }
    /// A training episode finished.
    fn on_episode(&mut self, _record: &EpisodeRecord) -> Result<()> {
        Ok(())
    }
    /// An evaluation finished.
    fn on_eval(&mut self, _record: &EvalRecord) -> Result<()> {
        Ok(())
    }
    /// A checkpoint is due: the state is consistent and may be saved.
    fn on_checkpoint(&mut self, _state: &TrainState<E>) -> Result<()> {
        Ok(())
    }
    /// Called every step; returning true stops the loop (after a checkpoint).
    fn should_stop(&mut self, _state: &TrainState<E>) -> bool {
        false
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;
impl<E> TrainObserver<E> for Silent {}

/// The width of one agent's observation and action in `env`, and the number of agents.
pub fn agent_dims(env: &impl Env) -> Result<(usize, usize, usize)> {
    let k = env.shared_agents().max(1);
    let (obs, act) = (env.observation_space().dim(), env.action_space().dim());
    if !obs.is_multiple_of(k) || !act.is_multiple_of(k) {
        return Err(RlError::Internal(format!("{k} agents cannot share observations of {obs} or actions of {act}")));
    }
    Ok((obs / k, act / k, k))
}

/// One agent's observation and action spaces in `env`: the whole spaces, or the first
/// agent's part of them when agents share a policy (what a learner is built for).
pub fn agent_spaces(env: &impl Env) -> Result<(Space, Space)> {
    let (obs_dim, act_dim, _) = agent_dims(env)?;
    let first = |space: Space, dim: usize| match space {
        Space::Box { low, high } => Space::Box { low: low[..dim].to_vec(), high: high[..dim].to_vec() },
        discrete @ Space::Discrete { .. } => discrete,
    };
    Ok((first(env.observation_space(), obs_dim), first(env.action_space(), act_dim)))
}

impl<E: Env + Clone> TrainState<E> {
    /// A fresh run: the environment is reset with `seed`, the loop's generator is seeded
    /// from `seed` on a separate stream.
    pub fn new(agent: Agent, mut env: E, config: &TrainConfig, seed: u64, rng: ChaCha8Rng) -> Result<Self> {
        config.validate()?;
        let (obs_dim, act_dim, _) = agent_dims(&env)?;
        config.check_memory(obs_dim, act_dim, 1)?;
        let buffer = Memory::new(&config.memory, obs_dim, act_dim, config.buffer_size, &env.episode_metric_names())?;
        if buffer.wants_td() && !agent.reports_td() {
            return Err(RlError::InvalidConfig {
                key: "train.memory.kind".into(),
                value: format!("{:?} with {}", config.memory.name(), agent.name()),
                accepted: format!("uniform (a {} update reports no TD errors)", agent.name()),
            });
        }
        crate::algo::check_action_space(agent.name(), agent.discrete_actions(), &env.action_space())?;
        let mut obs = vec![0.0; env.observation_space().dim()];
        env.reset(Some(seed), &ResetOptions::default(), &mut obs)?;
        Ok(Self {
            agent,
            buffer,
            noise: Noise::new(config.noise, env.action_space().dim()),
            rng,
            env,
            obs,
            step: 0,
            episode: 0,
            episode_return: 0.0,
            episode_len: 0,
            evaluations: 0,
        })
    }
}

/// Runs deterministic evaluation episodes of `agent` on a copy of `env` with seeds
/// `seed, seed + 1, ...`.
pub fn evaluate<E: Env + Clone>(agent: &mut Agent, env: &E, episodes: u32, seed: u64) -> Result<Vec<f64>> {
    Ok(evaluate_episodes(agent, env, episodes, seed)?.into_iter().map(|(r, _)| r).collect())
}

/// As [`evaluate`], with each episode's success and metrics beside its return.
pub fn evaluate_episodes<E: Env + Clone>(
    agent: &mut Agent,
    env: &E,
    episodes: u32,
    seed: u64,
) -> Result<Vec<(f64, EpisodeInfo)>> {
    let k = env.shared_agents().max(1);
    evaluate_episodes_with(&mut env.clone(), episodes, seed, |obs, action| {
        act_rows(k, obs, action, |o, a| agent.act(o, a))
    })
}

/// Applies a one-agent `act` to each of the `k` rows of a joint observation and action.
pub fn act_rows(k: usize, obs: &[f32], action: &mut [f32], mut act: impl FnMut(&[f32], &mut [f32])) {
    if k <= 1 {
        return act(obs, action);
    }
    let (od, ad) = (obs.len() / k, action.len() / k);
    for (o, a) in obs.chunks_exact(od).zip(action.chunks_exact_mut(ad)) {
        act(o, a);
    }
}

/// Runs `episodes` episodes of `env` with seeds `seed, seed + 1, ...`, choosing each action
/// with `act(observation, action)`; returns every episode's return. Training's periodic
/// evaluation and `uav eval` (which acts with a loaded policy file) share it.
pub fn evaluate_with<E: Env>(
    env: &mut E,
    episodes: u32,
    seed: u64,
    act: impl FnMut(&[f32], &mut [f32]),
) -> Result<Vec<f64>> {
    Ok(evaluate_episodes_with(env, episodes, seed, act)?.into_iter().map(|(r, _)| r).collect())
}

/// As [`evaluate_with`], with each episode's [`Env::episode_info`] beside its return.
pub fn evaluate_episodes_with<E: Env>(
    env: &mut E,
    episodes: u32,
    seed: u64,
    mut act: impl FnMut(&[f32], &mut [f32]),
) -> Result<Vec<(f64, EpisodeInfo)>> {
    let mut obs = vec![0.0; env.observation_space().dim()];
    let mut action = vec![0.0; env.action_space().dim()];
    let mut returns = Vec::with_capacity(episodes as usize);
    for i in 0..episodes {
        env.reset(Some(seed + u64::from(i)), &ResetOptions::default(), &mut obs)?;
        let mut total = 0.0;
        loop {
            act(&obs, &mut action);
            let out = env.step(&action, &mut obs);
            total += out.reward;
            if out.done() {
                break;
            }
        }
        returns.push((total, env.episode_info()));
    }
    Ok(returns)
}

fn diverged(step: u64, what: String) -> RlError {
    RlError::Diverged { step, what }
}

/// Runs the loop until `config.total_steps` steps or `config.max_episodes` episodes,
/// whichever comes first (or until the observer stops it). Returns whether the run
/// completed.
pub fn train<E: Env + Clone>(
    state: &mut TrainState<E>,
    config: &TrainConfig,
    observer: &mut impl TrainObserver<E>,
) -> Result<bool> {
    config.validate()?;
    let (od, ad, k) = agent_dims(&state.env)?;
    let space = state.env.action_space();
    let mut action = vec![0.0f32; space.dim()];
    let mut next_obs = vec![0.0f32; state.obs.len()];
    let mut batch = Batch::default();
    let mut td_abs = Vec::new();
    let mut last_update = None;
    let episodes_done = |s: &TrainState<E>| config.max_episodes > 0 && s.episode >= config.max_episodes;
    if state.episode_len == 0 && !episodes_done(state) && state.step < config.total_steps {
        observer.on_episode_start(&state.env, state.episode, state.step)?;
    }
    while state.step < config.total_steps && !episodes_done(state) {
        // Act: uniform random actions until learning starts, then the exploring policy.
        if state.step < config.learning_starts {
            match &space {
                Space::Discrete { n } => action.iter_mut().for_each(|a| *a = state.rng.random_range(0..*n) as f32),
                Space::Box { .. } => action.iter_mut().for_each(|a| *a = state.rng.random_range(-1.0..=1.0)),
            }
        } else {
            // Each agent's row from the shared policy; added noise is one process over all
            // rows of the joint action.
            let (agent, rng) = (&mut state.agent, &mut state.rng);
            match agent.exploration() {
                Exploration::Sampled => act_rows(k, &state.obs, &mut action, |o, a| agent.explore(o, a, rng)),
                Exploration::AddedNoise => {
                    act_rows(k, &state.obs, &mut action, |o, a| agent.act(o, a));
                    state.noise.perturb(&mut action, rng);
                }
            }
        }
        if let Some(i) = action.iter().position(|a| !a.is_finite()) {
            return Err(diverged(state.step, format!("the policy's action {i} is {}", action[i])));
        }
        let out = state.env.step(&action, &mut next_obs);
        if !out.reward.is_finite() {
            return Err(diverged(state.step, format!("the reward is {}", out.reward)));
        }
        if let Some(i) = next_obs.iter().position(|o| !o.is_finite()) {
            return Err(diverged(state.step, format!("observation {i} is {}", next_obs[i])));
        }
        if k == 1 {
            state.buffer.push(&state.obs, &action, out.reward as f32, &next_obs, out.terminated);
        } else {
            let outcomes = state.env.agent_outcomes();
            for i in 0..k {
                let o = outcomes.get(i).copied().unwrap_or_default();
                state.buffer.push(
                    &state.obs[i * od..(i + 1) * od],
                    &action[i * ad..(i + 1) * ad],
                    o.reward as f32,
                    &next_obs[i * od..(i + 1) * od],
                    o.terminated,
                );
            }
        }
        state.step += 1;
        state.episode_return += out.reward;
        state.episode_len += 1;
        observer.on_step(&state.env, state.step)?;
        if out.done() {
            let info = state.env.episode_info();
            state.buffer.end_episode(&info.metrics);
            observer.on_episode(&EpisodeRecord {
                episode: state.episode,
                step: state.step,
                episode_return: state.episode_return,
                length: state.episode_len,
                terminated: out.terminated,
                last_update,
                info,
                buffer_figure: state.buffer.adaptive_figure(),
            })?;
            state.episode += 1;
            state.episode_return = 0.0;
            state.episode_len = 0;
            state.noise.reset();
            state.env.reset(None, &ResetOptions::default(), &mut state.obs)?;
            if !episodes_done(state) && state.step < config.total_steps {
                observer.on_episode_start(&state.env, state.episode, state.step)?;
            }
        } else {
            std::mem::swap(&mut state.obs, &mut next_obs);
        }

        // Learn.
        if state.step > config.learning_starts && state.step.is_multiple_of(config.train_freq) {
            for _ in 0..config.gradient_steps {
                state.buffer.sample(config.batch_size, &mut state.rng, &mut batch);
                let stats = state.agent.update(&batch, &mut state.rng, &mut td_abs);
                let actor = stats.actor_loss.unwrap_or(0.0);
                if !(stats.critic_loss.is_finite() && actor.is_finite()) {
                    return Err(diverged(
                        state.step,
                        format!("the critic loss is {} and the actor loss {actor}", stats.critic_loss),
                    ));
                }
                last_update = Some(stats);
                if state.buffer.wants_td() {
                    state.buffer.after_update(&batch, &td_abs);
                }
            }
        }

        // Evaluate and checkpoint.
        let last = state.step == config.total_steps || episodes_done(state);
        let by_episodes =
            config.eval_every_episodes > 0 && out.done() && state.episode.is_multiple_of(config.eval_every_episodes);
        if (config.eval_every > 0 && state.step.is_multiple_of(config.eval_every)) || by_episodes || last {
            let first_seed = if config.eval_fixed_seeds {
                config.eval_seed
            } else {
                config.eval_seed + state.evaluations * u64::from(config.eval_episodes)
            };
            let flown = evaluate_episodes(&mut state.agent, &state.env, config.eval_episodes, first_seed)?;
            let returns: Vec<f64> = flown.iter().map(|(r, _)| *r).collect();
            if let Some(r) = returns.iter().find(|r| !r.is_finite()) {
                return Err(diverged(state.step, format!("an evaluation return is {r}")));
            }
            let successes = flown.iter().filter_map(|(_, info)| info.success).collect();
            state.evaluations += 1;
            observer.on_eval(&EvalRecord { step: state.step, episode: state.episode, returns, successes })?;
        }
        let stop = observer.should_stop(state);
        if (config.checkpoint_every > 0 && state.step.is_multiple_of(config.checkpoint_every)) || last || stop {
            observer.on_checkpoint(state)?;
        }
        if stop {
            return Ok(false);
        }
    }
    Ok(true)
}
