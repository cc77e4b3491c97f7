//! The leader of the formation: a trajectory drawn per episode from its case and a seed,
//! which is all a checkpoint stores of it.

use std::f64::consts::PI;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use uav_dynamics::trajectories::{
    Circle, CircleConfig, GrowingCircle, GrowingCircleConfig, LeaderTrajectory, RandomConfig, RandomTrajectory,
    SineConfig, SineWave,
};

use super::config::{CASE1_MAX_LATERAL_MPS2, FormationScenario};
use crate::error::{Result, RlError};

/// The leader's trajectory, serialised as the case and the seed it was drawn from.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Leader {
    pub(super) case: FormationScenario,
    pub(super) seed: u64,
    pub(super) path: LeaderTrajectory,
}

impl Leader {
    pub(super) fn draw(case: FormationScenario, seed: u64) -> Result<Self> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let path = match case {
            FormationScenario::Case1 => {
                // The speed is capped so that the leader's lateral acceleration stays within
                // CASE1_MAX_LATERAL_MPS2 (see its documentation).
                let speed: f64 = rng.random_range(12.0..20.0);
                let heading = rng.random_range(-PI..PI);
                if rng.random::<bool>() {
                    let radius: f64 = rng.random_range(100.0..300.0);
                    LeaderTrajectory::Circle(Circle::new(&CircleConfig {
                        start_m: [0.0; 3],
                        heading_rad: heading,
                        speed_mps: speed.min((CASE1_MAX_LATERAL_MPS2 * radius).sqrt()),
                        radius_m: radius,
                        turn_right: rng.random(),
                    })?)
                } else {
                    let amplitude: f64 = rng.random_range(10.0..30.0);
                    let wavelength: f64 = rng.random_range(300.0..600.0);
                    let k = 2.0 * PI / wavelength;
                    LeaderTrajectory::Sine(SineWave::new(&SineConfig {
                        start_m: [0.0; 3],
                        heading_rad: heading,
                        speed_mps: speed.min((CASE1_MAX_LATERAL_MPS2 / (amplitude * k * k)).sqrt()),
                        amplitude_m: amplitude,
                        wavelength_m: wavelength,
                    })?)
                }
            }
            FormationScenario::Case2 | FormationScenario::Case3 => {
                let base =
                    if case == FormationScenario::Case2 { RandomConfig::planar() } else { RandomConfig::spatial() };
                let cfg = RandomConfig {
                    start_m: [0.0; 3],
                    heading_rad: rng.random_range(-PI..PI),
                    speed_mps: rng.random_range(12.0..26.0),
                    ..base
                };
                LeaderTrajectory::Random(RandomTrajectory::from_rng(&cfg, &mut rng)?)
            }
            FormationScenario::Scenario1 => LeaderTrajectory::Sine(SineWave::new(&SineConfig::default())?),
            FormationScenario::Scenario2 => {
                LeaderTrajectory::GrowingCircle(GrowingCircle::new(&GrowingCircleConfig::default())?)
            }
            FormationScenario::Curriculum => return Err(RlError::Internal("the curriculum picks a case".into())),
        };
        Ok(Self { case, seed, path })
    }
}

impl Serialize for Leader {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        (self.case, self.seed).serialize(s)
    }
}

impl<'de> Deserialize<'de> for Leader {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let (case, seed) = <(FormationScenario, u64)>::deserialize(d)?;
        Leader::draw(case, seed).map_err(serde::de::Error::custom)
    }
}
