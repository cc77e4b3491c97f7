//! A hover environment in a checkpoint: not its models' states, which the dynamics keep
//! private, but what replays the episode to them (as the landing task's).

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Hover, HoverConfig};
use crate::env::{Env, ResetOptions};
use crate::error::Result;

/// The config, the generator as it was at the episode's reset and the actions since.
/// Loading rebuilds the models and replays the episode, which reproduces every state
/// (controller integrals, gusts, the waypoints drawn) bit for bit.
#[derive(Serialize, Deserialize)]
struct Snapshot {
    started: bool,
    start_rng: ChaCha8Rng,
    start_state: Option<Vec<f64>>,
    actions: Vec<[f32; 3]>,
}

impl Serialize for Hover {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let snap = Snapshot {
            started: self.started,
            start_rng: if self.started { self.start_rng.clone() } else { self.rng.clone() },
            start_state: self.start_state.clone(),
            actions: self.actions.clone(),
        };
        (&self.config, snap).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Hover {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let (config, snap): (HoverConfig, Snapshot) = Deserialize::deserialize(d)?;
        Hover::replay_from(config, snap).map_err(serde::de::Error::custom)
    }
}

impl Hover {
    fn replay_from(config: HoverConfig, snap: Snapshot) -> Result<Self> {
        let mut env = Hover::new(config, 0)?;
        env.rng = snap.start_rng;
        if snap.started {
            let mut obs = [0.0f32; super::OBS_LEN];
            env.reset(None, &ResetOptions { state: snap.start_state }, &mut obs)?;
            for a in &snap.actions {
                env.step(a, &mut obs);
            }
        }
        Ok(env)
    }
}
