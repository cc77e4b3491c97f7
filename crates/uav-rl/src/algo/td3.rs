//! TD3 (Fujimoto et al., 2018; the thesis's Algorithm 4): clipped double Q-learning,
//! delayed policy updates and target policy smoothing, read top to bottom in the order of
//! the pseudo-code.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::config::{check_actor_critic, invalid};
use super::td3_bc;
use crate::error::Result;
use crate::learner::{Exploration, Learner, UpdateStats};
use crate::nn::{Activation, Adam, AdamConfig, CriticPass, Mlp, Tape, concat_rows, sizes};
use crate::policy::PolicyHead;
use crate::replay::Batch;

/// TD3's hyperparameters. Defaults are the thesis's (section 4.2: three hidden layers of
/// 32, lr 1e-3, gamma 0.98, tau 0.003) and TD3's own (policy delay 2, target noise 0.2
/// clipped at 0.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Td3Config {
    /// Hidden widths of the actor. Default [32, 32, 32].
    pub actor_hidden: Vec<usize>,
    /// Hidden widths of each critic. Default [32, 32, 32].
    pub critic_hidden: Vec<usize>,
    /// Actor learning rate. Default 1e-3.
    pub actor_lr: f32,
    /// Critic learning rate. Default 1e-3.
    pub critic_lr: f32,
    /// Discount factor. Default 0.98.
    pub gamma: f32,
    /// Polyak rate of the target networks. Default 0.003.
    pub tau: f32,
    /// Critic updates per actor (and target) update. Default 2.
    pub policy_delay: u32,
    /// Standard deviation of the target policy smoothing noise (normalised action units).
    /// Default 0.2.
    pub target_noise: f32,
    /// Clip of the smoothing noise. Default 0.5.
    pub target_noise_clip: f32,
    /// TD3+BC's α (Fujimoto and Gu, 2021): when above zero the actor minimises
    /// `−(α / mean|Q1|) Q1(s, mu(s)) + |mu(s) − a|²`, `a` the replayed action, which keeps
    /// the policy near the behaviour it learns from (the landing task's polishing of a
    /// cloned actor; see [`td3_bc`]). Default 0: plain TD3.
    pub bc_weight: f32,
}

impl Default for Td3Config {
    fn default() -> Self {
        Self {
            actor_hidden: vec![32, 32, 32],
            critic_hidden: vec![32, 32, 32],
            actor_lr: 1e-3,
            critic_lr: 1e-3,
            gamma: 0.98,
            tau: 0.003,
            policy_delay: 2,
            target_noise: 0.2,
            target_noise_clip: 0.5,
            bc_weight: 0.0,
        }
    }
}

impl Td3Config {
    /// Checks every value, naming the key (as `td3.KEY`) when one is out of range.
    pub fn validate(&self) -> Result<()> {
        let hidden = [&self.actor_hidden[..], &self.critic_hidden[..]];
        check_actor_critic("td3", hidden, [self.actor_lr, self.critic_lr], self.gamma, self.tau)?;
        if self.policy_delay == 0 {
            return Err(invalid("td3.policy_delay", 0, "an integer >= 1"));
        }
        if !(self.target_noise >= 0.0 && self.target_noise_clip >= 0.0) {
            return Err(invalid("td3.target_noise", self.target_noise, "numbers >= 0"));
        }
        Ok(())
    }
}

/// Scratch buffers reused by every update, so an update allocates nothing once warm.
/// They hold no state between updates, so checkpoints leave them out.
#[derive(Debug, Clone, Default)]
struct Scratch {
    tape_a: Tape,
    /// One pass per critic; the first's `td_abs` is what [`Td3::last_td_abs`] reports.
    q: [CriticPass; 2],
    next_actions: Vec<f32>,
    critic_in: Vec<f32>,
    target_q: Vec<f32>,
    d_action: Vec<f32>,
    grad_a: Vec<f32>,
}

/// The TD3 learner: an actor, twin critics, their targets and optimisers.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Td3 {
    /// The configuration.
    pub config: Td3Config,
    /// The deterministic policy `mu(s)` with a tanh output in `[-1, 1]`.
    pub actor: Mlp,
    actor_target: Mlp,
    critics: [Mlp; 2],
    critic_targets: [Mlp; 2],
    actor_opt: Adam,
    critic_opts: [Adam; 2],
    updates: u64,
    obs_dim: usize,
    act_dim: usize,
    #[serde(skip)]
    scratch: Scratch,
}

/// Losses of one update, for logging.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Td3Losses {
    /// Sum of both critics' mean squared TD errors.
    pub critic: f32,
    /// `-mean Q1(s, mu(s))`, when the actor was updated this time.
    pub actor: Option<f32>,
}

impl Td3 {
    /// Initialises the networks (targets start as copies) from `rng`.
    pub fn new(config: Td3Config, obs_dim: usize, act_dim: usize, rng: &mut impl rand::Rng) -> Self {
        let actor = Mlp::new(&sizes(obs_dim, &config.actor_hidden, act_dim), Activation::Relu, Activation::Tanh, rng);
        let critic_sizes = sizes(obs_dim + act_dim, &config.critic_hidden, 1);
        let q1 = Mlp::new(&critic_sizes, Activation::Relu, Activation::Identity, rng);
        let q2 = Mlp::new(&critic_sizes, Activation::Relu, Activation::Identity, rng);
        let adam = |lr: f32, n: usize| Adam::new(AdamConfig { lr, ..AdamConfig::default() }, n);
        Self {
            actor_opt: adam(config.actor_lr, actor.params().len()),
            critic_opts: [adam(config.critic_lr, q1.params().len()), adam(config.critic_lr, q2.params().len())],
            actor_target: actor.clone(),
            critic_targets: [q1.clone(), q2.clone()],
            critics: [q1, q2],
            actor,
            config,
            updates: 0,
            obs_dim,
            act_dim,
            scratch: Scratch::default(),
        }
    }

    /// A learner whose actor (and actor target) start as `actor`, e.g. one cloned from
    /// demonstrations, with freshly initialised critics (TILT's step 2, Algorithm 5).
    pub fn with_actor(config: Td3Config, actor: Mlp, rng: &mut impl rand::Rng) -> Self {
        let (obs_dim, act_dim) = (actor.inputs(), actor.outputs());
        let mut td3 = Self::new(config, obs_dim, act_dim, rng);
        td3.actor_opt =
            Adam::new(AdamConfig { lr: td3.config.actor_lr, ..AdamConfig::default() }, actor.params().len());
        td3.actor_target = actor.clone();
        td3.actor = actor;
        td3
    }

    /// Gradient updates done so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The deterministic action `mu(obs)` in `[-1, 1]`.
    pub fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        self.actor.predict(obs, &mut self.scratch.tape_a, action);
    }

    /// `|y - Q1(s, a)|` of every row of the last update, before it (eq. 4.53 with the
    /// clipped double-Q target; the first critic's error is the one prioritized replay
    /// ranks by, as the thesis prints a single `Q`).
    pub fn last_td_abs(&self) -> &[f32] {
        &self.scratch.q[0].td_abs
    }

    /// One TD3 update on a sampled batch (lines 8-15 of Algorithm 4).
    pub fn update(&mut self, batch: &Batch, rng: &mut impl rand::Rng) -> Td3Losses {
        self.update_with(batch, rng, true)
    }

    /// A critic-only update: the critics regress toward the clipped double-Q target of the
    /// current actor, which stays as it is (so does its target), and the critic targets
    /// follow the critics. Used to fit fresh critics to a given actor before its own
    /// updates start; the update counter does not advance.
    pub fn update_critics(&mut self, batch: &Batch, rng: &mut impl rand::Rng) -> f32 {
        let l = self.update_with(batch, rng, false);
        self.updates -= 1;
        l.critic
    }

    fn update_with(&mut self, batch: &Batch, rng: &mut impl rand::Rng, train_actor: bool) -> Td3Losses {
        let n = batch.len;
        let (od, ad) = (self.obs_dim, self.act_dim);
        let c = &self.config;
        let s = &mut self.scratch;

        // Target policy smoothing: a' = clip(mu'(s') + clip(eps, -c, c), -1, 1).
        self.actor_target.forward(&batch.next_obs, n, &mut s.tape_a);
        s.next_actions.clear();
        s.next_actions.extend_from_slice(s.tape_a.output());
        for a in s.next_actions.iter_mut() {
            let eps: f32 = StandardNormal.sample(rng);
            let eps = (eps * c.target_noise).clamp(-c.target_noise_clip, c.target_noise_clip);
            *a = (*a + eps).clamp(-1.0, 1.0);
        }

        // Clipped double Q target: y = r + gamma (1 - terminated) min(Q1'(s', a'), Q2'(s', a')).
        concat_rows(&batch.next_obs, od, &s.next_actions, ad, n, &mut s.critic_in);
        s.target_q.clear();
        s.target_q.extend_from_slice(s.q[0].forward(&self.critic_targets[0], &s.critic_in));
        let q2 = s.q[1].forward(&self.critic_targets[1], &s.critic_in);
        for (i, (y, &q2)) in s.target_q.iter_mut().zip(q2).enumerate() {
            *y = batch.rewards[i] + c.gamma * (1.0 - batch.terminated[i]) * y.min(q2);
        }

        // Critic regression toward y on (s, a), each critic with its own optimiser.
        concat_rows(&batch.obs, od, &batch.actions, ad, n, &mut s.critic_in);
        let mut critic_loss = 0.0;
        for k in 0..2 {
            let (critic, opt) = (&mut self.critics[k], &mut self.critic_opts[k]);
            s.q[k].regress(critic, opt, &s.critic_in, &s.target_q, &batch.weights, &mut critic_loss);
        }
        self.updates += 1;

        // Delayed policy update: every `policy_delay` critic updates, ascend Q1(s, mu(s))
        // (plus TD3+BC's cloning term when it is on), then move every target network
        // toward its online network.
        let mut actor_loss = None;
        if train_actor && self.updates.is_multiple_of(u64::from(c.policy_delay.max(1))) {
            self.actor.forward(&batch.obs, n, &mut s.tape_a);
            concat_rows(&batch.obs, od, s.tape_a.output(), ad, n, &mut s.critic_in);
            let mut loss = s.q[0].ascend(&self.critics[0], &s.critic_in, ad, &mut s.d_action);
            if c.bc_weight > 0.0 {
                let (q, pi) = (s.q[0].tape.output(), s.tape_a.output());
                loss = td3_bc::add_bc_term(c.bc_weight, q, pi, &batch.actions, &mut s.d_action, loss);
            }
            actor_loss = Some(loss);
            s.grad_a.clear();
            s.grad_a.resize(self.actor.params().len(), 0.0);
            self.actor.backward(&batch.obs, &mut s.tape_a, &s.d_action, Some(&mut s.grad_a), None);
            self.actor_opt.step(self.actor.params_mut(), &s.grad_a);

            self.actor_target.soft_update_from(&self.actor, c.tau);
            for k in 0..2 {
                self.critic_targets[k].soft_update_from(&self.critics[k], c.tau);
            }
        }
        if !train_actor {
            for k in 0..2 {
                self.critic_targets[k].soft_update_from(&self.critics[k], c.tau);
            }
        }
        Td3Losses { critic: critic_loss, actor: actor_loss }
    }
}

impl Learner for Td3 {
    fn name(&self) -> &'static str {
        "td3"
    }

    fn discrete_actions(&self) -> bool {
        false
    }

    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        Td3::act(self, obs, action);
    }

    fn exploration(&self) -> Exploration {
        Exploration::AddedNoise
    }

    fn update(&mut self, batch: &Batch, rng: &mut ChaCha8Rng, td_abs: &mut Vec<f32>) -> UpdateStats {
        let l = Td3::update(self, batch, rng);
        td_abs.clear();
        td_abs.extend_from_slice(self.last_td_abs());
        UpdateStats { critic_loss: l.critic, actor_loss: l.actor }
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
