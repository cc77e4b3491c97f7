//! Auto-landing (section 4.3) as a task: TD3 trained by TILT (Algorithm 5) from the PID
//! expert, evaluated by Fig. 4.27's classes on either platform motion and on the nominal
//! ("sim") or the mismatched ("real") vehicle.

use crate::algo::{AlgoConfig, Td3Config};
use crate::error::{Result, RlError};
use crate::noise::NoiseConfig;
use crate::replay::MemoryConfig;
use crate::task::{Baseline, Expert, ExpertBaseline, Outcomes, Setup, Task};
use crate::tilt::TiltConfig;
use crate::trainer::TrainConfig;

use super::{ExpertConfig, Landing, LandingConfig, ModelKind, MotionChoice, PidExpert, RandomizeConfig};

/// The landing task.
#[derive(Debug, Clone, Copy, Default)]
pub struct LandingTask;

impl Expert for PidExpert {
    fn reset(&mut self) {
        PidExpert::reset(self);
    }

    fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        PidExpert::act(self, obs, action);
    }
}

impl Task for LandingTask {
    const NAME: &'static str = "landing";
    const GYM_ID: &'static str = "uav/Landing-v0";
    const SUMMARY: &'static str = "a quadrotor lands on a shuttling or circling platform (section 4.3): accelerations through the cascaded controller";
    const MAX_EPISODE_STEPS: Option<u32> = Some(300);
    const SECTION: Option<&'static str> = Some("landing");
    const ALGOS: &'static [&'static str] = &["td3"];
    /// A platform motion, on the nominal vehicle or (`-real`) on the mismatched one.
    const SCENARIOS: &'static [&'static str] =
        &["both", "shuttle", "circle", "both-real", "shuttle-real", "circle-real"];
    /// The thesis flew 100 landings per controller (Fig. 4.28).
    const EVAL_EPISODES: u32 = 100;
    const OUTCOMES: Option<Outcomes> =
        Some(Outcomes { metric: "landing_class", classes: &["centre", "platform", "failure"] });
    const BASELINES: &'static [&'static str] = &["pid"];
    const TILT: bool = true;
    type Config = LandingConfig;
    type Env = Landing;

    /// TD3 with the thesis's networks (3 × 32, lr 1e-3, gamma 0.98, tau 0.003), trained by
    /// TILT. Not given by the thesis: 100,000 simulated steps for the sim TD3 stage (about
    /// 1,000 episodes; the thesis's 10,000 episodes do not fit minutes on one core), batch
    /// 64, Gaussian exploration sigma 0.05 (the thesis: "good control signal always lies in
    /// a narrow range"; with 0.1 the cloned actor's first noisy flights already ended in
    /// faster, off-centre touchdowns), 1,000 random steps before TD3 from scratch learns.
    /// Training flies randomised vehicles (`landing.randomize.enabled = true`, see
    /// [`super::randomize`]): the demonstrations, the polishing and TD3 from scratch; the
    /// evaluation scenarios and the transfer stage fly the nominal or the "real" vehicle.
    fn preset(algo: &str, _preset: &str) -> Setup<LandingConfig> {
        let train = TrainConfig {
            total_steps: 100_000,
            max_episodes: 0,
            learning_starts: 1_000,
            train_freq: 1,
            gradient_steps: 1,
            batch_size: 64,
            buffer_size: 200_000,
            memory: MemoryConfig::Uniform,
            noise: NoiseConfig::Gaussian { sigma: 0.05 },
            eval_every: 20_000,
            eval_episodes: 10,
            eval_seed: 1_000_000_000,
            checkpoint_every: 20_000,
            eval_every_episodes: 0,
            eval_fixed_seeds: false,
        };
        Setup {
            algo: algo.into(),
            learner: AlgoConfig::Td3(Td3Config::default()),
            train,
            task: LandingConfig {
                randomize: RandomizeConfig { enabled: true, ..RandomizeConfig::default() },
                ..LandingConfig::default()
            },
            tilt: Some(TiltConfig::default()),
        }
    }

    fn validate(config: &LandingConfig) -> Result<()> {
        config.validate()
    }

    fn check(s: &Setup<LandingConfig>) -> Result<()> {
        if s.train.memory.name() != "uniform" {
            return Err(RlError::InvalidConfig {
                key: "train.memory".into(),
                value: format!("buffer '{}' on landing", s.train.memory.name()),
                accepted: "uniform".into(),
            });
        }
        Ok(())
    }

    fn scenario(config: &LandingConfig, name: &str) -> Result<LandingConfig> {
        // `MOTION`, `MOTION-sim` or `MOTION-real`; the errors name the part that is wrong,
        // as the command line's --platform and --model give them.
        let (motion, model) = match name.rsplit_once('-') {
            Some((m, kind)) => (m, kind),
            None => (name, "sim"),
        };
        let motion = MotionChoice::by_name(motion).map_err(|_| RlError::InvalidConfig {
            key: "platform".into(),
            value: format!("{motion:?} (of scenario {name:?})"),
            accepted: format!("{} (scenarios: {})", MotionChoice::NAMES.join(", "), Self::SCENARIOS.join(", ")),
        })?;
        let model = ModelKind::by_name(model).map_err(|_| RlError::InvalidConfig {
            key: "model".into(),
            value: format!("{model:?} (of scenario {name:?})"),
            accepted: ModelKind::NAMES.join(", "),
        })?;
        // A scenario flies the named vehicle itself: no drawn vehicles.
        let randomize = RandomizeConfig { enabled: false, ..config.randomize };
        Ok(LandingConfig { motion, model, randomize, ..config.clone() })
    }

    fn build(config: &LandingConfig, seed: u64) -> Result<Landing> {
        Landing::new(config.clone(), seed)
    }

    fn baseline(name: &str, config: &LandingConfig) -> Result<Box<dyn Baseline<Landing>>> {
        match name {
            "pid" => Ok(Box::new(ExpertBaseline(PidExpert::new(ExpertConfig::default(), config)))),
            other => Err(RlError::InvalidConfig {
                key: "baseline".into(),
                value: format!("{other:?}"),
                accepted: Self::BASELINES.join(", "),
            }),
        }
    }

    fn expert(config: &LandingConfig) -> Option<Box<dyn Expert>> {
        Some(Box::new(PidExpert::new(ExpertConfig::default(), config)))
    }

    /// The mismatched stand-in for the flight tests: the same settings on the "real" model.
    fn transfer(config: &LandingConfig) -> Option<LandingConfig> {
        let randomize = RandomizeConfig { enabled: false, ..config.randomize };
        Some(LandingConfig { model: ModelKind::Real, randomize, ..config.clone() })
    }
}
