//! SAC (Haarnoja et al., 2018, with the automatic temperature of their follow-up; the
//! thesis's Algorithm 6, section 5.1): a tanh-squashed Gaussian policy, twin critics with
//! Polyak-averaged targets, and a temperature tuned toward a target entropy. Read top to
//! bottom in the order of the pseudo-code: target, critics, policy, temperature, targets.
//!
//! # The policy
//!
//! The actor maps a state to `[mean | log_std]` (`2 |A|` outputs, no output activation).
//! `log_std` is clamped to `[-20, 2]`, the bounds of the authors' code and of
//! Stable-Baselines3; a clamped entry passes no gradient. An action is the reparameterised
//! sample of eq. 5.10, `a = tanh(u)`, `u = mean + exp(log_std) xi`, `xi ~ N(0, I)`, and its
//! log-density follows from the change of variables,
//!
//! `log pi(a|s) = sum_j [log N(u_j; mean_j, std_j) - log(1 - tanh(u_j)²)]`,
//!
//! with `log(1 - tanh(u)²)` computed as `2 (log 2 - u - softplus(-2u))`, which is exact
//! and finite for every `u` (no `eps` is added). The deterministic action is `tanh(mean)`.
//!
//! # Departures from the printed formulas
//!
//! - Eq. 5.7 and Algorithm 6 print the online critics `Q_{k_i}` inside the target `y`,
//!   while the algorithm's first lines build target critics `phi_tar,i` for exactly this
//!   purpose; `y` uses the target critics, as in Haarnoja et al.
//! - Eq. 5.13 prints `phi_tar <- rho phi_tar + (1 - rho) phi` with `rho << 1`, which
//!   would make the target a copy of the online network; section 5.3 gives the "smooth
//!   parameter" as 3e-3. That value is the rate toward the online network:
//!   `phi_tar <- (1 - tau) phi_tar + tau phi`, `tau = 0.003`.
//! - Algorithm 6 does not list the temperature step; eq. 5.12,
//!   `L(alpha) = E[-alpha log pi - alpha H_target]`, is minimised over `log alpha` (so
//!   `alpha = exp(log alpha)` stays positive), with its own Adam, after the policy step
//!   and from that step's samples, with `H_target = -|A|` by default. Its gradient with
//!   respect to `log alpha` is `-alpha (log pi + H_target)` (`temperature_loss = "alpha"`,
//!   the default). `temperature_loss = "log-alpha"` steps on `-(log pi + H_target)`
//!   instead, the gradient of `-log alpha (log pi + H_target)`, which is what
//!   Stable-Baselines3 and Haarnoja et al.'s own code minimise: the same fixed point
//!   (`E[log pi] = -H_target`), reached at a different pace, because Adam's moments see a
//!   gradient that does not shrink with `alpha`.
//! - Importance weights of a prioritised batch weight the critic loss only, as in TD3; the
//!   policy and temperature losses are plain means over the batch's states.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use super::config::{check_actor_critic, check_lr, invalid};
use crate::error::Result;
use crate::learner::{Exploration, Learner, UpdateStats};
use crate::nn::{Activation, Adam, AdamConfig, CriticPass, Mlp, Tape, concat_rows, sizes};
use crate::policy::PolicyHead;
use crate::replay::Batch;

/// Lower clamp of the policy's `log_std`.
pub const LOG_STD_MIN: f32 = -20.0;
/// Upper clamp of the policy's `log_std`.
pub const LOG_STD_MAX: f32 = 2.0;
const HALF_LOG_2PI: f32 = 0.918_938_5;

/// SAC's hyperparameters. Defaults are the thesis's (section 5.3: three hidden layers of
/// 32, lr 1e-3, gamma 0.98, smoothing 3e-3) and SAC's own (initial temperature 1, target
/// entropy `-|A|`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SacConfig {
    /// Hidden widths of the actor. Default [32, 32, 32].
    pub actor_hidden: Vec<usize>,
    /// Hidden widths of each critic. Default [32, 32, 32].
    pub critic_hidden: Vec<usize>,
    /// Actor learning rate. Default 1e-3.
    pub actor_lr: f32,
    /// Critic learning rate. Default 1e-3.
    pub critic_lr: f32,
    /// Learning rate of `log alpha`. Default 1e-3.
    pub alpha_lr: f32,
    /// Discount factor. Default 0.98.
    pub gamma: f32,
    /// Polyak rate of the target critics. Default 0.003.
    pub tau: f32,
    /// Temperature at the start. Default 1.0.
    pub initial_alpha: f32,
    /// Tune the temperature toward the target entropy (eq. 5.12); when false it stays at
    /// `initial_alpha`. Default true.
    pub autotune_alpha: bool,
    /// Target entropy in nats; `None` means `-|A|`. Default `None`.
    pub target_entropy: Option<f32>,
    /// Which gradient steps the temperature (see the module documentation). Default
    /// `alpha`, the gradient of eq. 5.12.
    pub temperature_loss: TemperatureLoss,
}

/// The loss whose gradient with respect to `log alpha` steps the temperature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TemperatureLoss {
    /// `-alpha (log pi + H_target)`, eq. 5.12: the gradient carries the factor `alpha`.
    #[default]
    Alpha,
    /// `-log alpha (log pi + H_target)`: the gradient is `-(log pi + H_target)`
    /// (Stable-Baselines3, Haarnoja et al.'s code).
    LogAlpha,
}

impl Default for SacConfig {
    fn default() -> Self {
        Self {
            actor_hidden: vec![32, 32, 32],
            critic_hidden: vec![32, 32, 32],
            actor_lr: 1e-3,
            critic_lr: 1e-3,
            alpha_lr: 1e-3,
            gamma: 0.98,
            tau: 0.003,
            initial_alpha: 1.0,
            autotune_alpha: true,
            target_entropy: None,
            temperature_loss: TemperatureLoss::Alpha,
        }
    }
}

impl SacConfig {
    /// Checks every value, naming the key (as `sac.KEY`) when one is out of range.
    pub fn validate(&self) -> Result<()> {
        let hidden = [&self.actor_hidden[..], &self.critic_hidden[..]];
        check_actor_critic("sac", hidden, [self.actor_lr, self.critic_lr], self.gamma, self.tau)?;
        check_lr("sac.alpha_lr".into(), self.alpha_lr)?;
        if !(self.initial_alpha.is_finite() && self.initial_alpha > 0.0) {
            return Err(invalid("sac.initial_alpha", self.initial_alpha, "a number > 0"));
        }
        Ok(())
    }

    /// The target entropy for an action space of `act_dim` dimensions.
    pub fn target_entropy_for(&self, act_dim: usize) -> f32 {
        self.target_entropy.unwrap_or(-(act_dim as f32))
    }
}

/// `log(1 - tanh(u)²)`, computed without cancellation for large `|u|`.
pub fn log1m_tanh_sq(u: f32) -> f32 {
    let softplus = |x: f32| x.max(0.0) + (-x.abs()).exp().ln_1p();
    2.0 * (std::f32::consts::LN_2 - u - softplus(-2.0 * u))
}

/// The log-density of `a = tanh(u)` when `u ~ N(mean, exp(log_std)²)`, for one dimension.
pub fn squashed_gaussian_log_prob(mean: f32, log_std: f32, u: f32) -> f32 {
    let z = (u - mean) / log_std.exp();
    -0.5 * z * z - log_std - HALF_LOG_2PI - log1m_tanh_sq(u)
}

/// From actor outputs `raw` (`[n, 2 ad]`) and noise `xi` (`[n, ad]`), writes the squashed
/// samples (`[n, ad]`) and their log-densities (`[n]`, summed over dimensions).
fn sample_rows(raw: &[f32], xi: &[f32], ad: usize, actions: &mut Vec<f32>, logp: &mut Vec<f32>) {
    actions.clear();
    logp.clear();
    for (r, x) in raw.chunks_exact(2 * ad).zip(xi.chunks_exact(ad)) {
        let mut lp = 0.0;
        for j in 0..ad {
            let ls = r[ad + j].clamp(LOG_STD_MIN, LOG_STD_MAX);
            let u = r[j] + ls.exp() * x[j];
            actions.push(u.tanh());
            // log N(u; mean, std) written with xi = (u - mean) / std, which is exact here.
            lp += -0.5 * x[j] * x[j] - ls - HALF_LOG_2PI - log1m_tanh_sq(u);
        }
        logp.push(lp);
    }
}

/// Scratch buffers reused by every update; they hold no state between updates, so
/// checkpoints leave them out.
#[derive(Debug, Clone, Default)]
struct Scratch {
    tape_a: Tape,
    /// One pass per critic: the minimum over the twins needs both alive at once.
    q: [CriticPass; 2],
    xi: Vec<f32>,
    actions: Vec<f32>,
    logp: Vec<f32>,
    critic_in: Vec<f32>,
    target_q: Vec<f32>,
    d_action: Vec<f32>,
    d_raw: Vec<f32>,
    grad_a: Vec<f32>,
}

/// The SAC learner: the stochastic actor, twin critics and their targets, the
/// temperature, and their optimisers.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Sac {
    /// The configuration.
    pub config: SacConfig,
    /// The policy network, outputs `[mean | log_std]` per action dimension.
    pub actor: Mlp,
    critics: [Mlp; 2],
    critic_targets: [Mlp; 2],
    log_alpha: [f32; 1],
    actor_opt: Adam,
    critic_opts: [Adam; 2],
    alpha_opt: Adam,
    updates: u64,
    obs_dim: usize,
    act_dim: usize,
    #[serde(skip)]
    scratch: Scratch,
}

/// Losses of one update, for logging.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SacLosses {
    /// Sum of both critics' (importance-weighted) mean squared errors.
    pub critic: f32,
    /// `mean(alpha log pi(a|s) - min_k Q_k(s, a))`, `a` sampled from the policy.
    pub actor: f32,
    /// `-alpha mean(log pi + H_target)` (eq. 5.12), before the temperature step.
    pub alpha_loss: f32,
    /// The temperature after the update.
    pub alpha: f32,
    /// `-mean log pi` of the policy's samples: an estimate of its entropy (nats).
    pub entropy: f32,
}

impl Sac {
    /// Initialises the networks (target critics start as copies) from `rng`.
    pub fn new(config: SacConfig, obs_dim: usize, act_dim: usize, rng: &mut impl rand::Rng) -> Self {
        let actor =
            Mlp::new(&sizes(obs_dim, &config.actor_hidden, 2 * act_dim), Activation::Relu, Activation::Identity, rng);
        let critic_sizes = sizes(obs_dim + act_dim, &config.critic_hidden, 1);
        let q1 = Mlp::new(&critic_sizes, Activation::Relu, Activation::Identity, rng);
        let q2 = Mlp::new(&critic_sizes, Activation::Relu, Activation::Identity, rng);
        let adam = |lr: f32, n: usize| Adam::new(AdamConfig { lr, ..AdamConfig::default() }, n);
        Self {
            actor_opt: adam(config.actor_lr, actor.params().len()),
            critic_opts: [adam(config.critic_lr, q1.params().len()), adam(config.critic_lr, q2.params().len())],
            alpha_opt: adam(config.alpha_lr, 1),
            log_alpha: [config.initial_alpha.ln()],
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

    /// Gradient updates done so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The temperature `alpha = exp(log alpha)`.
    pub fn alpha(&self) -> f32 {
        self.log_alpha[0].exp()
    }

    /// The deterministic action `tanh(mean(obs))` in `[-1, 1]` (for evaluation).
    pub fn act_deterministic(&mut self, obs: &[f32], action: &mut [f32]) {
        self.actor.forward(obs, 1, &mut self.scratch.tape_a);
        for (a, &m) in action.iter_mut().zip(self.scratch.tape_a.output()) {
            *a = m.tanh();
        }
    }

    /// A sampled action `tanh(mean + std xi)` in `[-1, 1]` (for exploration, line 6 of
    /// Algorithm 6).
    pub fn act_stochastic(&mut self, obs: &[f32], rng: &mut impl rand::Rng, action: &mut [f32]) {
        let s = &mut self.scratch;
        self.actor.forward(obs, 1, &mut s.tape_a);
        s.xi.clear();
        s.xi.extend((0..self.act_dim).map(|_| Distribution::<f32>::sample(&StandardNormal, rng)));
        sample_rows(s.tape_a.output(), &s.xi, self.act_dim, &mut s.actions, &mut s.logp);
        action.copy_from_slice(&s.actions);
    }

    /// One SAC update on a sampled batch (lines 11-15 of Algorithm 6, then eq. 5.12).
    pub fn update(&mut self, batch: &Batch, rng: &mut impl rand::Rng) -> SacLosses {
        let n = batch.len;
        let (od, ad) = (self.obs_dim, self.act_dim);
        let c = &self.config;
        let (gamma, tau, autotune, h_target) = (c.gamma, c.tau, c.autotune_alpha, c.target_entropy_for(ad));
        let alpha = self.alpha();

        // Target (eq. 5.7): a' ~ pi(.|s'),
        // y = r + gamma (1 - terminated) (min_k Q'_k(s', a') - alpha log pi(a'|s')).
        let s = &mut self.scratch;
        s.xi.clear();
        s.xi.extend((0..n * ad).map(|_| Distribution::<f32>::sample(&StandardNormal, rng)));
        self.actor.forward(&batch.next_obs, n, &mut s.tape_a);
        sample_rows(s.tape_a.output(), &s.xi, ad, &mut s.actions, &mut s.logp);
        concat_rows(&batch.next_obs, od, &s.actions, ad, n, &mut s.critic_in);
        s.q[0].forward(&self.critic_targets[0], &s.critic_in);
        s.q[1].forward(&self.critic_targets[1], &s.critic_in);
        s.target_q.clear();
        for i in 0..n {
            let q = s.q[0].tape.output()[i].min(s.q[1].tape.output()[i]);
            s.target_q.push(batch.rewards[i] + gamma * (1.0 - batch.terminated[i]) * (q - alpha * s.logp[i]));
        }

        // Critics (eqs. 5.8-5.9): both regress toward the shared y.
        concat_rows(&batch.obs, od, &batch.actions, ad, n, &mut s.critic_in);
        let mut critic_loss = 0.0;
        for k in 0..2 {
            let (critic, opt) = (&mut self.critics[k], &mut self.critic_opts[k]);
            s.q[k].regress(critic, opt, &s.critic_in, &s.target_q, &batch.weights, &mut critic_loss);
        }

        // Policy (eq. 5.11): descend mean(alpha log pi(a|s) - min_k Q_k(s, a)) with
        // a = tanh(mean + std xi) for fresh noise xi.
        let s = &mut self.scratch;
        s.xi.clear();
        s.xi.extend((0..n * ad).map(|_| Distribution::<f32>::sample(&StandardNormal, rng)));
        let actor_loss = self.actor_objective(&batch.obs, n, alpha);
        self.actor_opt.step(self.actor.params_mut(), &self.scratch.grad_a);

        // Temperature (eq. 5.12) from the samples of the policy step.
        let s = &self.scratch;
        let mean_logp = s.logp.iter().sum::<f32>() / n as f32;
        let alpha_loss = -alpha * (mean_logp + h_target);
        if autotune {
            let grad = match self.config.temperature_loss {
                // d/d(log alpha) of -alpha (log pi + H) is -alpha (log pi + H).
                TemperatureLoss::Alpha => alpha_loss,
                // d/d(log alpha) of -log alpha (log pi + H) is -(log pi + H).
                TemperatureLoss::LogAlpha => -(mean_logp + h_target),
            };
            self.alpha_opt.step(&mut self.log_alpha, &[grad]);
        }

        // Target critics follow slowly (eq. 5.13 with tau = 1 - rho).
        for k in 0..2 {
            self.critic_targets[k].soft_update_from(&self.critics[k], tau);
        }
        self.updates += 1;
        SacLosses { critic: critic_loss, actor: actor_loss, alpha_loss, alpha: self.alpha(), entropy: -mean_logp }
    }

    /// The policy loss `mean_i(alpha log pi(a_i|s_i) - min_k Q_k(s_i, a_i))` for the noise
    /// already in `scratch.xi`, with its gradient with respect to the actor's parameters
    /// left in `scratch.grad_a`. The gradient flows through the sample `a` (into the
    /// critics' input gradient) and through `log pi` (directly and through `u`).
    fn actor_objective(&mut self, obs: &[f32], n: usize, alpha: f32) -> f32 {
        let (od, ad) = (self.obs_dim, self.act_dim);
        let s = &mut self.scratch;
        self.actor.forward(obs, n, &mut s.tape_a);
        sample_rows(s.tape_a.output(), &s.xi, ad, &mut s.actions, &mut s.logp);
        concat_rows(obs, od, &s.actions, ad, n, &mut s.critic_in);
        s.q[0].forward(&self.critics[0], &s.critic_in);
        s.q[1].forward(&self.critics[1], &s.critic_in);

        // The minimum passes its gradient to the critic that attains it (Q1 on ties).
        let mut loss = 0.0;
        let [p1, p2] = &mut s.q;
        p1.d_q.clear();
        p2.d_q.clear();
        for i in 0..n {
            let (q1, q2) = (p1.tape.output()[i], p2.tape.output()[i]);
            loss += (alpha * s.logp[i] - q1.min(q2)) / n as f32;
            let first = q1 <= q2;
            p1.d_q.push(if first { -1.0 / n as f32 } else { 0.0 });
            p2.d_q.push(if first { 0.0 } else { -1.0 / n as f32 });
        }
        s.d_action.clear();
        s.d_action.resize(n * ad, 0.0);
        for k in 0..2 {
            s.q[k].add_action_gradient(&self.critics[k], &s.critic_in, ad, &mut s.d_action);
        }

        // Chain rule to [mean | log_std] with xi fixed: du/dmean = 1, du/dlog_std = std xi,
        // d log pi/du = 2 tanh(u), d log pi/dlog_std (direct) = -1.
        let w = alpha / n as f32;
        let raw = s.tape_a.output();
        s.d_raw.clear();
        s.d_raw.resize(n * 2 * ad, 0.0);
        for r in 0..n {
            for j in 0..ad {
                let a = s.actions[r * ad + j];
                let g_u = s.d_action[r * ad + j] * (1.0 - a * a) + w * 2.0 * a;
                s.d_raw[r * 2 * ad + j] = g_u;
                let ls_raw = raw[r * 2 * ad + ad + j];
                if (LOG_STD_MIN..=LOG_STD_MAX).contains(&ls_raw) {
                    s.d_raw[r * 2 * ad + ad + j] = g_u * ls_raw.exp() * s.xi[r * ad + j] - w;
                }
            }
        }
        s.grad_a.clear();
        s.grad_a.resize(self.actor.params().len(), 0.0);
        self.actor.backward(obs, &mut s.tape_a, &s.d_raw, Some(&mut s.grad_a), None);
        loss
    }
}

impl Learner for Sac {
    fn name(&self) -> &'static str {
        "sac"
    }

    fn discrete_actions(&self) -> bool {
        false
    }

    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        self.act_deterministic(obs, action);
    }

    /// SAC explores by sampling its own stochastic policy; it needs no added noise.
    fn exploration(&self) -> Exploration {
        Exploration::Sampled
    }

    fn explore(&mut self, obs: &[f32], action: &mut [f32], rng: &mut ChaCha8Rng) {
        self.act_stochastic(obs, rng, action);
    }

    fn update(&mut self, batch: &Batch, rng: &mut ChaCha8Rng, _td_abs: &mut Vec<f32>) -> UpdateStats {
        let l = Sac::update(self, batch, rng);
        UpdateStats { critic_loss: l.critic, actor_loss: Some(l.actor) }
    }

    /// The twin critics regress on one shared target and no single TD error ranks a
    /// transition, so SAC reports none.
    fn reports_td(&self) -> bool {
        false
    }

    fn actor(&self) -> &Mlp {
        &self.actor
    }

    fn head(&self) -> PolicyHead {
        PolicyHead::SquashedGaussianMean
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn log_prob_is_the_change_of_variables() {
        // log pi(a) = log N(u) - log |d tanh/du|, the Jacobian by central differences in f64.
        for &(mean, log_std, u) in &[(0.3f32, -0.5f32, 0.7f32), (-1.0, 0.4, -2.5), (0.0, -3.0, 0.01), (2.0, 1.0, 6.0)] {
            let (m, ls, u64_) = (f64::from(mean), f64::from(log_std), f64::from(u));
            let h = 1e-5;
            let jac = ((u64_ + h).tanh() - (u64_ - h).tanh()) / (2.0 * h);
            let z = (u64_ - m) / ls.exp();
            let expect = -0.5 * z * z - ls - 0.5 * (2.0 * std::f64::consts::PI).ln() - jac.ln();
            let got = f64::from(squashed_gaussian_log_prob(mean, log_std, u));
            assert!((got - expect).abs() < 1e-4 * (1.0 + expect.abs()), "{got} vs {expect}");
        }
        // Far in the tail the stable form stays finite where 1 - tanh² underflows.
        assert!((log1m_tanh_sq(30.0) - (2.0 * (2f32.ln() - 30.0))).abs() < 1e-4);
        // The density of a integrates to one over (-1, 1).
        let (mean, log_std) = (0.4f32, -0.3f32);
        let k = 200_000;
        let mut total = 0.0f64;
        for i in 0..k {
            let a = -1.0 + (i as f64 + 0.5) * 2.0 / k as f64;
            let u = a.atanh() as f32;
            total += f64::from(squashed_gaussian_log_prob(mean, log_std, u)).exp() * 2.0 / k as f64;
        }
        assert!((total - 1.0).abs() < 1e-3, "{total}");
    }

    fn setup() -> (Sac, Vec<f32>, usize) {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let config = SacConfig { actor_hidden: vec![16, 16], critic_hidden: vec![16, 16], ..SacConfig::default() };
        let mut sac = Sac::new(config, 3, 2, &mut rng);
        let n = 6;
        let obs: Vec<f32> = (0..n * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
        sac.scratch.xi = (0..n * 2).map(|_| StandardNormal.sample(&mut rng)).collect();
        (sac, obs, n)
    }

    #[test]
    fn actor_gradient_matches_finite_differences() {
        let (mut sac, obs, n) = setup();
        let alpha = 0.7;
        sac.actor_objective(&obs, n, alpha);
        let grad = sac.scratch.grad_a.clone();
        let loss_at = |sac: &mut Sac| f64::from(sac.actor_objective(&obs, n, alpha));
        let h = 2e-3f32;
        let mut checked = 0;
        let mut max_grad = 0.0f64;
        for (k, &g) in grad.iter().enumerate() {
            let mut p = sac.clone();
            p.actor.params_mut()[k] += h;
            let up = loss_at(&mut p);
            p.actor.params_mut()[k] -= 2.0 * h;
            let down = loss_at(&mut p);
            let numeric = (up - down) / (2.0 * f64::from(h));
            let err = (numeric - f64::from(g)).abs();
            max_grad = max_grad.max(numeric.abs());
            if err > 1e-2 {
                continue; // crossed a ReLU kink or a switch of the minimum critic
            }
            assert!(err < 2e-3 * (1.0 + numeric.abs()), "param {k}: {numeric} vs {g}");
            checked += 1;
        }
        assert!(checked * 10 > sac.actor.params().len() * 9, "{checked} of {}", sac.actor.params().len());
        assert!(max_grad > 1e-2, "the check needs a non-trivial gradient: {max_grad}");
    }

    #[test]
    fn log_std_path_carries_the_entropy_gradient() {
        // With alpha large the entropy term dominates; lowering log_std by a bias step
        // must change the loss as the log_std gradient predicts.
        let (mut sac, obs, n) = setup();
        let alpha = 50.0;
        let base = sac.actor_objective(&obs, n, alpha);
        let grad = sac.scratch.grad_a.clone();
        let layers = sac.actor.layers().len();
        let off: usize = sac.actor.layers()[..layers - 1].iter().map(|l| l.outputs * (l.inputs + 1)).sum();
        let last = sac.actor.layers()[layers - 1];
        let bias_logstd0 = off + last.outputs * last.inputs + 2; // output 2 = log_std of dim 0
        let h = 1e-3;
        sac.actor.params_mut()[bias_logstd0] += h;
        let moved = sac.actor_objective(&obs, n, alpha);
        let numeric = (moved - base) / h;
        assert!(
            (numeric - grad[bias_logstd0]).abs() < 0.05 * grad[bias_logstd0].abs(),
            "{numeric} vs {}",
            grad[bias_logstd0]
        );
        // Higher std means higher entropy, so the loss falls: the gradient is negative.
        assert!(grad[bias_logstd0] < 0.0);
    }

    /// `n` transitions of `od`-dimensional states and `ad`-dimensional actions in [-1, 1],
    /// rewards in [-1, 0], none terminal.
    fn random_batch(rng: &mut ChaCha8Rng, n: usize, od: usize, ad: usize) -> Batch {
        Batch {
            obs: (0..n * od).map(|_| rng.random_range(-1.0..1.0)).collect(),
            actions: (0..n * ad).map(|_| rng.random_range(-1.0..1.0)).collect(),
            rewards: (0..n).map(|_| rng.random_range(-1.0..0.0)).collect(),
            next_obs: (0..n * od).map(|_| rng.random_range(-1.0..1.0)).collect(),
            terminated: vec![0.0; n],
            indices: (0..n).collect(),
            weights: vec![1.0; n],
            len: n,
        }
    }

    #[test]
    fn update_is_deterministic_and_tunes_alpha() {
        let run = || {
            let mut rng = ChaCha8Rng::seed_from_u64(9);
            let config = SacConfig { actor_hidden: vec![8], critic_hidden: vec![8], ..SacConfig::default() };
            let mut sac = Sac::new(config, 3, 1, &mut rng);
            let mut batch = random_batch(&mut rng, 16, 3, 1);
            batch.terminated[3] = 1.0;
            let mut last = SacLosses::default();
            for _ in 0..5 {
                last = sac.update(&batch, &mut rng);
            }
            (sac.actor.params().to_vec(), sac.critics[1].params().to_vec(), last)
        };
        let (a1, c1, l1) = run();
        let (a2, c2, l2) = run();
        assert_eq!((a1, c1), (a2, c2));
        assert_eq!(l1, l2);
        // A fresh policy has std near 1 in one dimension: its entropy exceeds -|A| = -1,
        // so the temperature falls, by about lr per step under Adam.
        assert!(l1.alpha < 1.0 && l1.alpha > (-6e-3f32).exp(), "{}", l1.alpha);
        assert!(l1.critic.is_finite() && l1.actor.is_finite());
    }

    #[test]
    fn each_temperature_loss_steps_log_alpha_on_its_own_gradient() {
        // Replays the temperature's Adam (PyTorch's update) from the reported losses:
        // "alpha" feeds it -alpha (log pi + H), "log-alpha" -(log pi + H), with alpha the
        // temperature before the step. A fast temperature rate makes alpha move enough
        // between steps for the two gradients to differ beyond Adam's scale invariance.
        let run = |form: TemperatureLoss| {
            let mut rng = ChaCha8Rng::seed_from_u64(11);
            let config = SacConfig {
                actor_hidden: vec![8],
                critic_hidden: vec![8],
                initial_alpha: 0.2,
                alpha_lr: 0.05,
                temperature_loss: form,
                ..SacConfig::default()
            };
            let h = config.target_entropy_for(2);
            let mut sac = Sac::new(config, 3, 2, &mut rng);
            let batch = random_batch(&mut rng, 16, 3, 2);
            let (b1, b2, lr, eps) = (0.9f64, 0.999f64, 0.05f64, 1e-8f64);
            let (mut m, mut v, mut log_alpha) = (0.0f64, 0.0f64, 0.2f64.ln());
            let mut trajectory = Vec::new();
            for t in 1..=30 {
                let alpha_before = log_alpha.exp();
                let l = sac.update(&batch, &mut rng);
                let mean_logp = -f64::from(l.entropy);
                let g = match form {
                    TemperatureLoss::Alpha => -alpha_before * (mean_logp + f64::from(h)),
                    TemperatureLoss::LogAlpha => -(mean_logp + f64::from(h)),
                };
                m = b1 * m + (1.0 - b1) * g;
                v = b2 * v + (1.0 - b2) * g * g;
                let (bc1, bc2) = (1.0 - b1.powi(t), 1.0 - b2.powi(t));
                log_alpha -= lr / bc1 * m / (v.sqrt() / bc2.sqrt() + eps);
                let got = f64::from(l.alpha).ln();
                assert!((got - log_alpha).abs() < 2e-5, "{form:?} step {t}: log alpha {got} vs {log_alpha}");
                trajectory.push(l.alpha);
            }
            trajectory
        };
        let (exact, log_form) = (run(TemperatureLoss::Alpha), run(TemperatureLoss::LogAlpha));
        assert_ne!(exact, log_form, "the two forms must step differently once alpha has moved");
    }
}
