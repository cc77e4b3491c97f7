//! The fault-tolerant control tasks (chapter 5), `ftc-lon` and `ftc-lat`: SAC with the
//! thesis's settings, the tuned PID as the classical baseline, fault scenarios for
//! evaluation. Trained together they are the `ftc` group (one directory, two agents).

use uav_dynamics::control::ftc_pid::{FtcPid, FtcPidConfig};

use crate::algo::{AlgoConfig, SacConfig};
use crate::env::StepOutcome;
use crate::error::{Result, RlError};
use crate::task::{Baseline, Setup, Task};
use crate::trainer::TrainConfig;

use super::faults::parse_scenario;
use super::{Axis, FtcConfig, FtcEnv, ProfileKind};

/// The longitudinal agent: altitude with the elevator (eqs. 5.29-5.32).
#[derive(Debug, Clone, Copy, Default)]
pub struct FtcLonTask;

/// The lateral agent: heading and bank with aileron and rudder (eqs. 5.33-5.36).
#[derive(Debug, Clone, Copy, Default)]
pub struct FtcLatTask;

/// Section 5.3.1's settings: SAC (Algorithm 6) with lr 1e-3, gamma 0.98, tau 3e-3 (the
/// printed eq. 5.13 keeps `ρ` of the old target, which with `ρ ≪ 1` would copy the critic
/// every step; the text's "smooth parameter ρ = 3e-3" is the usual Polyak rate), three
/// hidden layers of 32, 1,000-step episodes. Not given by the thesis: batch 64, 1,000 random
/// steps, a buffer of 200,000 transitions, an evaluation of 2 episodes every 50,000 steps.
///
/// Preset `tuned` (the default): 1,000 episodes per agent, the first 500 healthy (the two
/// trainings of 5.3.1), the task's defaults ([`FtcConfig`]: agents at 5 Hz, error scales
/// of 5° and 5 m, bank weight 0.1) and a target entropy of `-2 |A|` (`-2` lon, `-4` lat;
/// with SAC's `-|A|` the policies kept enough noise to miss the bank reference by several
/// degrees). Preset `thesis`: 200 episodes, the first 100 healthy, [`FtcConfig::thesis`],
/// target entropy `-|A|`.
fn preset(axis: Axis, algo: &str, name: &str) -> Setup<FtcConfig> {
    let thesis = name == "thesis";
    let train = TrainConfig {
        total_steps: 100_000_000,
        max_episodes: if thesis { 200 } else { 1_000 },
        learning_starts: 1_000,
        batch_size: 64,
        buffer_size: 200_000,
        eval_every: 50_000,
        eval_episodes: 2,
        checkpoint_every: 50_000,
        ..TrainConfig::default()
    };
    let dims = match axis {
        Axis::Lon => 1.0,
        Axis::Lat => 2.0,
    };
    let sac = SacConfig { target_entropy: (!thesis).then_some(-2.0 * dims), ..SacConfig::default() };
    Setup {
        algo: algo.into(),
        learner: AlgoConfig::Sac(sac),
        train,
        task: if thesis { FtcConfig::thesis() } else { FtcConfig::default() },
        tilt: None,
    }
}

/// The settings set to fly the fault scenario `spec` (`none`, `loe`, `rudder-stuck`, or
/// `ACTUATOR:loe=E` / `ACTUATOR:stuck=DEG` joined by '+') on the evaluation references, or,
/// with `@random` after it (`loe@random`), on references drawn per episode from
/// `ftc.reference` as in training but from the evaluation's own seeds: the held-out check
/// of a controller tuned on the one evaluation profile. `@evaluation` names the default.
pub fn with_fault(config: &FtcConfig, spec: &str) -> Result<FtcConfig> {
    let (faults, references) = spec.split_once('@').unwrap_or((spec, "evaluation"));
    let profile = match references {
        "evaluation" => ProfileKind::Evaluation,
        "random" => ProfileKind::Random,
        other => {
            return Err(RlError::InvalidConfig {
                key: "references".into(),
                value: format!("{other:?}"),
                accepted: "evaluation (the fixed profile of Figs. 5.3-5.6), random (drawn per episode)".into(),
            });
        }
    };
    let (mode, custom) = parse_scenario(faults)?;
    let mut cfg = config.clone();
    cfg.faults.mode = mode;
    cfg.faults.custom = custom;
    cfg.reference.profile = profile;
    cfg.validate()?;
    Ok(cfg)
}

/// The tuned PID baseline: it commands the surfaces directly (its throttle output is
/// dropped: the environment's speed loop holds the throttle with the same gains).
#[derive(Debug)]
pub struct PidBaseline {
    config: FtcPidConfig,
    pid: FtcPid,
}

impl PidBaseline {
    /// The PID with its tuned gains.
    pub fn new() -> Result<Self> {
        let config = FtcPidConfig::default();
        Ok(Self { pid: FtcPid::new(config)?, config })
    }
}

impl Baseline<FtcEnv> for PidBaseline {
    fn reset(&mut self, _env: &FtcEnv) {
        if let Ok(pid) = FtcPid::new(self.config) {
            self.pid = pid;
        }
    }

    fn step(&mut self, env: &mut FtcEnv, obs: &mut [f32]) -> StepOutcome {
        let command = env.pid_command(&mut self.pid);
        env.step_command(command, obs)
    }
}

fn pid(name: &str, accepted: &[&str]) -> Result<Box<dyn Baseline<FtcEnv>>> {
    match name {
        "pid" => Ok(Box::new(PidBaseline::new()?)),
        other => Err(RlError::InvalidConfig {
            key: "baseline".into(),
            value: format!("{other:?}"),
            accepted: accepted.join(", "),
        }),
    }
}

macro_rules! ftc_task {
    ($task:ty, $name:literal, $gym:literal, $axis:expr, $summary:literal) => {
        impl Task for $task {
            const NAME: &'static str = $name;
            const GYM_ID: &'static str = $gym;
            const SUMMARY: &'static str = $summary;
            const MAX_EPISODE_STEPS: Option<u32> = Some(1000);
            const SECTION: Option<&'static str> = Some("ftc");
            const ALGOS: &'static [&'static str] = &["sac"];
            const PRESETS: &'static [&'static str] = &["tuned", "thesis"];
            /// Fault scenarios from 10 s on the evaluation references; any spec
            /// [`with_fault`] accepts works too (`loe@random`: on drawn references).
            const SCENARIOS: &'static [&'static str] = &["none", "loe", "rudder-stuck"];
            /// The evaluation references without a fault: the training references are
            /// random draws.
            const DEFAULT_SCENARIO: Option<&'static str> = Some("none");
            const EVAL_EPISODES: u32 = 1;
            const BASELINES: &'static [&'static str] = &["pid"];
            type Config = FtcConfig;
            type Env = FtcEnv;

            fn preset(algo: &str, preset_name: &str) -> Setup<FtcConfig> {
                preset($axis, algo, preset_name)
            }

            fn validate(config: &FtcConfig) -> Result<()> {
                config.validate()
            }

            fn variant(config: &FtcConfig) -> Option<&'static str> {
                (!config.robust_terms).then_some("no-robust")
            }

            fn scenario(config: &FtcConfig, name: &str) -> Result<FtcConfig> {
                with_fault(config, name)
            }

            fn build(config: &FtcConfig, seed: u64) -> Result<FtcEnv> {
                FtcEnv::new($axis, config.clone(), seed)
            }

            fn baseline(name: &str, _config: &FtcConfig) -> Result<Box<dyn Baseline<FtcEnv>>> {
                pid(name, Self::BASELINES)
            }
        }
    };
}

ftc_task!(
    FtcLonTask,
    "ftc-lon",
    "uav/FtcLongitudinal-v0",
    Axis::Lon,
    "fault-tolerant altitude tracking with the elevator (chapter 5, eqs. 5.29-5.32), faults at 10 s"
);
ftc_task!(
    FtcLatTask,
    "ftc-lat",
    "uav/FtcLateral-v0",
    Axis::Lat,
    "fault-tolerant heading and bank tracking with aileron and rudder (chapter 5, eqs. 5.33-5.36), faults at 10 s"
);
