//! DDPG (Lillicrap et al., 2016; the thesis's Algorithm 3): one critic regressed on the
//! one-step target of the target networks, and an actor that ascends the critic.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::config::check_actor_critic;
use crate::error::Result;
use crate::learner::{Exploration, Learner, UpdateStats};
use crate::nn::{Activation, Adam, AdamConfig, CriticPass, Mlp, Tape, concat_rows, sizes};
use crate::policy::PolicyHead;
use crate::replay::Batch;

/// DDPG's hyperparameters; defaults are the thesis's (section 4.1: three hidden layers of
/// 32, lr 1e-3, gamma 0.98, tau 0.003).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DdpgConfig {
    /// Hidden widths of the actor. Default [32, 32, 32].
    pub actor_hidden: Vec<usize>,
    /// Hidden widths of the critic. Default [32, 32, 32].
    pub critic_hidden: Vec<usize>,
    /// Actor learning rate. Default 1e-3.
    pub actor_lr: f32,
    /// Critic learning rate. Default 1e-3.
    pub critic_lr: f32,
    /// Discount factor. Default 0.98.
    pub gamma: f32,
    /// Polyak rate of the target networks. Default 0.003.
    pub tau: f32,
}

impl Default for DdpgConfig {
    fn default() -> Self {
        Self {
            actor_hidden: vec![32, 32, 32],
            critic_hidden: vec![32, 32, 32],
            actor_lr: 1e-3,
            critic_lr: 1e-3,
            gamma: 0.98,
            tau: 0.003,
        }
    }
}

impl DdpgConfig {
    /// Checks every value, naming the key (as `ddpg.KEY`) when one is out of range.
    pub fn validate(&self) -> Result<()> {
        let hidden = [&self.actor_hidden[..], &self.critic_hidden[..]];
        check_actor_critic("ddpg", hidden, [self.actor_lr, self.critic_lr], self.gamma, self.tau)
    }
}

/// Scratch buffers reused by every update; they hold no state between updates, so
/// checkpoints leave them out.
#[derive(Debug, Clone, Default)]
struct Scratch {
    tape_a: Tape,
    q: CriticPass,
    critic_in: Vec<f32>,
    target_q: Vec<f32>,
    d_action: Vec<f32>,
    grad_a: Vec<f32>,
}

/// The DDPG learner.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Ddpg {
    /// The configuration.
    pub config: DdpgConfig,
    /// The deterministic policy `mu(s)` with a tanh output in `[-1, 1]`.
    pub actor: Mlp,
    actor_target: Mlp,
    critic: Mlp,
    critic_target: Mlp,
    actor_opt: Adam,
    critic_opt: Adam,
    updates: u64,
    obs_dim: usize,
    act_dim: usize,
    #[serde(skip)]
    scratch: Scratch,
}

/// Losses of one update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DdpgLosses {
    /// The critic's mean squared TD error.
    pub critic: f32,
    /// `-mean Q(s, mu(s))`.
    pub actor: f32,
    /// `|y - Q(s, a)|` per row of the batch, before the update (for buffers that rank
    /// transitions by TD error).
    pub mean_abs_td: f32,
}

impl Ddpg {
    /// Initialises the networks (targets start as copies) from `rng`.
    pub fn new(config: DdpgConfig, obs_dim: usize, act_dim: usize, rng: &mut impl rand::Rng) -> Self {
        let actor = Mlp::new(&sizes(obs_dim, &config.actor_hidden, act_dim), Activation::Relu, Activation::Tanh, rng);
        let critic_sizes = sizes(obs_dim + act_dim, &config.critic_hidden, 1);
        let critic = Mlp::new(&critic_sizes, Activation::Relu, Activation::Identity, rng);
        Self {
            actor_opt: Adam::new(AdamConfig { lr: config.actor_lr, ..AdamConfig::default() }, actor.params().len()),
            critic_opt: Adam::new(AdamConfig { lr: config.critic_lr, ..AdamConfig::default() }, critic.params().len()),
            actor_target: actor.clone(),
            critic_target: critic.clone(),
            actor,
            critic,
            config,
            updates: 0,
            obs_dim,
            act_dim,
            scratch: Scratch::default(),
        }
    }

    /// Gradient updates done so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The deterministic action `mu(obs)` in `[-1, 1]`.
    pub fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        self.actor.predict(obs, &mut self.scratch.tape_a, action);
    }

    /// One DDPG update on a sampled batch; `td_abs` receives `|y - Q(s, a)|` per row.
    pub fn update(&mut self, batch: &Batch, td_abs: &mut Vec<f32>) -> DdpgLosses {
        let n = batch.len;
        let (od, ad) = (self.obs_dim, self.act_dim);
        let c = &self.config;
        let s = &mut self.scratch;

        // Target: y = r + gamma (1 - terminated) Q'(s', mu'(s')).
        self.actor_target.forward(&batch.next_obs, n, &mut s.tape_a);
        concat_rows(&batch.next_obs, od, s.tape_a.output(), ad, n, &mut s.critic_in);
        s.target_q.clear();
        for (i, &q) in s.q.forward(&self.critic_target, &s.critic_in).iter().enumerate() {
            s.target_q.push(batch.rewards[i] + c.gamma * (1.0 - batch.terminated[i]) * q);
        }

        // Critic: minimise the (importance-weighted) mean squared TD error.
        concat_rows(&batch.obs, od, &batch.actions, ad, n, &mut s.critic_in);
        let mut critic_loss = 0.0;
        s.q.regress(
            &mut self.critic,
            &mut self.critic_opt,
            &s.critic_in,
            &s.target_q,
            &batch.weights,
            &mut critic_loss,
        );
        td_abs.clear();
        td_abs.extend_from_slice(&s.q.td_abs);

        // Actor: ascend Q(s, mu(s)) through the critic's input gradient.
        self.actor.forward(&batch.obs, n, &mut s.tape_a);
        concat_rows(&batch.obs, od, s.tape_a.output(), ad, n, &mut s.critic_in);
        let actor_loss = s.q.ascend(&self.critic, &s.critic_in, ad, &mut s.d_action);
        s.grad_a.clear();
        s.grad_a.resize(self.actor.params().len(), 0.0);
        self.actor.backward(&batch.obs, &mut s.tape_a, &s.d_action, Some(&mut s.grad_a), None);
        self.actor_opt.step(self.actor.params_mut(), &s.grad_a);

        // Targets follow slowly.
        self.actor_target.soft_update_from(&self.actor, c.tau);
        self.critic_target.soft_update_from(&self.critic, c.tau);
        self.updates += 1;
        let mean_abs_td = td_abs.iter().sum::<f32>() / n.max(1) as f32;
        DdpgLosses { critic: critic_loss, actor: actor_loss, mean_abs_td }
    }
}

impl Learner for Ddpg {
    fn name(&self) -> &'static str {
        "ddpg"
    }

    fn discrete_actions(&self) -> bool {
        false
    }

    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        Ddpg::act(self, obs, action);
    }

    fn exploration(&self) -> Exploration {
        Exploration::AddedNoise
    }

    fn update(&mut self, batch: &Batch, _rng: &mut ChaCha8Rng, td_abs: &mut Vec<f32>) -> UpdateStats {
        let l = Ddpg::update(self, batch, td_abs);
        UpdateStats { critic_loss: l.critic, actor_loss: Some(l.actor) }
    }

    fn reports_td(&self) -> bool {
        true
    }

    fn actor(&self) -> &Mlp {
        &self.actor
    }

    fn head(&self) -> PolicyHead {
        PolicyHead::Deterministic
    }
}
