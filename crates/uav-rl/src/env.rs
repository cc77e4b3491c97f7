//! The environment interface, with Gymnasium's semantics.
//!
//! `reset` starts an episode (optionally from an exact state), `step` applies an action
//! and reports the observation, the reward, and the two ways an episode ends:
//! `terminated` (the MDP reached a terminal state: do not bootstrap) and `truncated`
//! (a time limit or other cut outside the MDP: bootstrap from the next state).

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::layout::Layout;
use crate::telemetry::{Frame, Geometry};

/// A space of observations or actions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Space {
    /// A box of `f32` values with elementwise bounds.
    Box {
        /// Lower bounds.
        low: Vec<f32>,
        /// Upper bounds.
        high: Vec<f32>,
    },
    /// `n` discrete choices `0..n`.
    Discrete {
        /// The number of choices.
        n: usize,
    },
}

impl Space {
    /// A box with the same bounds on every one of `dim` entries.
    pub fn uniform_box(dim: usize, low: f32, high: f32) -> Self {
        Space::Box { low: vec![low; dim], high: vec![high; dim] }
    }

    /// The number of `f32` values an element of this space takes (1 for discrete).
    pub fn dim(&self) -> usize {
        match self {
            Space::Box { low, .. } => low.len(),
            Space::Discrete { .. } => 1,
        }
    }

    /// Whether `x` lies in the space (a discrete action is its index as `f32`).
    pub fn contains(&self, x: &[f32]) -> bool {
        match self {
            Space::Box { low, high } => {
                x.len() == low.len() && x.iter().zip(low).zip(high).all(|((v, l), h)| *v >= *l && *v <= *h)
            }
            Space::Discrete { n } => x.len() == 1 && x[0] >= 0.0 && x[0].fract() == 0.0 && (x[0] as usize) < *n,
        }
    }
}

/// What one step reports besides the observation, which is written into the caller's buffer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// The reward of the transition.
    pub reward: f64,
    /// The episode reached a terminal state of the MDP.
    pub terminated: bool,
    /// The episode was cut (time limit) without reaching a terminal state.
    pub truncated: bool,
}

impl StepOutcome {
    /// Whether the episode is over for either reason.
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// What a task says about an episode beyond its return and length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EpisodeInfo {
    /// Whether the episode met the task's goal; `None` for tasks without one (Pendulum).
    pub success: Option<bool>,
    /// The task's episode metrics, in the order of [`Env::episode_metric_names`].
    pub metrics: Vec<f64>,
}

/// How to start an episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ResetOptions {
    /// Start from exactly this environment state (its layout is the task's
    /// [`Env::state`]); `None` draws the initial state from the task's distribution.
    pub state: Option<Vec<f64>>,
}

/// One agent's share of a step of an environment whose agents share a policy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AgentOutcome {
    /// The agent's reward.
    pub reward: f64,
    /// The agent's own MDP reached a terminal state (no bootstrap for its transition).
    pub terminated: bool,
}

/// A reinforcement-learning environment. Agents see actions in `[-1, 1]` per dimension
/// (or a discrete index); each task scales them to its physical range.
///
/// An environment may hold several agents that act through one shared policy (the four
/// followers of the formation task). It then reports their number in
/// [`Env::shared_agents`]: its observation and action are that many equal-width rows one
/// after the other, the spaces describe the whole (so that a Gymnasium user sees one
/// ordinary environment), the policy sees one row, and [`Env::agent_outcomes`] splits the
/// step's reward between the rows.
pub trait Env {
    /// The observation space.
    fn observation_space(&self) -> Space;
    /// The action space.
    fn action_space(&self) -> Space;
    /// Starts an episode. `seed` reseeds the environment's generator (as Gymnasium's
    /// `reset(seed=...)`); `None` continues its current stream. Writes the first
    /// observation into `obs`.
    fn reset(&mut self, seed: Option<u64>, options: &ResetOptions, obs: &mut [f32]) -> Result<()>;
    /// Applies `action` and writes the next observation into `obs`.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome;
    /// The full simulator state (what [`ResetOptions::state`] accepts).
    fn state(&self) -> Vec<f64>;
    /// Named scalars about the last step (Gymnasium's `info`): reward terms, errors,
    /// faults. Default: none.
    fn info(&self) -> &[(&'static str, f64)] {
        &[]
    }
    /// The names of the per-episode metrics [`Env::episode_info`] reports, e.g.
    /// `mean_cross_track_error_m`. Default: none.
    fn episode_metric_names(&self) -> Vec<&'static str> {
        Vec::new()
    }
    /// Success and metrics of the episode that has just ended (called once, after the
    /// step that reported `terminated` or `truncated`).
    fn episode_info(&self) -> EpisodeInfo {
        EpisodeInfo::default()
    }
    /// How many agents share one policy (see the trait's documentation). Default 1.
    fn shared_agents(&self) -> usize {
        1
    }
    /// Each agent's reward and termination of the last step, [`Env::shared_agents`]
    /// entries, when there is more than one agent. Default: none.
    fn agent_outcomes(&self) -> &[AgentOutcome] {
        &[]
    }
    /// The static scene of the current episode (obstacles, bounds, the desired path),
    /// valid after `reset` until the next one. Default: nothing.
    fn geometry(&self) -> Geometry {
        Geometry::default()
    }
    /// Fills `frame` (already cleared) with the bodies and scalars of the current state:
    /// after `reset`, the initial state; after `step`, the state it reached. Default: the
    /// [`Env::info`] scalars only; every task overrides it with its bodies and clock.
    fn telemetry(&self, frame: &mut Frame) {
        frame.scalars_from(self.info());
    }
    /// How a viewer should group the scalars [`Env::telemetry`] logs into plots (see
    /// [`crate::layout`]). Default: none declared, the viewers group them by unit.
    fn layout(&self) -> Layout {
        Layout::default()
    }
    /// The physical range that actions in `[-1, 1]` are scaled to, per dimension (for the
    /// policy file). Default: `[-1, 1]` itself.
    fn physical_action_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        let n = self.action_space().dim();
        (vec![-1.0; n], vec![1.0; n])
    }
}
