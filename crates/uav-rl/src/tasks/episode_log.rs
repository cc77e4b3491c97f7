//! What a checkpoint stores of an environment whose models keep their states private (the
//! quadrotor tasks: the cascade's integrals, gusts, sensor noise): not those states, but
//! what replays the episode to them. The simulation is deterministic, so rebuilding the
//! models and replaying the episode reproduces every state bit for bit.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::env::{Env, ResetOptions};
use crate::error::Result;

/// The generator as it was at the episode's reset, the exact start state if one was given,
/// and the actions since (three per step: the quadrotor tasks' accelerations).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeLog {
    started: bool,
    start_rng: ChaCha8Rng,
    start_state: Option<Vec<f64>>,
    actions: Vec<[f32; 3]>,
}

impl EpisodeLog {
    /// The log of an environment that has not been reset, its generator `rng`.
    pub fn new(rng: &ChaCha8Rng) -> Self {
        Self { started: false, start_rng: rng.clone(), start_state: None, actions: Vec::new() }
    }

    /// An episode starts with the generator `rng` (before the reset draws from it).
    pub fn reset(&mut self, rng: &ChaCha8Rng, state: Option<Vec<f64>>) {
        self.started = true;
        self.start_rng = rng.clone();
        self.start_state = state;
        self.actions.clear();
    }

    /// A step took `action`.
    pub fn step(&mut self, action: [f32; 3]) {
        self.actions.push(action);
    }

    /// What a checkpoint stores, `rng` being the environment's generator now: before the
    /// first reset that generator is the start (the current one is a function of the start
    /// and the actions after it, so it is not stored separately).
    pub fn snapshot(&self, rng: &ChaCha8Rng) -> Self {
        let mut s = self.clone();
        if !self.started {
            s.start_rng = rng.clone();
        }
        s
    }

    /// The generator to give a fresh environment before [`EpisodeLog::replay`].
    pub fn start_rng(&self) -> ChaCha8Rng {
        self.start_rng.clone()
    }

    /// Replays the logged episode on `env`, a fresh environment whose generator is
    /// [`EpisodeLog::start_rng`].
    pub fn replay<E: Env>(self, env: &mut E) -> Result<()> {
        if self.started {
            let mut obs = vec![0.0f32; env.observation_space().dim()];
            env.reset(None, &ResetOptions { state: self.start_state }, &mut obs)?;
            for a in &self.actions {
                env.step(a, &mut obs);
            }
        }
        Ok(())
    }
}
