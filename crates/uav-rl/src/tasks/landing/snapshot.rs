//! A landing environment in a checkpoint: not its models' states, which the dynamics keep
//! private, but what replays the episode to them.

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Landing, LandingConfig};
use crate::env::{Env, ResetOptions};
use crate::error::Result;

/// What a checkpoint stores of the environment: its config, the generator as it was at the
/// episode's reset and the actions since. Loading rebuilds the models and replays the
/// episode, which reproduces every state (controller integrals, gusts, sensor noise) bit
/// for bit, since the simulation is deterministic.
#[derive(Serialize, Deserialize)]
struct Snapshot {
    started: bool,
    start_rng: ChaCha8Rng,
    start_state: Option<Vec<f64>>,
    actions: Vec<[f32; 3]>,
}

impl Serialize for Landing {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        // The current generator is a function of the start one and the actions (replay
        // redraws the same numbers), so it is not stored separately.
        let snap = Snapshot {
            started: self.started,
            start_rng: if self.started { self.start_rng.clone() } else { self.rng.clone() },
            start_state: self.start_state.clone(),
            actions: self.actions.clone(),
        };
        (&self.config, snap).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Landing {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let (config, snap): (LandingConfig, Snapshot) = Deserialize::deserialize(d)?;
        Landing::replay_from(config, snap).map_err(serde::de::Error::custom)
    }
}

impl Landing {
    /// The environment a [`Snapshot`] describes: a fresh one, its generator as it was at
    /// the episode's reset, the episode replayed.
    fn replay_from(config: LandingConfig, snap: Snapshot) -> Result<Self> {
        let mut env = Landing::new(config, 0)?;
        env.rng = snap.start_rng;
        if snap.started {
            let mut obs = [0.0f32; 9];
            env.reset(None, &ResetOptions { state: snap.start_state }, &mut obs)?;
            for a in &snap.actions {
                env.step(a, &mut obs);
            }
        }
        Ok(env)
    }
}
