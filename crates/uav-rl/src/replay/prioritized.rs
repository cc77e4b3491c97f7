//! Proportional prioritized experience replay (Schaul et al., 2016), and the thesis's
//! prioritized sampling of section 4.2.3 (eqs. 4.54-4.55) as a variant.
//!
//! Transition `i` is drawn with probability `P(i) = p_i / sum_j p_j`, where the stored
//! priority is `p_i = (|TD_i| + epsilon)^alpha`. Sampling is stratified: the total mass is
//! cut into `n` equal segments and one mass is drawn uniformly in each, so a batch covers
//! the whole distribution. The bias of the non-uniform draw is corrected by the importance
//! weights `w_i = (N P(i))^-beta / max_j w_j`, with `beta` annealed linearly to 1.

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::Scratch;
use super::sum_tree::SumTree;
use super::uniform::{Batch, ReplayBuffer};
use crate::error::{Result, RlError};

/// Which prioritized scheme is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PriorityVariant {
    /// Schaul et al. (2016), proportional: priority `(|TD| + epsilon)^alpha`, importance
    /// weights `(N P(i))^-beta` normalised by their largest possible value.
    Standard,
    /// The thesis's eqs. 4.54-4.55: `vp_i = (|TD_i| + sigma)^beta_2` and
    /// `P_i = vp_i / sum_j vp_j`, with `sigma` = `epsilon` and `beta_2` = `alpha`. The priority
    /// and the sampling distribution are the standard ones; the thesis prints no
    /// importance-sampling correction, so every weight is 1. The denominator of 4.55 is
    /// printed `sum_1^N p_N`; it is read as the sum of `vp_j` over the `N` stored transitions.
    Thesis,
}

/// Settings of a prioritized replay buffer. The defaults are Schaul et al.'s proportional
/// values; the thesis gives neither `beta_2` nor `sigma`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PrioritizedConfig {
    /// Priority exponent `alpha` (`beta_2` of eq. 4.54): 0 is uniform sampling, 1 fully
    /// proportional to `|TD| + epsilon`. Default 0.6 (Schaul et al., 2016).
    pub alpha: f64,
    /// Importance-sampling exponent at the first sample, in `[0, 1]`. Default 0.4 (Schaul et
    /// al., 2016).
    pub beta0: f64,
    /// Number of [`PrioritizedReplay::sample`] calls over which `beta` rises linearly from
    /// `beta0` to exactly 1, where it stays. Default 100,000: the thesis prints no
    /// importance correction to schedule, and Schaul et al. anneal over the whole run, so
    /// this is best set to the run's number of updates.
    pub beta_anneal_samples: u64,
    /// Added to `|TD|` so that no transition has zero priority (`sigma` of eq. 4.54), `> 0`.
    /// Default 1e-6.
    pub epsilon: f64,
    /// The scheme. Default [`PriorityVariant::Standard`].
    pub variant: PriorityVariant,
}

impl Default for PrioritizedConfig {
    fn default() -> Self {
        Self { alpha: 0.6, beta0: 0.4, beta_anneal_samples: 100_000, epsilon: 1e-6, variant: PriorityVariant::Standard }
    }
}

impl PrioritizedConfig {
    /// Checks every value against its accepted range.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &str, value: f64, accepted: &str| {
            Err(RlError::InvalidConfig { key: key.into(), value: value.to_string(), accepted: accepted.into() })
        };
        if !(self.alpha.is_finite() && self.alpha >= 0.0) {
            return bad("alpha", self.alpha, "a finite number >= 0");
        }
        if !(0.0..=1.0).contains(&self.beta0) {
            return bad("beta0", self.beta0, "a number in [0, 1]");
        }
        if !(self.epsilon.is_finite() && self.epsilon > 0.0) {
            return bad("epsilon", self.epsilon, "a finite number > 0");
        }
        Ok(())
    }

    /// `beta` after `samples` calls to sample: `beta0 + (1 - beta0) samples / anneal`,
    /// exactly 1 from `samples >= beta_anneal_samples` on.
    pub fn beta(&self, samples: u64) -> f64 {
        if samples >= self.beta_anneal_samples {
            1.0
        } else {
            self.beta0 + (1.0 - self.beta0) * (samples as f64 / self.beta_anneal_samples as f64)
        }
    }

    /// The stored priority `(|TD| + epsilon)^alpha` of a transition with TD error `td_abs`,
    /// kept within `[f64::MIN_POSITIVE, 1e300]` so that an extreme `alpha` can neither round
    /// a priority to zero (which would take the slot out of sampling) nor overflow the sums.
    pub fn priority(&self, td_abs: f32) -> f64 {
        assert!(td_abs.is_finite(), "a TD error must be finite to set a priority, got {td_abs}");
        (f64::from(td_abs.abs()) + self.epsilon).powf(self.alpha).clamp(f64::MIN_POSITIVE, 1e300)
    }
}

/// A [`ReplayBuffer`] with a sum tree and a min tree of priorities over its slots.
///
/// Slot indices are the underlying buffer's. A slot whose priority is zero (never filled,
/// or [`PrioritizedReplay::retire`]d) is never sampled; [`PrioritizedReplay::len`] counts
/// the others.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrioritizedReplay {
    config: PrioritizedConfig,
    buffer: ReplayBuffer,
    tree: SumTree,
    /// Largest stored priority seen so far (on the `p^alpha` scale), given to new
    /// transitions so that each is replayed at least once soon. Starts at 1, as in Schaul et
    /// al.'s Algorithm 1.
    max_priority: f64,
    /// Slots with a positive priority.
    live: usize,
    /// Calls to `sample` so far (the clock of the `beta` schedule).
    samples: u64,
    #[serde(skip)]
    scratch: Scratch,
}

impl PrioritizedReplay {
    /// An empty buffer of `capacity` transitions.
    pub fn new(obs_dim: usize, act_dim: usize, capacity: usize, config: PrioritizedConfig) -> Result<Self> {
        config.validate()?;
        if capacity == 0 {
            return Err(RlError::InvalidConfig {
                key: "capacity".into(),
                value: "0".into(),
                accepted: "an integer >= 1".into(),
            });
        }
        Ok(Self {
            config,
            buffer: ReplayBuffer::new(obs_dim, act_dim, capacity),
            tree: SumTree::new(capacity),
            max_priority: 1.0,
            live: 0,
            samples: 0,
            scratch: Scratch::default(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PrioritizedConfig {
        &self.config
    }

    /// The underlying storage.
    pub fn buffer(&self) -> &ReplayBuffer {
        &self.buffer
    }

    /// Transitions that can be sampled (stored and not retired).
    pub fn len(&self) -> usize {
        self.live
    }

    /// Whether nothing can be sampled.
    pub fn is_empty(&self) -> bool {
        self.live == 0
    }

    /// The capacity.
    pub fn capacity(&self) -> usize {
        self.buffer.capacity()
    }

    /// The current `beta` of the importance weights.
    pub fn beta(&self) -> f64 {
        self.config.beta(self.samples)
    }

    /// Calls to [`PrioritizedReplay::sample`] so far.
    pub fn samples_drawn(&self) -> u64 {
        self.samples
    }

    /// The stored priority `p_i^alpha` of slot `index` (zero when it cannot be sampled).
    pub fn priority(&self, index: usize) -> f64 {
        self.tree.get(index)
    }

    /// The largest priority seen so far, which the next new transition receives.
    pub fn max_priority(&self) -> f64 {
        self.max_priority
    }

    /// The probability `P(i)` that one draw returns slot `index`.
    pub fn probability(&self, index: usize) -> f64 {
        self.tree.get(index) / self.tree.total()
    }

    /// Stores a transition with the largest priority seen so far; returns its slot,
    /// overwriting the oldest when full.
    pub fn push(&mut self, obs: &[f32], action: &[f32], reward: f32, next_obs: &[f32], terminated: bool) -> usize {
        let i = self.buffer.push(obs, action, reward, next_obs, terminated);
        if self.tree.get(i) == 0.0 {
            self.live += 1;
        }
        self.tree.update(i, self.max_priority);
        i
    }

    /// Takes slot `index` out of sampling until a new transition is stored there.
    pub fn retire(&mut self, index: usize) {
        if self.tree.get(index) > 0.0 {
            self.live -= 1;
            self.tree.update(index, 0.0);
        }
    }

    /// Draws `n` transitions, one per equal segment of the total priority mass, into
    /// `batch`, with their slots in `batch.indices` and their importance weights in
    /// `batch.weights`; advances the `beta` schedule by one.
    ///
    /// The weight `(N P(i))^-beta / max_j w_j` is computed as the algebraically identical
    /// `(p_min / p_i)^beta`: the largest possible weight belongs to the smallest priority, and
    /// the ratio avoids forming `N P(i)` from a total of millions of terms.
    pub fn sample(&mut self, n: usize, rng: &mut impl rand::Rng, batch: &mut Batch) {
        assert!(!self.is_empty(), "cannot sample from an empty prioritized replay buffer");
        let total = self.tree.total();
        let segment = total / n as f64;
        let masses = &mut self.scratch.masses;
        masses.clear();
        masses.extend((0..n).map(|k| (k as f64 + rng.random::<f64>()) * segment));
        let idx = &mut self.scratch.indices;
        self.tree.find_prefixes(masses, idx);
        self.buffer.gather(idx, batch);
        match self.config.variant {
            PriorityVariant::Standard => {
                let beta = self.beta();
                let p_min = self.tree.min().unwrap_or(1.0);
                for (w, &i) in batch.weights.iter_mut().zip(&batch.indices) {
                    *w = (p_min / self.tree.get(i)).powf(beta) as f32;
                }
            }
            PriorityVariant::Thesis => batch.weights.fill(1.0),
        }
        self.samples += 1;
    }

    /// Sets the priorities of the sampled slots `indices` from their absolute TD errors.
    /// Slots retired since they were sampled stay retired. A slot overwritten since it was
    /// sampled receives the old transition's priority, as in Schaul et al.'s implementation:
    /// it is corrected the next time it is drawn.
    pub fn update_priorities(&mut self, indices: &[usize], td_abs: &[f32]) {
        assert_eq!(indices.len(), td_abs.len(), "one TD error per index");
        let set = &mut self.scratch.indices;
        set.clear();
        // The leaves first, in order (a slot sampled twice ends with its later priority),
        // then their ancestors together: the same tree as one update after another.
        for (&i, &td) in indices.iter().zip(td_abs) {
            if self.tree.get(i) == 0.0 {
                continue;
            }
            let p = self.config.priority(td);
            self.tree.set_leaf(i, p);
            set.push(i);
            self.max_priority = self.max_priority.max(p);
        }
        self.tree.propagate(set, &mut self.scratch.nodes);
    }
}
