//! The replay buffer a trainer uses, chosen by configuration: uniform, prioritized (eqs.
//! 4.53-4.55 or Schaul et al.'s), the double buffer of section 4.1.2 (DERB) or the
//! prioritized buffer with dynamic capacity of section 4.2.3 (DCRB).
//!
//! The trainer drives every kind through the same four calls: `push` each transition,
//! `sample` a batch, `after_update` with the batch's TD errors (priorities, or the copy into
//! DERB's second buffer), and `end_episode` (DERB's mixing share, DCRB's capacity).

use serde::{Deserialize, Serialize};

use crate::error::{Result, RlError};
use crate::replay::{Batch, Dcrb, DcrbConfig, Derb, DerbConfig, PrioritizedConfig, PrioritizedReplay, ReplayBuffer};

/// Which buffer to train with. The capacity of the uniform and prioritized kinds is
/// `train.buffer_size`; DERB and DCRB carry their own capacities.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MemoryConfig {
    /// Uniform sampling (the default).
    #[default]
    Uniform,
    /// Prioritized sampling.
    Per {
        /// Its settings.
        #[serde(default)]
        prioritized: PrioritizedConfig,
    },
    /// The double experience replay buffer.
    Derb {
        /// Its settings.
        #[serde(default)]
        derb: DerbConfig,
        /// The episode metric (a name of the task's `episode_metric_names`) that sets the
        /// mixing share of eq. 4.17. Default `mean_cross_track_error_m`, the quantity the
        /// thesis names.
        #[serde(default = "default_derb_metric")]
        error_metric: String,
    },
    /// Prioritized sampling with the dynamic capacity of eq. 4.52.
    PerDcrb {
        /// Its settings.
        #[serde(default)]
        dcrb: DcrbConfig,
    },
}

fn default_derb_metric() -> String {
    "mean_cross_track_error_m".into()
}

impl MemoryConfig {
    /// Whether the buffer ranks transitions by the TD errors updates report.
    pub fn wants_td(&self) -> bool {
        !matches!(self, MemoryConfig::Uniform)
    }

    /// The episode metric the buffer mixes by (DERB's), if it uses one.
    pub fn error_metric(&self) -> Option<&str> {
        match self {
            MemoryConfig::Derb { error_metric, .. } => Some(error_metric),
            _ => None,
        }
    }

    /// The name the command line uses (`--buffer`).
    pub fn name(&self) -> &'static str {
        match self {
            MemoryConfig::Uniform => "uniform",
            MemoryConfig::Per { .. } => "per",
            MemoryConfig::Derb { .. } => "derb",
            MemoryConfig::PerDcrb { .. } => "per-dcrb",
        }
    }

    /// The default config of the kind called `name`.
    pub fn by_name(name: &str) -> Result<Self> {
        Ok(match name {
            "uniform" => MemoryConfig::Uniform,
            "per" => MemoryConfig::Per { prioritized: PrioritizedConfig::default() },
            "derb" => MemoryConfig::Derb { derb: DerbConfig::default(), error_metric: default_derb_metric() },
            "per-dcrb" => MemoryConfig::PerDcrb { dcrb: DcrbConfig::default() },
            other => {
                return Err(RlError::InvalidConfig {
                    key: "buffer".into(),
                    value: format!("{other:?}"),
                    accepted: "uniform, per, derb, per-dcrb".into(),
                });
            }
        })
    }

    /// Checks the kind's own settings.
    pub fn validate(&self) -> Result<()> {
        let prefix = |e: RlError, section: &str| match e {
            RlError::InvalidConfig { key, value, accepted } => {
                RlError::InvalidConfig { key: format!("train.memory.{section}.{key}"), value, accepted }
            }
            other => other,
        };
        match self {
            MemoryConfig::Uniform => Ok(()),
            MemoryConfig::Per { prioritized } => prioritized.validate().map_err(|e| prefix(e, "prioritized")),
            MemoryConfig::Derb { derb, .. } => derb.validate().map_err(|e| prefix(e, "derb")),
            MemoryConfig::PerDcrb { dcrb } => dcrb.validate().map_err(|e| prefix(e, "dcrb")),
        }
    }
}

/// A replay buffer of any kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Memory {
    /// Uniform.
    Uniform(ReplayBuffer),
    /// Prioritized.
    Per(PrioritizedReplay),
    /// DERB, with the index of the episode metric that sets its share.
    Derb(Derb, usize),
    /// DCRB.
    PerDcrb(Dcrb),
}

impl Memory {
    /// A buffer for transitions of the given widths; `capacity` applies to the uniform and
    /// prioritized kinds, and `metric_names` are the task's episode metrics (DERB looks its
    /// error metric up among them).
    pub fn new(
        config: &MemoryConfig,
        obs_dim: usize,
        act_dim: usize,
        capacity: usize,
        metric_names: &[&str],
    ) -> Result<Self> {
        config.validate()?;
        Ok(match config {
            MemoryConfig::Uniform => Memory::Uniform(ReplayBuffer::new(obs_dim, act_dim, capacity)),
            MemoryConfig::Per { prioritized } => {
                Memory::Per(PrioritizedReplay::new(obs_dim, act_dim, capacity, prioritized.clone())?)
            }
            MemoryConfig::Derb { derb, error_metric } => {
                let index =
                    metric_names.iter().position(|m| m == error_metric).ok_or_else(|| RlError::InvalidConfig {
                        key: "train.memory.error_metric".into(),
                        value: format!("{error_metric:?}"),
                        accepted: if metric_names.is_empty() {
                            "nothing: this task reports no episode metric, so DERB cannot be used".into()
                        } else {
                            format!("one of this task's episode metrics: {}", metric_names.join(", "))
                        },
                    })?;
                Memory::Derb(Derb::new(obs_dim, act_dim, derb.clone())?, index)
            }
            MemoryConfig::PerDcrb { dcrb } => Memory::PerDcrb(Dcrb::new(obs_dim, act_dim, dcrb.clone())?),
        })
    }

    /// Transitions that can be sampled.
    pub fn len(&self) -> usize {
        match self {
            Memory::Uniform(b) => b.len(),
            Memory::Per(b) => b.len(),
            Memory::Derb(b, _) => b.len(),
            Memory::PerDcrb(b) => b.len(),
        }
    }

    /// Whether nothing can be sampled.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether updates must report per-row TD errors to [`Memory::after_update`].
    pub fn wants_td(&self) -> bool {
        !matches!(self, Memory::Uniform(_))
    }

    /// Stores a transition.
    pub fn push(&mut self, obs: &[f32], action: &[f32], reward: f32, next_obs: &[f32], terminated: bool) {
        match self {
            Memory::Uniform(b) => {
                b.push(obs, action, reward, next_obs, terminated);
            }
            Memory::Per(b) => {
                b.push(obs, action, reward, next_obs, terminated);
            }
            Memory::Derb(b, _) => {
                b.push(obs, action, reward, next_obs, terminated);
            }
            Memory::PerDcrb(b) => {
                b.push(obs, action, reward, next_obs, terminated);
            }
        }
    }

    /// Draws a batch of `n` rows.
    pub fn sample(&mut self, n: usize, rng: &mut impl rand::Rng, batch: &mut Batch) {
        match self {
            Memory::Uniform(b) => b.sample(n, rng, batch),
            Memory::Per(b) => b.sample(n, rng, batch),
            Memory::Derb(b, _) => b.sample(n, rng, batch),
            Memory::PerDcrb(b) => b.sample(n, rng, batch),
        }
    }

    /// Feeds the TD errors of the update just computed on `batch` back.
    pub fn after_update(&mut self, batch: &Batch, td_abs: &[f32]) {
        match self {
            Memory::Uniform(_) => {}
            Memory::Per(b) => b.update_priorities(&batch.indices, td_abs),
            Memory::Derb(b, _) => {
                b.observe_td(batch, td_abs);
            }
            Memory::PerDcrb(b) => b.update_priorities(&batch.indices, td_abs),
        }
    }

    /// Tells the buffer an episode ended with the task's episode `metrics`.
    pub fn end_episode(&mut self, metrics: &[f64]) {
        match self {
            Memory::Derb(b, index) => {
                if let Some(&e) = metrics.get(*index)
                    && !e.is_nan()
                {
                    b.set_episode_error(e);
                }
            }
            Memory::PerDcrb(b) => {
                b.end_episode();
            }
            _ => {}
        }
    }

    /// A one-line description of the buffer's adaptive state, for logs: DERB's share of the
    /// second buffer, DCRB's capacity.
    pub fn adaptive_figure(&self) -> Option<f64> {
        match self {
            Memory::Derb(b, _) => Some(b.p_rb()),
            Memory::PerDcrb(b) => Some(b.capacity() as f64),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_kinds() {
        for name in ["uniform", "per", "derb", "per-dcrb"] {
            assert_eq!(MemoryConfig::by_name(name).unwrap().name(), name);
        }
        let e = MemoryConfig::by_name("fifo").unwrap_err().to_string();
        assert!(e.contains("uniform, per, derb, per-dcrb"), "{e}");
    }

    #[test]
    fn derb_needs_the_error_metric() {
        let c = MemoryConfig::by_name("derb").unwrap();
        let e = Memory::new(&c, 2, 1, 10, &[]).unwrap_err().to_string();
        assert!(e.contains("reports no episode metric"), "{e}");
        let m = Memory::new(&c, 2, 1, 10, &["x", "mean_cross_track_error_m"]).unwrap();
        assert!(matches!(m, Memory::Derb(_, 1)));
    }

    #[test]
    fn derb_share_follows_the_episode_error() {
        let c = MemoryConfig::by_name("derb").unwrap();
        let mut m = Memory::new(&c, 1, 1, 10, &["mean_cross_track_error_m"]).unwrap();
        m.end_episode(&[10.0]);
        assert_eq!(m.adaptive_figure(), Some(0.5));
        m.end_episode(&[f64::NAN]);
        assert_eq!(m.adaptive_figure(), Some(0.5), "a missing figure keeps the last share");
    }

    #[test]
    fn prioritized_kinds_take_td_errors() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        for name in ["per", "per-dcrb"] {
            let mut m = Memory::new(&MemoryConfig::by_name(name).unwrap(), 1, 1, 100, &[]).unwrap();
            assert!(m.wants_td());
            for i in 0..10 {
                m.push(&[i as f32], &[0.0], 0.0, &[0.0], false);
            }
            let mut b = Batch::default();
            m.sample(4, &mut rng, &mut b);
            m.after_update(&b, &[10.0, 0.0, 0.0, 0.0]);
            let hot = b.indices[0];
            let mut hits = 0;
            for _ in 0..200 {
                m.sample(4, &mut rng, &mut b);
                hits += b.indices.iter().filter(|&&i| i == hot).count();
            }
            assert!(hits > 200, "{name}: the high-error slot was drawn {hits} times in 800 rows");
        }
    }

    #[test]
    fn memory_config_reads_from_toml() {
        let c: MemoryConfig = toml::from_str("kind = \"per-dcrb\"\n[dcrb]\nmin_capacity = 5\n").unwrap();
        match c {
            MemoryConfig::PerDcrb { dcrb } => assert_eq!(dcrb.min_capacity, 5),
            other => panic!("{other:?}"),
        }
    }
}
