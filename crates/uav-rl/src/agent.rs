//! The learners a trainer can drive, behind one type so checkpoints and policy files
//! treat them alike.
//!
//! A discrete action travels as its index in `f32` (an action of width 1), so DQN shares
//! the trainer, the replay buffers and the policy file with the actor-critic learners.

use serde::{Deserialize, Serialize};

use crate::algo::{Ddpg, Dqn, Sac, Td3};
use crate::nn::Mlp;
use crate::noise::Noise;
use crate::policy::PolicyHead;
use crate::replay::Batch;

/// An off-policy actor-critic learner. Boxed: the learners are large and differ in size.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Agent {
    /// DDPG (Algorithm 3).
    Ddpg(Box<Ddpg>),
    /// TD3 (Algorithm 4).
    Td3(Box<Td3>),
    /// SAC (Algorithm 6).
    Sac(Box<Sac>),
    /// DQN on a discrete action set (the thesis's point of comparison in section 4.1).
    Dqn(Box<Dqn>),
}

/// Figures of one gradient update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UpdateStats {
    /// The critic loss (summed over twin critics).
    pub critic_loss: f32,
    /// The actor loss, when the actor was updated.
    pub actor_loss: Option<f32>,
}

impl Agent {
    /// The algorithm's name as the command line spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Agent::Ddpg(_) => "ddpg",
            Agent::Td3(_) => "td3",
            Agent::Sac(_) => "sac",
            Agent::Dqn(_) => "dqn",
        }
    }

    /// The deterministic action in `[-1, 1]` (what evaluation and the policy file use).
    pub fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        match self {
            Agent::Ddpg(a) => a.act(obs, action),
            Agent::Td3(a) => a.act(obs, action),
            Agent::Sac(a) => a.act_deterministic(obs, action),
            Agent::Dqn(a) => action[0] = a.greedy(obs) as f32,
        }
    }

    /// The exploratory action: the deterministic action plus exploration noise for DDPG
    /// and TD3; a sample of the stochastic policy for SAC (which needs no added noise);
    /// epsilon-greedy for DQN.
    pub fn explore(&mut self, obs: &[f32], action: &mut [f32], noise: &mut Noise, rng: &mut impl rand::Rng) {
        match self {
            Agent::Sac(a) => a.act_stochastic(obs, rng, action),
            Agent::Dqn(a) => action[0] = a.act(obs, rng) as f32,
            _ => {
                self.act(obs, action);
                noise.perturb(action, rng);
            }
        }
    }

    /// Whether [`Agent::update`] reports per-row TD errors (what prioritized buffers and
    /// DERB need). SAC does not.
    pub fn reports_td(&self) -> bool {
        !matches!(self, Agent::Sac(_))
    }

    /// One gradient update on `batch`; `td_abs` receives each row's `|TD|` where
    /// [`Agent::reports_td`].
    pub fn update(&mut self, batch: &Batch, rng: &mut impl rand::Rng, td_abs: &mut Vec<f32>) -> UpdateStats {
        match self {
            Agent::Ddpg(a) => {
                let l = a.update(batch, td_abs);
                UpdateStats { critic_loss: l.critic, actor_loss: Some(l.actor) }
            }
            Agent::Td3(a) => {
                let l = a.update(batch, rng);
                td_abs.clear();
                td_abs.extend_from_slice(a.last_td_abs());
                UpdateStats { critic_loss: l.critic, actor_loss: l.actor }
            }
            Agent::Sac(a) => {
                let l = a.update(batch, rng);
                UpdateStats { critic_loss: l.critic, actor_loss: Some(l.actor) }
            }
            Agent::Dqn(a) => {
                let l = a.update(batch, td_abs);
                UpdateStats { critic_loss: l.loss, actor_loss: None }
            }
        }
    }

    /// The actor network (DQN's Q-network), as the policy file stores it.
    pub fn actor(&self) -> &Mlp {
        match self {
            Agent::Ddpg(a) => &a.actor,
            Agent::Td3(a) => &a.actor,
            Agent::Sac(a) => &a.actor,
            Agent::Dqn(a) => &a.q,
        }
    }

    /// How the actor's output becomes an action.
    pub fn head(&self) -> PolicyHead {
        match self {
            Agent::Sac(_) => PolicyHead::SquashedGaussianMean,
            Agent::Dqn(_) => PolicyHead::Argmax,
            _ => PolicyHead::Deterministic,
        }
    }
}
