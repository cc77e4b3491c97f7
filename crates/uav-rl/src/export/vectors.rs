//! Test vectors shipped with an export: observations, the actions the exported code must
//! compute for them (bit for bit), and the host runtime's actions beside them.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::ExportNet;
use crate::env::Space;
use crate::policy::Policy;
use crate::tasks::registry;

/// Observations and actions, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct TestVectors {
    /// Observation width.
    pub obs_dim: usize,
    /// Action width.
    pub action_dim: usize,
    /// `[n, obs_dim]`.
    pub observations: Vec<f32>,
    /// `[n, action_dim]`: the exported pass's physical actions, which the C and Rust
    /// exports reproduce bit for bit.
    pub actions: Vec<f32>,
    /// `[n, action_dim]`: [`Policy::act_physical`] on this machine.
    pub host_actions: Vec<f32>,
}

impl TestVectors {
    /// `n` observations drawn uniformly from the task's observation box (its default
    /// config's; `[-1, 1]` per entry where the task cannot be built, its width differs or a
    /// bound is not finite) from a fixed seed, the first one all zeros.
    pub fn generate(net: &ExportNet, policy: &mut Policy, n: usize) -> Self {
        let (obs_dim, action_dim) = (net.obs_dim(), net.action_dim());
        let (low, high) = observation_box(&net.task, obs_dim);
        let mut rng = ChaCha8Rng::seed_from_u64(0x7e57);
        let mut observations = vec![0.0f32; n * obs_dim];
        for row in observations.chunks_exact_mut(obs_dim).skip(1) {
            for ((o, &lo), &hi) in row.iter_mut().zip(&low).zip(&high) {
                *o = rng.random_range(lo..=hi);
            }
        }
        let mut actions = vec![0.0f32; n * action_dim];
        let mut host_actions = vec![0.0f32; n * action_dim];
        for ((obs, a), h) in observations
            .chunks_exact(obs_dim)
            .zip(actions.chunks_exact_mut(action_dim))
            .zip(host_actions.chunks_exact_mut(action_dim))
        {
            net.act_physical(obs, a).expect("observation and action widths are the network's");
            policy.act_physical(obs, h);
        }
        Self { obs_dim, action_dim, observations, actions, host_actions }
    }

    /// Number of vectors.
    pub fn len(&self) -> usize {
        self.observations.len() / self.obs_dim.max(1)
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The largest `|action - host action|`.
    pub fn max_deviation(&self) -> f32 {
        self.actions.iter().zip(&self.host_actions).map(|(a, h)| (a - h).abs()).fold(0.0, f32::max)
    }
}

/// The observation bounds of `task` with its default config, or `[-1, 1]`.
fn observation_box(task: &str, dim: usize) -> (Vec<f32>, Vec<f32>) {
    let fallback = (vec![-1.0; dim], vec![1.0; dim]);
    let Ok(env) = registry::make(task, &serde_json::Value::Null, 0) else { return fallback };
    match env.observation_space() {
        Space::Box { low, high } if low.len() == dim => {
            let ok = |l: f32, h: f32| l.is_finite() && h.is_finite() && l < h;
            low.iter().zip(&high).map(|(&l, &h)| if ok(l, h) { (l, h) } else { (-1.0, 1.0) }).unzip()
        }
        _ => fallback,
    }
}
