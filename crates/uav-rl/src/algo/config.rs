//! The algorithm a run trains, as a config file names it: a tagged [`AlgoConfig`] (one
//! variant per algorithm section, `[ddpg]`, `[td3]`, `[sac]`, `[dqn]`) that checks its own
//! values and builds the learner for a task's spaces, and the table of algorithm names
//! ([`ALGORITHMS`]), where a name may be an algorithm together with the buffer it implies
//! (`derb-ddpg`).
//!
//! Adding an algorithm: its file in `algo/` (config with `validate`, learner implementing
//! [`crate::learner::Learner`]), a variant of [`Agent`], an arm of [`AlgoConfig`] and a
//! line of [`ALGORITHMS`].

use serde::{Deserialize, Serialize};

use super::{Ddpg, DdpgConfig, Dqn, DqnConfig, Sac, SacConfig, Td3, Td3Config};
use crate::agent::Agent;
use crate::env::Space;
use crate::error::{Result, RlError};

/// One algorithm's settings, tagged by its config section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AlgoConfig {
    /// `[ddpg]`: DDPG (Algorithm 3), also behind `derb-ddpg`.
    Ddpg(DdpgConfig),
    /// `[td3]`: TD3 (Algorithm 4), with TD3+BC's term when `bc_weight > 0`.
    Td3(Td3Config),
    /// `[sac]`: SAC (Algorithm 6).
    Sac(SacConfig),
    /// `[dqn]`: DQN on a discrete action set.
    Dqn(DqnConfig),
}

impl AlgoConfig {
    /// Whether the learner's updates report per-row TD errors (what prioritized replay and
    /// DERB rank by). SAC's do not.
    pub fn reports_td(&self) -> bool {
        !matches!(self, AlgoConfig::Sac(_))
    }

    /// Writes the settings alone, without the tag: the body of the config section
    /// [`AlgoConfig::section`] names.
    pub fn serialize_settings<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            AlgoConfig::Ddpg(c) => c.serialize(s),
            AlgoConfig::Td3(c) => c.serialize(s),
            AlgoConfig::Sac(c) => c.serialize(s),
            AlgoConfig::Dqn(c) => c.serialize(s),
        }
    }

    /// Reads the body of config section `section` (`td3`) as that algorithm's settings.
    pub fn deserialize_section<'de, D: serde::Deserializer<'de>>(
        section: &str,
        d: D,
    ) -> std::result::Result<Self, D::Error> {
        use serde::de::Error;
        Ok(match section {
            "ddpg" => AlgoConfig::Ddpg(DdpgConfig::deserialize(d)?),
            "td3" => AlgoConfig::Td3(Td3Config::deserialize(d)?),
            "sac" => AlgoConfig::Sac(SacConfig::deserialize(d)?),
            "dqn" => AlgoConfig::Dqn(DqnConfig::deserialize(d)?),
            other => return Err(D::Error::custom(format!("no algorithm has the section [{other}]"))),
        })
    }

    /// The config section the settings live in (`ddpg`, `td3`, `sac`, `dqn`).
    pub fn section(&self) -> &'static str {
        match self {
            AlgoConfig::Ddpg(_) => "ddpg",
            AlgoConfig::Td3(_) => "td3",
            AlgoConfig::Sac(_) => "sac",
            AlgoConfig::Dqn(_) => "dqn",
        }
    }

    /// The default settings of the algorithm called `name` (a name of [`ALGORITHMS`]).
    pub fn default_for(name: &str) -> Option<Self> {
        algorithm(name).map(|a| (a.default)())
    }

    /// Checks every value, naming the key as `SECTION.KEY` when one is out of range.
    pub fn validate(&self) -> Result<()> {
        match self {
            AlgoConfig::Ddpg(c) => c.validate(),
            AlgoConfig::Td3(c) => c.validate(),
            AlgoConfig::Sac(c) => c.validate(),
            AlgoConfig::Dqn(c) => c.validate(),
        }
    }

    /// A fresh learner for one agent's observation and action spaces, its networks
    /// initialised from `rng`. Refuses values [`AlgoConfig::validate`] refuses, and an
    /// action space of the other kind than the algorithm's (DQN needs a discrete one, the
    /// actor-critic learners a continuous one).
    pub fn build(&self, obs_space: &Space, action_space: &Space, rng: &mut impl rand::Rng) -> Result<Agent> {
        self.validate()?;
        let (obs_dim, act_dim) = (obs_space.dim(), action_space.dim());
        let discrete = matches!(self, AlgoConfig::Dqn(_));
        check_action_space(self.section(), discrete, action_space)?;
        Ok(match (self, action_space) {
            (AlgoConfig::Ddpg(c), _) => Agent::Ddpg(Box::new(Ddpg::new(c.clone(), obs_dim, act_dim, rng))),
            (AlgoConfig::Td3(c), _) => Agent::Td3(Box::new(Td3::new(c.clone(), obs_dim, act_dim, rng))),
            (AlgoConfig::Sac(c), _) => Agent::Sac(Box::new(Sac::new(c.clone(), obs_dim, act_dim, rng))),
            (AlgoConfig::Dqn(c), Space::Discrete { n }) => Agent::Dqn(Box::new(Dqn::new(c.clone(), obs_dim, *n, rng))),
            (AlgoConfig::Dqn(_), Space::Box { .. }) => unreachable!("checked above"),
        })
    }
}

/// An algorithm as the command line and a run's `algo` key name it.
#[derive(Debug, Clone, Copy)]
pub struct AlgoName {
    /// The name (`td3`, `derb-ddpg`).
    pub name: &'static str,
    /// The config section of its settings ([`AlgoConfig::section`]).
    pub section: &'static str,
    /// The replay buffer kind the name implies ([`crate::replay::MemoryConfig::name`]),
    /// when it implies one.
    pub memory: Option<&'static str>,
    /// Whether it acts on a discrete action set.
    pub discrete: bool,
    /// Its default settings.
    pub default: fn() -> AlgoConfig,
}

/// Every algorithm name, in the order help texts list them.
pub const ALGORITHMS: &[AlgoName] = &[
    AlgoName {
        name: "ddpg",
        section: "ddpg",
        memory: None,
        discrete: false,
        default: || AlgoConfig::Ddpg(DdpgConfig::default()),
    },
    AlgoName {
        name: "derb-ddpg",
        section: "ddpg",
        memory: Some("derb"),
        discrete: false,
        default: || AlgoConfig::Ddpg(DdpgConfig::default()),
    },
    AlgoName {
        name: "td3",
        section: "td3",
        memory: None,
        discrete: false,
        default: || AlgoConfig::Td3(Td3Config::default()),
    },
    AlgoName {
        name: "sac",
        section: "sac",
        memory: None,
        discrete: false,
        default: || AlgoConfig::Sac(SacConfig::default()),
    },
    AlgoName {
        name: "dqn",
        section: "dqn",
        memory: None,
        discrete: true,
        default: || AlgoConfig::Dqn(DqnConfig::default()),
    },
];

/// The algorithm called `name`.
pub fn algorithm(name: &str) -> Option<&'static AlgoName> {
    ALGORITHMS.iter().find(|a| a.name == name)
}

/// Refuses a learner called `name` whose kind of action (`discrete` or not) is not
/// `space`'s, listing the names that fit.
pub fn check_action_space(name: &str, discrete: bool, space: &Space) -> Result<()> {
    let space_discrete = matches!(space, Space::Discrete { .. });
    if discrete == space_discrete {
        return Ok(());
    }
    let kind = |d: bool| if d { "discrete" } else { "continuous" };
    let fits: Vec<&str> = ALGORITHMS.iter().filter(|a| a.discrete == space_discrete).map(|a| a.name).collect();
    Err(RlError::InvalidConfig {
        key: "algo".into(),
        value: format!("{name} (which acts on a {} action space)", kind(discrete)),
        accepted: format!("a learner for a {} action space: {}", kind(space_discrete), fits.join(", ")),
    })
}

/// A value of `key` outside what is `accepted`.
pub(crate) fn invalid(key: impl Into<String>, value: impl ToString, accepted: &str) -> RlError {
    RlError::InvalidConfig { key: key.into(), value: value.to_string(), accepted: accepted.into() }
}

/// Most hidden layers a network may have.
pub const MAX_HIDDEN_LAYERS: usize = 16;
/// Most weights between a network's hidden layers (`Σ wᵢ·wᵢ₊₁`): 16.7 M, 67 MB of `f32` per
/// network; with its target copy and Adam's two moments a learner holds several, so this
/// keeps the largest within a few GB, checked before anything is allocated.
pub const MAX_HIDDEN_WEIGHTS: usize = 1 << 24;

/// Hidden widths of a network: a non-empty list of at most [`MAX_HIDDEN_LAYERS`] widths in
/// 1..=4096 with at most [`MAX_HIDDEN_WEIGHTS`] weights between them.
pub(crate) fn check_hidden(key: String, hidden: &[usize]) -> Result<()> {
    if hidden.is_empty() || hidden.len() > MAX_HIDDEN_LAYERS || hidden.iter().any(|&w| w == 0 || w > 4096) {
        return Err(invalid(key, format!("{hidden:?}"), "a non-empty list of at most 16 widths in 1..=4096"));
    }
    let weights: usize = hidden.windows(2).map(|w| w[0] * w[1]).sum();
    if weights > MAX_HIDDEN_WEIGHTS {
        return Err(invalid(
            key,
            format!("{hidden:?} ({weights} weights between hidden layers)"),
            "at most 16,777,216 weights between hidden layers",
        ));
    }
    Ok(())
}

/// A learning rate: a number > 0.
pub(crate) fn check_lr(key: String, lr: f32) -> Result<()> {
    if !(lr.is_finite() && lr > 0.0) {
        return Err(invalid(key, lr, "a number > 0"));
    }
    Ok(())
}

/// A discount factor or a Polyak rate: a number in (0, 1].
pub(crate) fn check_unit(key: String, v: f32) -> Result<()> {
    if !(v > 0.0 && v <= 1.0) {
        return Err(invalid(key, v, "a number in (0, 1]"));
    }
    Ok(())
}

/// What every actor-critic config shares, checked in this order: the actor's and the
/// critic's hidden widths, their learning rates, `gamma`, `tau`.
pub(crate) fn check_actor_critic(
    section: &str,
    hidden: [&[usize]; 2],
    lrs: [f32; 2],
    gamma: f32,
    tau: f32,
) -> Result<()> {
    for (name, h) in ["actor_hidden", "critic_hidden"].iter().zip(hidden) {
        check_hidden(format!("{section}.{name}"), h)?;
    }
    for (name, lr) in ["actor_lr", "critic_lr"].iter().zip(lrs) {
        check_lr(format!("{section}.{name}"), lr)?;
    }
    check_unit(format!("{section}.gamma"), gamma)?;
    check_unit(format!("{section}.tau"), tau)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learner::Learner;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn names_sections_and_defaults_agree() {
        for a in ALGORITHMS {
            let c = (a.default)();
            assert_eq!(c.section(), a.section, "{}", a.name);
            c.validate().unwrap();
        }
        assert_eq!(algorithm("derb-ddpg").unwrap().memory, Some("derb"));
        assert!(algorithm("ppo").is_none());
    }

    #[test]
    fn build_matches_the_action_space() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let obs = Space::uniform_box(3, -1.0, 1.0);
        let boxed = Space::uniform_box(2, -1.0, 1.0);
        let discrete = Space::Discrete { n: 5 };
        let td3 = AlgoConfig::default_for("td3").unwrap().build(&obs, &boxed, &mut rng).unwrap();
        assert_eq!((td3.name(), td3.actor().inputs(), td3.actor().outputs()), ("td3", 3, 2));
        let dqn = AlgoConfig::default_for("dqn").unwrap().build(&obs, &discrete, &mut rng).unwrap();
        assert_eq!((dqn.name(), dqn.actor().outputs()), ("dqn", 5));
        let e = AlgoConfig::default_for("dqn").unwrap().build(&obs, &boxed, &mut rng).err().unwrap().to_string();
        assert!(e.contains("discrete action space") && e.contains("td3"), "{e}");
        let e = AlgoConfig::default_for("sac").unwrap().build(&obs, &discrete, &mut rng).err().unwrap().to_string();
        assert!(e.contains("continuous action space") && e.contains("dqn"), "{e}");
    }

    #[test]
    fn validate_names_the_key_the_value_and_what_is_accepted() {
        let bad = AlgoConfig::Td3(Td3Config { tau: 2.0, ..Td3Config::default() });
        let e = bad.validate().err().unwrap().to_string();
        assert!(e.contains("td3.tau") && e.contains('2') && e.contains("(0, 1]"), "{e}");
        let bad = AlgoConfig::Dqn(DqnConfig { epsilon_end: 1.5, ..DqnConfig::default() });
        assert!(bad.validate().err().unwrap().to_string().contains("dqn.epsilon_end"));
        let bad = AlgoConfig::Sac(SacConfig { critic_hidden: vec![], ..SacConfig::default() });
        assert!(bad.validate().err().unwrap().to_string().contains("sac.critic_hidden"));
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let space = Space::uniform_box(1, -1.0, 1.0);
        assert!(bad.build(&space, &space, &mut rng).is_err());
    }

    #[test]
    fn the_config_file_section_is_the_tag() {
        let c = AlgoConfig::Ddpg(DdpgConfig { gamma: 0.9, ..DdpgConfig::default() });
        let text = toml::to_string(&c).unwrap();
        assert!(text.starts_with("[ddpg]"), "{text}");
        assert_eq!(toml::from_str::<AlgoConfig>(&text).unwrap(), c);
    }
}
