//! The aircraft model an FTC agent flies, with its episode's faults and every command
//! applied since the reset, which is how a checkpoint stores it.

use nalgebra::{SVector, Vector2};
use serde::{Deserialize, Serialize};
use uav_dynamics::models::actuator::Fault;
use uav_dynamics::models::fixed_wing_linear::{FixedWingLat, FixedWingLinear, FixedWingLon};

use super::Axis;
use crate::error::Result;

/// One of the two models.
#[derive(Debug, Clone, PartialEq)]
enum Model {
    Lon(FixedWingLon),
    Lat(FixedWingLat),
}

/// The model with its episode's faults and every command applied since the reset. It is
/// serialised as those (not as the actuators' internal state, which the dynamics keep
/// private) and rebuilt by replaying the commands, which the exact discretisation repeats
/// bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Plant {
    model: Model,
    axis: Axis,
    lon: uav_dynamics::models::fixed_wing_linear::FixedWingLonConfig,
    lat: uav_dynamics::models::fixed_wing_linear::FixedWingLatConfig,
    initial: SVector<f64, 5>,
    faults: Vec<(String, Fault)>,
    commands: Vec<[f64; 2]>,
}

/// A fault as the checkpoint stores it: actuator, kind code, value, start (the dynamics'
/// internally tagged enum needs a self-describing format).
type FaultRecord = (String, u8, f64, f64);

fn fault_record((name, f): &(String, Fault)) -> FaultRecord {
    use uav_dynamics::models::actuator::FaultKind as K;
    let (code, v) = match f.kind {
        K::LossOfEffectiveness { effectiveness } => (0, effectiveness),
        K::Stuck { position } => (1, position),
        K::HardOver { toward_max } => (2, f64::from(u8::from(toward_max))),
        K::Floating { time_constant_s } => (3, time_constant_s),
    };
    (name.clone(), code, v, f.start_s)
}

fn fault_of((name, code, v, start_s): &FaultRecord) -> (String, Fault) {
    use uav_dynamics::models::actuator::FaultKind as K;
    let kind = match code {
        0 => K::LossOfEffectiveness { effectiveness: *v },
        1 => K::Stuck { position: *v },
        2 => K::HardOver { toward_max: *v > 0.0 },
        _ => K::Floating { time_constant_s: *v },
    };
    (name.clone(), Fault { kind, start_s: *start_s })
}

#[derive(Serialize, Deserialize)]
struct PlantRecord {
    axis: Axis,
    lon: uav_dynamics::models::fixed_wing_linear::FixedWingLonConfig,
    lat: uav_dynamics::models::fixed_wing_linear::FixedWingLatConfig,
    initial: [f64; 5],
    faults: Vec<FaultRecord>,
    commands: Vec<[f64; 2]>,
}

impl Serialize for Plant {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        PlantRecord {
            axis: self.axis,
            lon: self.lon,
            lat: self.lat,
            initial: self.initial.into(),
            faults: self.faults.iter().map(fault_record).collect(),
            commands: self.commands.clone(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Plant {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let r = PlantRecord::deserialize(d)?;
        let mut p = Plant::new(r.axis, r.lon, r.lat).map_err(serde::de::Error::custom)?;
        let faults: Vec<(String, Fault)> = r.faults.iter().map(fault_of).collect();
        p.reset(&faults, SVector::from(r.initial)).map_err(serde::de::Error::custom)?;
        for c in &r.commands {
            p.step(Vector2::new(c[0], c[1]));
        }
        Ok(p)
    }
}

impl Plant {
    pub(super) fn new(
        axis: Axis,
        lon: uav_dynamics::models::fixed_wing_linear::FixedWingLonConfig,
        lat: uav_dynamics::models::fixed_wing_linear::FixedWingLatConfig,
    ) -> Result<Self> {
        let model = match axis {
            Axis::Lon => Model::Lon(FixedWingLon::new(lon)?),
            Axis::Lat => Model::Lat(FixedWingLat::new(lat)?),
        };
        Ok(Self { model, axis, lon, lat, initial: SVector::zeros(), faults: Vec::new(), commands: Vec::new() })
    }

    pub(super) fn linear(&self) -> &FixedWingLinear {
        match &self.model {
            Model::Lon(m) => m,
            Model::Lat(m) => m,
        }
    }

    fn linear_mut(&mut self) -> &mut FixedWingLinear {
        match &mut self.model {
            Model::Lon(m) => m,
            Model::Lat(m) => m,
        }
    }

    /// Back to `x0` at time zero with the faults of this model's actuators among `faults`.
    pub(super) fn reset(&mut self, faults: &[(String, Fault)], x0: SVector<f64, 5>) -> Result<()> {
        let m = self.linear_mut();
        m.clear_faults();
        let mut mine = Vec::new();
        for (name, fault) in faults {
            if m.actuators().index(name).is_ok() {
                m.inject_fault(name, *fault)?;
                mine.push((name.clone(), *fault));
            }
        }
        m.reset();
        m.set_state(x0);
        self.faults = mine;
        self.initial = x0;
        self.commands.clear();
        Ok(())
    }

    pub(super) fn step(&mut self, u: Vector2<f64>) {
        self.commands.push([u[0], u[1]]);
        self.linear_mut().step(&u);
    }

    pub(super) fn fault_active(&self) -> bool {
        let a = self.linear().actuators();
        (0..2).any(|i| a.actuator(i).fault_active())
    }
}
