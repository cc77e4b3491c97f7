//! How a landing trial ends: the classes of Fig. 4.27 and the rule that assigns them.

use serde::{Deserialize, Serialize};

use super::LandingConfig;

/// The class of a landing trial (Fig. 4.27).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LandingClass {
    /// On the deck, within the centre threshold.
    Centre,
    /// On the deck, beyond the centre threshold.
    Platform,
    /// Anything else.
    Failure,
}

impl LandingClass {
    /// The code `episode_info` reports in its `landing_class` metric.
    pub fn code(self) -> f64 {
        match self {
            Self::Centre => 0.0,
            Self::Platform => 1.0,
            Self::Failure => 2.0,
        }
    }

    /// The class of a `landing_class` metric value.
    pub fn from_code(code: f64) -> Self {
        if code == 0.0 {
            Self::Centre
        } else if code == 1.0 {
            Self::Platform
        } else {
            Self::Failure
        }
    }
}

/// Classifies a touchdown: over the deck or not, its horizontal distance from the deck
/// centre (m) and its sink rate relative to the deck (m/s, positive down).
pub fn classify(c: &LandingConfig, over_deck: bool, horizontal_m: f64, sink_m_s: f64) -> LandingClass {
    if !over_deck || sink_m_s > c.crash_speed_m_s {
        LandingClass::Failure
    } else if horizontal_m < c.centre_threshold_m {
        LandingClass::Centre
    } else {
        LandingClass::Platform
    }
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Outcome {
    pub(super) class: LandingClass,
    pub(super) horizontal_m: f64,
    pub(super) sink_m_s: f64,
    pub(super) time_s: f64,
}
