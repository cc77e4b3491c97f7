//! A hover environment in a checkpoint: its config and the [`EpisodeLog`] that replays
//! its episode.

use serde::{Deserialize, Serialize};

use super::{Hover, HoverConfig};
use crate::tasks::episode_log::EpisodeLog;

impl Serialize for Hover {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        (&self.config, self.log.snapshot(&self.rng)).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Hover {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let (config, log): (HoverConfig, EpisodeLog) = Deserialize::deserialize(d)?;
        let mut env = Hover::new(config, 0).map_err(serde::de::Error::custom)?;
        env.rng = log.start_rng();
        log.replay(&mut env).map_err(serde::de::Error::custom)?;
        Ok(env)
    }
}
