//! DQN (Mnih et al., 2015) with the Double DQN target as an option (van Hasselt et al.,
//! 2016): a network of action values regressed on a one-step target computed with a
//! lagged copy of itself, and epsilon-greedy exploration with a linear decay.
//!
//! Discrete actions travel through the replay buffer as their index in `f32` (an action
//! dimension of 1). The target is `y = r + gamma (1 - terminated) Q'(s', a*)` with
//! `a* = argmax_a Q'(s', a)` (DQN) or `a* = argmax_a Q(s', a)` (Double DQN). The loss is
//! the Huber loss with threshold 1 by default, which is DQN's clipping of the TD error to
//! `[-1, 1]` in the gradient, or the squared error; both are weighted by the batch's
//! importance weights. The target network moves toward the online one every
//! `target_update_interval` updates by `tau`: `tau = 1` is DQN's periodic hard copy.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::config::{check_hidden, check_lr, check_unit, invalid};
use crate::error::Result;
use crate::learner::{Exploration, Learner, UpdateStats};
use crate::nn::{Activation, Adam, AdamConfig, Mlp, Tape, sizes};
use crate::policy::PolicyHead;
use crate::replay::Batch;

/// The regression loss on the TD error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DqnLoss {
    /// `0.5 e²` for `|e| <= 1`, `|e| - 0.5` beyond (gradient clipped to `[-1, 1]`).
    Huber,
    /// `e²`.
    Mse,
}

/// DQN's hyperparameters. The network, learning rate and discount default to the
/// thesis's values for its other learners (three hidden layers of 32, lr 1e-3, gamma
/// 0.98); the rest are DQN's usual ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DqnConfig {
    /// Hidden widths of the Q-network. Default [32, 32, 32].
    pub hidden: Vec<usize>,
    /// Adam learning rate. Default 1e-3.
    pub lr: f32,
    /// Discount factor. Default 0.98.
    pub gamma: f32,
    /// Updates between target-network moves. Default 500.
    pub target_update_interval: u64,
    /// How far the target moves toward the online network at each move (1 = hard copy).
    /// Default 1.0.
    pub tau: f32,
    /// Use the Double DQN target. Default false.
    pub double: bool,
    /// The loss. Default [`DqnLoss::Huber`].
    pub loss: DqnLoss,
    /// Exploration rate at the first action. Default 1.0.
    pub epsilon_start: f32,
    /// Exploration rate after the decay. Default 0.05.
    pub epsilon_end: f32,
    /// Actions over which epsilon decays linearly from start to end. Default 10,000.
    pub epsilon_decay_steps: u64,
}

impl Default for DqnConfig {
    fn default() -> Self {
        Self {
            hidden: vec![32, 32, 32],
            lr: 1e-3,
            gamma: 0.98,
            target_update_interval: 500,
            tau: 1.0,
            double: false,
            loss: DqnLoss::Huber,
            epsilon_start: 1.0,
            epsilon_end: 0.05,
            epsilon_decay_steps: 10_000,
        }
    }
}

impl DqnConfig {
    /// Checks every value, naming the key (as `dqn.KEY`) when one is out of range.
    pub fn validate(&self) -> Result<()> {
        check_hidden("dqn.hidden".into(), &self.hidden)?;
        check_lr("dqn.lr".into(), self.lr)?;
        check_unit("dqn.gamma".into(), self.gamma)?;
        check_unit("dqn.tau".into(), self.tau)?;
        if self.target_update_interval == 0 {
            return Err(invalid("dqn.target_update_interval", 0, "an integer >= 1"));
        }
        for (key, v) in [("dqn.epsilon_start", self.epsilon_start), ("dqn.epsilon_end", self.epsilon_end)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(invalid(key, v, "a number in [0, 1]"));
            }
        }
        Ok(())
    }

    /// The exploration rate after `t` exploratory actions.
    pub fn epsilon(&self, t: u64) -> f32 {
        if t >= self.epsilon_decay_steps {
            return self.epsilon_end;
        }
        let frac = t as f32 / self.epsilon_decay_steps as f32;
        self.epsilon_start + frac * (self.epsilon_end - self.epsilon_start)
    }
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    tape: Tape,
    tape_next: Tape,
    target: Vec<f32>,
    d_out: Vec<f32>,
    grad: Vec<f32>,
}

/// The DQN learner: the online and target Q-networks and the optimiser.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Dqn {
    /// The configuration.
    pub config: DqnConfig,
    /// The online network, `Q(s, .)` for every action.
    pub q: Mlp,
    q_target: Mlp,
    opt: Adam,
    updates: u64,
    actions_taken: u64,
    n_actions: usize,
    #[serde(skip)]
    scratch: Scratch,
}

/// Losses of one update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DqnLosses {
    /// The (importance-weighted) mean loss.
    pub loss: f32,
    /// Mean `Q(s, a)` of the batch, before the update.
    pub mean_q: f32,
    /// Mean `|y - Q(s, a)|`, before the update.
    pub mean_abs_td: f32,
}

/// The index of the largest entry (the lowest index on ties).
fn argmax(row: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in row.iter().enumerate().skip(1) {
        if v > row[best] {
            best = i;
        }
    }
    best
}

impl Dqn {
    /// Initialises the network (the target starts as a copy) from `rng`.
    pub fn new(config: DqnConfig, obs_dim: usize, n_actions: usize, rng: &mut impl rand::Rng) -> Self {
        let q = Mlp::new(&sizes(obs_dim, &config.hidden, n_actions), Activation::Relu, Activation::Identity, rng);
        Self {
            opt: Adam::new(AdamConfig { lr: config.lr, ..AdamConfig::default() }, q.params().len()),
            q_target: q.clone(),
            q,
            config,
            updates: 0,
            actions_taken: 0,
            n_actions,
            scratch: Scratch::default(),
        }
    }

    /// Gradient updates done so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// The current exploration rate.
    pub fn epsilon(&self) -> f32 {
        self.config.epsilon(self.actions_taken)
    }

    /// The number of discrete actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The greedy action `argmax_a Q(obs, a)`.
    pub fn greedy(&mut self, obs: &[f32]) -> usize {
        self.q.forward(obs, 1, &mut self.scratch.tape);
        argmax(self.scratch.tape.output())
    }

    /// Epsilon-greedy: a uniform action with probability epsilon, else the greedy one.
    /// Each call advances the epsilon schedule by one.
    pub fn act(&mut self, obs: &[f32], rng: &mut impl rand::Rng) -> usize {
        let eps = self.epsilon();
        self.actions_taken += 1;
        if rng.random::<f32>() < eps { rng.random_range(0..self.n_actions) } else { self.greedy(obs) }
    }

    /// One update on a sampled batch; `td_abs` receives `|y - Q(s, a)|` per row.
    pub fn update(&mut self, batch: &Batch, td_abs: &mut Vec<f32>) -> DqnLosses {
        let n = batch.len;
        let na = self.n_actions;
        let c = &self.config;
        let s = &mut self.scratch;

        // Target: the target network values a* chosen by itself, or by the online
        // network for Double DQN.
        self.q_target.forward(&batch.next_obs, n, &mut s.tape_next);
        if c.double {
            self.q.forward(&batch.next_obs, n, &mut s.tape);
        }
        s.target.clear();
        for i in 0..n {
            let q_next = &s.tape_next.output()[i * na..(i + 1) * na];
            let chooser = if c.double { &s.tape.output()[i * na..(i + 1) * na] } else { q_next };
            let v = q_next[argmax(chooser)];
            s.target.push(batch.rewards[i] + c.gamma * (1.0 - batch.terminated[i]) * v);
        }

        // Regression of Q(s, a) toward y; only the taken action's output gets a gradient.
        self.q.forward(&batch.obs, n, &mut s.tape);
        s.d_out.clear();
        s.d_out.resize(n * na, 0.0);
        td_abs.clear();
        let (mut loss, mut sum_q) = (0.0, 0.0);
        for i in 0..n {
            let a = batch.actions[i] as usize;
            debug_assert!(a < na, "action index {a} outside 0..{na}");
            let q = s.tape.output()[i * na + a];
            let err = q - s.target[i];
            let w = batch.weights[i] / n as f32;
            let (l, g) = match c.loss {
                DqnLoss::Huber if err.abs() <= 1.0 => (0.5 * err * err, err),
                DqnLoss::Huber => (err.abs() - 0.5, err.signum()),
                DqnLoss::Mse => (err * err, 2.0 * err),
            };
            loss += w * l;
            s.d_out[i * na + a] = w * g;
            sum_q += q;
            td_abs.push(err.abs());
        }
        s.grad.clear();
        s.grad.resize(self.q.params().len(), 0.0);
        self.q.backward(&batch.obs, &mut s.tape, &s.d_out, Some(&mut s.grad), None);
        self.opt.step(self.q.params_mut(), &s.grad);

        self.updates += 1;
        if self.updates.is_multiple_of(c.target_update_interval.max(1)) {
            self.q_target.soft_update_from(&self.q, c.tau);
        }
        let mean_abs_td = td_abs.iter().sum::<f32>() / n.max(1) as f32;
        DqnLosses { loss, mean_q: sum_q / n.max(1) as f32, mean_abs_td }
    }
}

impl Learner for Dqn {
    fn name(&self) -> &'static str {
        "dqn"
    }

    fn discrete_actions(&self) -> bool {
        true
    }

    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        action[0] = self.greedy(obs) as f32;
    }

    /// Epsilon-greedy, on the learner's own schedule.
    fn exploration(&self) -> Exploration {
        Exploration::Sampled
    }

    fn explore(&mut self, obs: &[f32], action: &mut [f32], rng: &mut ChaCha8Rng) {
        action[0] = Dqn::act(self, obs, rng) as f32;
    }

    fn update(&mut self, batch: &Batch, _rng: &mut ChaCha8Rng, td_abs: &mut Vec<f32>) -> UpdateStats {
        let l = Dqn::update(self, batch, td_abs);
        UpdateStats { critic_loss: l.loss, actor_loss: None }
    }

    fn reports_td(&self) -> bool {
        true
    }

    /// The Q-network: the policy file's argmax head picks its largest output.
    fn actor(&self) -> &Mlp {
        &self.q
    }

    fn head(&self) -> PolicyHead {
        PolicyHead::Argmax
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn batch(n: usize) -> Batch {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        Batch {
            obs: (0..n * 2).map(|_| rng.random_range(-1.0..1.0)).collect(),
            actions: (0..n).map(|_| rng.random_range(0..3usize) as f32).collect(),
            rewards: (0..n).map(|_| rng.random_range(-1.0..1.0)).collect(),
            next_obs: (0..n * 2).map(|_| rng.random_range(-1.0..1.0)).collect(),
            terminated: (0..n).map(|i| if i % 4 == 0 { 1.0 } else { 0.0 }).collect(),
            indices: (0..n).collect(),
            weights: vec![1.0; n],
            len: n,
        }
    }

    fn net(config: DqnConfig) -> Dqn {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        Dqn::new(DqnConfig { hidden: vec![16], ..config }, 2, 3, &mut rng)
    }

    /// The target computed by hand from the two networks' outputs.
    fn expected_targets(d: &Dqn, b: &Batch) -> Vec<f32> {
        let mut t = Tape::default();
        (0..b.len)
            .map(|i| {
                let mut qt = [0.0; 3];
                let mut qo = [0.0; 3];
                d.q_target.predict(&b.next_obs[i * 2..i * 2 + 2], &mut t, &mut qt);
                d.q.predict(&b.next_obs[i * 2..i * 2 + 2], &mut t, &mut qo);
                let a = if d.config.double { argmax(&qo) } else { argmax(&qt) };
                b.rewards[i] + d.config.gamma * (1.0 - b.terminated[i]) * qt[a]
            })
            .collect()
    }

    #[test]
    fn targets_for_dqn_and_double_dqn() {
        for double in [false, true] {
            let mut d = net(DqnConfig { double, ..Default::default() });
            // Make the target differ from the online network so the two rules differ.
            let mut rng = ChaCha8Rng::seed_from_u64(8);
            for p in d.q_target.params_mut() {
                *p += rng.random_range(-0.3..0.3);
            }
            let b = batch(32);
            let expect = expected_targets(&d, &b);
            let mut td = Vec::new();
            d.update(&b, &mut td);
            for (g, e) in d.scratch.target.iter().zip(&expect) {
                assert!((g - e).abs() < 1e-6, "double {double}: {g} vs {e}");
            }
        }
    }

    #[test]
    fn loss_gradient_matches_finite_differences() {
        for loss in [DqnLoss::Huber, DqnLoss::Mse] {
            let mut d = net(DqnConfig { loss, ..Default::default() });
            let mut b = batch(16);
            b.weights = (0..16).map(|i| 0.5 + i as f32 / 16.0).collect();
            b.rewards.iter_mut().enumerate().for_each(|(i, r)| *r *= 1.0 + i as f32 / 4.0); // errors beyond 1 too
            let mut td = Vec::new();
            let before = d.clone();
            let l0 = d.update(&b, &mut td).loss;
            let grad = d.scratch.grad.clone();
            let h = 1e-2f32;
            let mut checked = 0;
            for k in (0..before.q.params().len()).step_by(3) {
                let mut up = before.clone();
                up.q.params_mut()[k] += h;
                let mut down = before.clone();
                down.q.params_mut()[k] -= h;
                let numeric = (f64::from(up.update(&b, &mut td).loss) - f64::from(down.update(&b, &mut td).loss))
                    / (2.0 * f64::from(h));
                let err = (numeric - f64::from(grad[k])).abs();
                if err > 1e-2 {
                    continue; // a ReLU kink or the Huber threshold was crossed
                }
                assert!(err < 2e-3 * (1.0 + numeric.abs()), "{loss:?} param {k}: {numeric} vs {}", grad[k]);
                checked += 1;
            }
            assert!(checked > 15 && l0 > 0.0, "{checked}");
        }
    }

    #[test]
    fn hard_target_copy_and_epsilon_schedule() {
        let mut d = net(DqnConfig { target_update_interval: 3, ..Default::default() });
        let b = batch(8);
        let mut td = Vec::new();
        let initial = d.q_target.params().to_vec();
        d.update(&b, &mut td);
        d.update(&b, &mut td);
        assert_eq!(d.q_target.params(), &initial[..]);
        d.update(&b, &mut td);
        assert_eq!(d.q_target.params(), d.q.params());

        let c = DqnConfig { epsilon_start: 1.0, epsilon_end: 0.1, epsilon_decay_steps: 10, ..Default::default() };
        assert_eq!(c.epsilon(0), 1.0);
        assert!((c.epsilon(5) - 0.55).abs() < 1e-6);
        assert_eq!(c.epsilon(10), 0.1);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let obs = [0.3, -0.2];
        let greedy = d.greedy(&obs);
        let mut d = Dqn { config: DqnConfig { epsilon_start: 0.0, epsilon_end: 0.0, ..d.config.clone() }, ..d };
        assert!((0..50).all(|_| d.act(&obs, &mut rng) == greedy));
        assert_eq!(d.epsilon(), 0.0);
    }
}
