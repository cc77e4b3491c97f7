//! What the trainer asks of a learning algorithm.
//!
//! The trainer (and the policy file, and evaluation) see an algorithm only through
//! [`Learner`]: acting, exploring, one gradient update on a replayed batch, and the network
//! a policy file stores. Each algorithm in [`crate::algo`] implements it in its own file;
//! [`crate::agent::Agent`], the closed set a checkpoint can hold, implements it by
//! delegating to whichever algorithm it holds.
//!
//! The generator is the concrete [`ChaCha8Rng`] the trainer's state carries, which keeps
//! the trait usable as `dyn Learner` (and every draw portable).

use rand_chacha::ChaCha8Rng;

use crate::nn::Mlp;
use crate::policy::PolicyHead;
use crate::replay::Batch;

/// How a learner explores while it trains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exploration {
    /// The trainer perturbs the deterministic action with its noise process (DDPG, TD3):
    /// with agents sharing a policy, one noise process spans all of their actions.
    AddedNoise,
    /// The learner draws its own exploratory action ([`Learner::explore`]), as SAC samples
    /// its stochastic policy and DQN acts epsilon-greedily; the trainer adds nothing.
    Sampled,
}

/// Figures of one gradient update.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UpdateStats {
    /// The critic loss (summed over twin critics).
    pub critic_loss: f32,
    /// The actor loss, when the actor was updated.
    pub actor_loss: Option<f32>,
}

/// An off-policy learner the trainer can drive.
///
/// A discrete action travels as its index in `f32` (an action of width 1), so a
/// value-based learner shares the trainer, the replay buffers and the policy file with the
/// actor-critic ones.
pub trait Learner {
    /// The algorithm's name as the command line spells it.
    fn name(&self) -> &'static str;

    /// Whether the learner acts on a discrete action set (its action is an index) rather
    /// than a box of continuous values in `[-1, 1]`.
    fn discrete_actions(&self) -> bool;

    /// The deterministic action for `obs` (what evaluation and the policy file use).
    fn act(&mut self, obs: &[f32], action: &mut [f32]);

    /// How this learner explores.
    fn exploration(&self) -> Exploration;

    /// The exploratory action for `obs`, drawing from `rng`, before any noise of the
    /// trainer's (which it adds only under [`Exploration::AddedNoise`]). The default is
    /// the deterministic action, which is all a learner explored by added noise needs.
    fn explore(&mut self, obs: &[f32], action: &mut [f32], _rng: &mut ChaCha8Rng) {
        self.act(obs, action);
    }

    /// One gradient update on `batch`; `td_abs` receives each row's `|TD|` when
    /// [`Learner::reports_td`].
    fn update(&mut self, batch: &Batch, rng: &mut ChaCha8Rng, td_abs: &mut Vec<f32>) -> UpdateStats;

    /// Whether [`Learner::update`] reports per-row TD errors (what prioritized buffers
    /// and DERB rank transitions by).
    fn reports_td(&self) -> bool;

    /// The network a policy file stores (the actor; a value-based learner's Q-network).
    fn actor(&self) -> &Mlp;

    /// How the stored network's output becomes an action.
    fn head(&self) -> PolicyHead;
}
