//! The actuator faults of section 5.3 and the two-phase training of section 5.3.1.
//!
//! - **Loss of effectiveness** (5.3.3), from `time_s` (default 10 s): aileron −75 %,
//!   elevator −80 %, rudder −70 % (remaining effectiveness 0.25, 0.2, 0.3), all at once.
//! - **Rudder stuck** (5.3.4) at 5° from `time_s`.
//! - **Custom**: any list of `{actuator, fault}` (the dynamics' fault kinds: loss of
//!   effectiveness, stuck, hard-over, floating), e.g. from `uav eval --fault aileron:stuck=3`.
//!
//! The thesis trains "twice": first on the healthy system, then again under actuator faults
//! (5.3.1). Mode `training` does that inside one run: the first `healthy_episodes` episodes are
//! healthy; each later one draws uniformly among no fault, loss of effectiveness and rudder
//! stuck (the thesis does not say which faults it trained on; keeping a third of the faulty
//! phase healthy keeps the healthy performance the text also asks for, "the performance on
//! healthy system is also one important goal"). Each model receives the faults of its own
//! actuators: the longitudinal model only the elevator's loss.

use serde::{Deserialize, Serialize};
use uav_dynamics::models::actuator::{Fault, FaultKind};

use crate::error::{Result, RlError};

/// The actuators of both models, by the names the dynamics give them.
pub const ACTUATORS: [&str; 4] = ["elevator", "throttle", "aileron", "rudder"];

/// Which faults an episode sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultMode {
    /// Healthy for `healthy_episodes` episodes, then drawn per episode (the default).
    #[default]
    Training,
    /// No fault.
    None,
    /// Loss of effectiveness of every surface.
    Loe,
    /// The rudder stuck.
    RudderStuck,
    /// The faults listed in `custom`.
    Custom,
}

impl FaultMode {
    /// The names of the fixed scenarios `uav eval --fault` takes (besides custom specs).
    pub const SCENARIOS: [&'static str; 3] = ["none", "loe", "rudder-stuck"];
}

/// The kinds of fault the dynamics model (see `uav_dynamics::models::actuator::FaultKind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultType {
    /// Loss of effectiveness; `value` is the remaining effectiveness in `[0, 1]`.
    LossOfEffectiveness,
    /// Stuck; `value` is the position (deg).
    Stuck,
    /// Hard-over; `value` > 0 toward the upper limit, otherwise the lower.
    HardOver,
    /// Floating; `value` is the relaxation time constant (s).
    Floating,
}

/// A fault on a named actuator. Kept flat (kind and one value) rather than as the
/// dynamics' tagged enum so that checkpoints, which use a format without self-description,
/// can store it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorFault {
    /// One of [`ACTUATORS`].
    pub actuator: String,
    /// What goes wrong.
    pub kind: FaultType,
    /// The kind's value (see [`FaultType`]).
    pub value: f64,
}

impl ActuatorFault {
    /// The dynamics' fault kind.
    pub fn fault_kind(&self) -> FaultKind {
        match self.kind {
            FaultType::LossOfEffectiveness => FaultKind::LossOfEffectiveness { effectiveness: self.value },
            FaultType::Stuck => FaultKind::Stuck { position: self.value.to_radians() },
            FaultType::HardOver => FaultKind::HardOver { toward_max: self.value > 0.0 },
            FaultType::Floating => FaultKind::Floating { time_constant_s: self.value },
        }
    }
}

/// The fault settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultConfig {
    /// Which faults. Default training.
    pub mode: FaultMode,
    /// When every fault starts (s). Default 10, the thesis's.
    pub time_s: f64,
    /// Healthy episodes before faults are drawn (mode training). Default 500, half of the
    /// tuned preset's 1,000 episodes (100 of 200 in the thesis-literal preset).
    pub healthy_episodes: u64,
    /// Remaining elevator effectiveness under loss of effectiveness. Default 0.2 (−80 %).
    pub elevator_effectiveness: f64,
    /// Remaining aileron effectiveness. Default 0.25 (−75 %).
    pub aileron_effectiveness: f64,
    /// Remaining rudder effectiveness. Default 0.3 (−70 %).
    pub rudder_effectiveness: f64,
    /// The stuck rudder's deflection (deg). Default 5.
    pub rudder_stuck_deg: f64,
    /// The faults of mode custom. Default none.
    pub custom: Vec<ActuatorFault>,
}

impl Default for FaultConfig {
    fn default() -> Self {
        Self {
            mode: FaultMode::Training,
            time_s: 10.0,
            healthy_episodes: 500,
            elevator_effectiveness: 0.2,
            aileron_effectiveness: 0.25,
            rudder_effectiveness: 0.3,
            rudder_stuck_deg: 5.0,
            custom: Vec::new(),
        }
    }
}

/// The faults of one episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum EpisodeFault {
    /// Healthy.
    #[default]
    None,
    /// Loss of effectiveness.
    Loe,
    /// Rudder stuck.
    RudderStuck,
    /// The custom list.
    Custom,
}

impl EpisodeFault {
    /// A number for telemetry: 0 none, 1 loss of effectiveness, 2 rudder stuck, 3 custom.
    pub fn code(self) -> f64 {
        match self {
            EpisodeFault::None => 0.0,
            EpisodeFault::Loe => 1.0,
            EpisodeFault::RudderStuck => 2.0,
            EpisodeFault::Custom => 3.0,
        }
    }
}

impl FaultConfig {
    /// Checks every value, naming the key at fault; a custom fault must name an actuator of
    /// one of the two models.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: String, v: String, accepted: &str| {
            Err(RlError::InvalidConfig { key, value: v, accepted: accepted.into() })
        };
        if !(self.time_s.is_finite() && self.time_s >= 0.0) {
            return bad("ftc.faults.time_s".into(), self.time_s.to_string(), "a time >= 0 s");
        }
        for (k, v) in [
            ("elevator_effectiveness", self.elevator_effectiveness),
            ("aileron_effectiveness", self.aileron_effectiveness),
            ("rudder_effectiveness", self.rudder_effectiveness),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(format!("ftc.faults.{k}"), v.to_string(), "a fraction in [0, 1]");
            }
        }
        if !(self.rudder_stuck_deg.is_finite() && self.rudder_stuck_deg.abs() <= 90.0) {
            return bad(
                "ftc.faults.rudder_stuck_deg".into(),
                self.rudder_stuck_deg.to_string(),
                "an angle in [-90, 90] deg",
            );
        }
        for (i, f) in self.custom.iter().enumerate() {
            let ok = match f.kind {
                FaultType::LossOfEffectiveness => (0.0..=1.0).contains(&f.value),
                FaultType::Stuck => f.value.abs() <= 90.0,
                FaultType::HardOver => f.value.is_finite(),
                FaultType::Floating => f.value.is_finite() && f.value > 0.0,
            };
            if !ok {
                return bad(
                    format!("ftc.faults.custom[{i}].value"),
                    f.value.to_string(),
                    "loss-of-effectiveness: [0, 1]; stuck: deg in [-90, 90]; hard-over: any sign; floating: s > 0",
                );
            }
            if !ACTUATORS.contains(&f.actuator.as_str()) {
                return bad(
                    format!("ftc.faults.custom[{i}].actuator"),
                    format!("{:?} (no such actuator)", f.actuator),
                    &ACTUATORS.join(", "),
                );
            }
        }
        if self.mode == FaultMode::Custom && self.custom.is_empty() {
            return bad("ftc.faults.custom".into(), "[]".into(), "at least one fault when mode = \"custom\"");
        }
        Ok(())
    }

    /// The faults of episode number `episode` (0-based), drawing with `draw` (a uniform
    /// number in `[0, 1)`) in the faulty phase of mode training.
    pub fn for_episode(&self, episode: u64, draw: impl FnOnce() -> f64) -> EpisodeFault {
        match self.mode {
            FaultMode::None => EpisodeFault::None,
            FaultMode::Loe => EpisodeFault::Loe,
            FaultMode::RudderStuck => EpisodeFault::RudderStuck,
            FaultMode::Custom => EpisodeFault::Custom,
            FaultMode::Training if episode < self.healthy_episodes => EpisodeFault::None,
            FaultMode::Training => match (draw() * 3.0) as u32 {
                0 => EpisodeFault::None,
                1 => EpisodeFault::Loe,
                _ => EpisodeFault::RudderStuck,
            },
        }
    }

    /// The `(actuator, fault)` pairs of an episode's faults, for both models.
    pub fn faults(&self, which: EpisodeFault) -> Vec<(String, Fault)> {
        let at = |kind| Fault { kind, start_s: self.time_s };
        let loe = |e| at(FaultKind::LossOfEffectiveness { effectiveness: e });
        match which {
            EpisodeFault::None => Vec::new(),
            EpisodeFault::Loe => vec![
                ("elevator".into(), loe(self.elevator_effectiveness)),
                ("aileron".into(), loe(self.aileron_effectiveness)),
                ("rudder".into(), loe(self.rudder_effectiveness)),
            ],
            EpisodeFault::RudderStuck => {
                vec![("rudder".into(), at(FaultKind::Stuck { position: self.rudder_stuck_deg.to_radians() }))]
            }
            EpisodeFault::Custom => self.custom.iter().map(|f| (f.actuator.clone(), at(f.fault_kind()))).collect(),
        }
    }
}

/// Parses a fault scenario as `uav eval --fault` takes it: `none`, `loe`, `rudder-stuck`,
/// or `ACTUATOR:loe=E` (remaining effectiveness `E` in `[0, 1]`) / `ACTUATOR:stuck=DEG`,
/// several joined by `+` (e.g. `aileron:loe=0.5+rudder:stuck=2`). Errors name what is
/// accepted.
pub fn parse_scenario(spec: &str) -> Result<(FaultMode, Vec<ActuatorFault>)> {
    let accepted = "none, loe, rudder-stuck, or ACTUATOR:loe=E / ACTUATOR:stuck=DEG joined by '+' \
                    (actuators: elevator, throttle, aileron, rudder)";
    let bad = |v: String, accepted: &str| {
        Err(RlError::InvalidConfig { key: "fault".into(), value: v, accepted: accepted.into() })
    };
    match spec {
        "none" => return Ok((FaultMode::None, Vec::new())),
        "loe" => return Ok((FaultMode::Loe, Vec::new())),
        "rudder-stuck" => return Ok((FaultMode::RudderStuck, Vec::new())),
        _ => {}
    }
    let mut out = Vec::new();
    for part in spec.split('+') {
        let Some((actuator, rest)) = part.split_once(':') else {
            return bad(format!("{spec:?} (unknown fault)"), accepted);
        };
        if !ACTUATORS.contains(&actuator) {
            return bad(format!("{actuator:?} in {spec:?} (no such actuator)"), "elevator, throttle, aileron, rudder");
        }
        let (kind, value) = rest.split_once('=').unwrap_or((rest, ""));
        let number = value.parse::<f64>().ok().filter(|v| v.is_finite());
        let (kind, value) = match (kind, number) {
            ("loe", Some(e)) if (0.0..=1.0).contains(&e) => (FaultType::LossOfEffectiveness, e),
            ("stuck", Some(deg)) if deg.abs() <= 90.0 => (FaultType::Stuck, deg),
            ("loe" | "stuck", _) => {
                return bad(format!("{part:?} (bad value)"), "loe=E with E in [0, 1], stuck=DEG with |DEG| <= 90");
            }
            _ => return bad(format!("{part:?} (unknown fault kind {kind:?})"), "loe=E or stuck=DEG"),
        };
        out.push(ActuatorFault { actuator: actuator.to_string(), kind, value });
    }
    Ok((FaultMode::Custom, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn training_is_healthy_first_then_draws_every_fault() {
        let c = FaultConfig { healthy_episodes: 3, ..Default::default() };
        for e in 0..3 {
            assert_eq!(c.for_episode(e, || 0.9), EpisodeFault::None);
        }
        assert_eq!(c.for_episode(3, || 0.1), EpisodeFault::None);
        assert_eq!(c.for_episode(3, || 0.5), EpisodeFault::Loe);
        assert_eq!(c.for_episode(3, || 0.99), EpisodeFault::RudderStuck);
        let loe = c.faults(EpisodeFault::Loe);
        assert_eq!(loe.len(), 3);
        assert!(loe.iter().all(|(_, f)| f.start_s == 10.0));
        assert_eq!(loe[0].1.kind, FaultKind::LossOfEffectiveness { effectiveness: 0.2 });
    }

    #[test]
    fn scenarios_parse_and_bad_ones_name_what_is_accepted() {
        assert_eq!(parse_scenario("loe").unwrap().0, FaultMode::Loe);
        let (m, f) = parse_scenario("aileron:loe=0.5+rudder:stuck=2").unwrap();
        assert_eq!(m, FaultMode::Custom);
        assert_eq!(f[1].fault_kind(), FaultKind::Stuck { position: 2f64.to_radians() });
        let e = parse_scenario("flap:stuck=5").unwrap_err().to_string();
        assert!(e.contains("\"flap\"") && e.contains("no such actuator") && e.contains("aileron, rudder"), "{e}");
        let e = parse_scenario("engine-fire").unwrap_err().to_string();
        assert!(e.contains("unknown fault") && e.contains("rudder-stuck"), "{e}");
        assert!(parse_scenario("rudder:loe=1.5").is_err());
        let c = FaultConfig {
            mode: FaultMode::Custom,
            custom: vec![ActuatorFault { actuator: "canard".into(), kind: FaultType::HardOver, value: 1.0 }],
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("ftc.faults.custom[0].actuator"));
    }
}
