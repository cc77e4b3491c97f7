//! Behaviour cloning: regress an actor onto demonstrated `(state, action)` pairs with a
//! mean squared error and Adam, in shuffled mini-batches over several epochs. The actor
//! has the same shape as DDPG's and TD3's (ReLU hidden layers, tanh output), so a cloned
//! actor can start one of those learners; demonstrated actions must therefore lie in
//! `[-1, 1]` (normalised action units).

use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::nn::{Activation, Adam, AdamConfig, Mlp, Tape, sizes};

/// Behaviour cloning's hyperparameters; the network and learning rate default to the
/// thesis's (three hidden layers of 32, lr 1e-3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BcConfig {
    /// Hidden widths of the actor. Default [32, 32, 32].
    pub hidden: Vec<usize>,
    /// Adam learning rate. Default 1e-3.
    pub lr: f32,
    /// Pairs per mini-batch (the last batch of an epoch may be smaller). Default 64.
    pub batch_size: usize,
    /// Passes over the data set. Default 100.
    pub epochs: usize,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self { hidden: vec![32, 32, 32], lr: 1e-3, batch_size: 64, epochs: 100 }
    }
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    tape: Tape,
    order: Vec<usize>,
    obs: Vec<f32>,
    target: Vec<f32>,
    d_out: Vec<f32>,
    grad: Vec<f32>,
}

/// The behaviour-cloning learner: an actor and its optimiser.
#[derive(Debug, Clone)]
pub struct Bc {
    /// The configuration.
    pub config: BcConfig,
    /// The cloned policy, tanh output in `[-1, 1]`.
    pub actor: Mlp,
    opt: Adam,
    scratch: Scratch,
}

impl Bc {
    /// A fresh actor of `obs_dim` inputs and `act_dim` outputs, initialised from `rng`.
    pub fn new(config: BcConfig, obs_dim: usize, act_dim: usize, rng: &mut impl rand::Rng) -> Self {
        let actor = Mlp::new(&sizes(obs_dim, &config.hidden, act_dim), Activation::Relu, Activation::Tanh, rng);
        Self::from_actor(config, actor)
    }

    /// Clones into an existing actor (for instance one that will go on learning with
    /// DDPG or TD3); `config.hidden` is then unused.
    pub fn from_actor(config: BcConfig, actor: Mlp) -> Self {
        let opt = Adam::new(AdamConfig { lr: config.lr, ..AdamConfig::default() }, actor.params().len());
        Self { config, actor, opt, scratch: Scratch::default() }
    }

    /// The cloned action for `obs`.
    pub fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        self.actor.predict(obs, &mut self.scratch.tape, action);
    }

    /// The mean squared error `mean_{rows, dims} (pi(s) - a)²` over the whole set.
    pub fn loss(&mut self, states: &[f32], actions: &[f32]) -> f32 {
        let n = states.len() / self.actor.inputs();
        if n == 0 {
            return 0.0;
        }
        self.actor.forward(states, n, &mut self.scratch.tape);
        let sq: f64 = self.scratch.tape.output().iter().zip(actions).map(|(&p, &a)| f64::from(p - a).powi(2)).sum();
        (sq / actions.len() as f64) as f32
    }

    /// Trains for `config.epochs` passes over `states` (`[n, obs_dim]`) and `actions`
    /// (`[n, act_dim]`), each pass in an order shuffled with `rng`; returns the loss over
    /// the whole set after the last pass.
    pub fn fit(&mut self, states: &[f32], actions: &[f32], rng: &mut impl rand::Rng) -> f32 {
        let (od, ad) = (self.actor.inputs(), self.actor.outputs());
        let n = states.len() / od;
        assert_eq!(states.len(), n * od, "states must hold whole rows of {od}");
        assert_eq!(actions.len(), n * ad, "actions must hold {n} rows of {ad}");
        let bs = self.config.batch_size.max(1);
        let s = &mut self.scratch;
        s.order.clear();
        s.order.extend(0..n);
        s.grad.resize(self.actor.params().len(), 0.0);
        for _ in 0..self.config.epochs {
            // Fisher-Yates written out, so the order depends only on the generator's
            // stream and not on a library's shuffle algorithm.
            for i in (1..n).rev() {
                let j = rng.random_range(0..=i);
                s.order.swap(i, j);
            }
            for chunk in s.order.chunks(bs) {
                let m = chunk.len();
                s.obs.clear();
                s.target.clear();
                for &i in chunk {
                    s.obs.extend_from_slice(&states[i * od..(i + 1) * od]);
                    s.target.extend_from_slice(&actions[i * ad..(i + 1) * ad]);
                }
                self.actor.forward(&s.obs, m, &mut s.tape);
                let scale = 2.0 / (m * ad) as f32;
                s.d_out.clear();
                s.d_out.extend(s.tape.output().iter().zip(&s.target).map(|(&p, &a)| scale * (p - a)));
                s.grad.fill(0.0);
                self.actor.backward(&s.obs, &mut s.tape, &s.d_out, Some(&mut s.grad), None);
                self.opt.step(self.actor.params_mut(), &s.grad);
            }
        }
        self.loss(states, actions)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn fits_a_constant_and_is_deterministic() {
        let states: Vec<f32> = (0..64).map(|i| (i as f32 * 0.1).sin()).collect();
        let actions = vec![0.5f32; 64];
        let run = || {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let config = BcConfig { hidden: vec![8], lr: 1e-2, batch_size: 16, epochs: 50 };
            let mut bc = Bc::new(config, 1, 1, &mut rng);
            let before = bc.loss(&states, &actions);
            let after = bc.fit(&states, &actions, &mut rng);
            (before, after, bc.actor.params().to_vec())
        };
        let (before, after, p1) = run();
        assert!(after < 1e-4 && after < before / 100.0, "{before} -> {after}");
        assert_eq!(p1, run().2);
    }
}
