//! Formation control (section 4.2) as a task: TD3 with the prioritized dynamic-capacity
//! buffer (the default) or DDPG, through the three-case curriculum.

use crate::algo::{AlgoConfig, DdpgConfig, Td3Config};
use crate::error::Result;
use crate::noise::NoiseConfig;
use crate::replay::MemoryConfig;
use crate::task::{Baseline, Setup, Task};
use crate::trainer::TrainConfig;

use super::baseline::PdLaw;
use super::{FormationEnv, FormationScenario, FormationTaskConfig};

/// The formation task.
#[derive(Debug, Clone, Copy, Default)]
pub struct FormationTask;

impl Task for FormationTask {
    const NAME: &'static str = "formation";
    const GYM_ID: &'static str = "uav/Formation-v0";
    const SUMMARY: &'static str = "four followers hold a triangle behind a leader (section 4.2); the joint observation is 4 x 12, the action 4 x 3";
    const SECTION: Option<&'static str> = Some("formation");
    const ALGOS: &'static [&'static str] = &["td3", "ddpg"];
    const SCENARIOS: &'static [&'static str] = &FormationScenario::NAMES;
    const BASELINES: &'static [&'static str] = &["pd"];
    type Config = FormationTaskConfig;
    type Env = FormationEnv;

    /// Section 4.2.4's settings: TD3 (Algorithm 4) with lr 1e-3, gamma 0.98, tau 0.003,
    /// three hidden layers of 32, policy delay 2; the prioritized dynamic-capacity buffer
    /// (4.48-4.55); the curriculum of 3 x 2,000 episodes. Not given by the thesis: Gaussian
    /// exploration sigma 0.1 (TD3's usual); two updates a step on batches of 64, one update
    /// per two stored transitions (a step stores one per follower); 1,000 random steps; a
    /// uniform or prioritized buffer of 100,000 transitions (the DCRB's initial capacity).
    ///
    /// The updates a step are what a formation training's time goes to. With section 4.1's
    /// batch of 20 and one update a step, 1,000 episodes of case 1 ended at 1% success
    /// against 14% with four updates on batches of 64 (the earlier default). Two updates
    /// train the curriculum in about half the time and held the slots as closely: a quarter
    /// of the curriculum (3 x 300 episodes), seeds 0, 1, 2, steady error scenario 1 / 2
    /// 0.72 / 0.99 m against 0.81 / 1.29 m with four (`--set train.gradient_steps=4`). At
    /// the full curriculum the final policies spread more than the settings differ (seeds
    /// 0 and 1: two 1.27 / 2.72 and 0.85 / 1.19 m, four 0.65 / 0.81 and 2.03 / 4.13 m).
    /// Fewer, larger updates were no faster (the kernels are arithmetic-bound at this size)
    /// and held them worse (seed 0, the same budget: two of 128 rows 0.95 / 1.03 m, one of
    /// 256 2.49 / 1.65 m).
    fn preset(algo: &str, _preset: &str) -> Setup<FormationTaskConfig> {
        let train = TrainConfig {
            total_steps: 100_000_000,
            max_episodes: 6_000,
            learning_starts: 1_000,
            batch_size: 64,
            gradient_steps: 2,
            buffer_size: 100_000,
            memory: MemoryConfig::by_name("per-dcrb").expect("a known kind"),
            noise: NoiseConfig::Gaussian { sigma: 0.1 },
            eval_every: 400_000,
            eval_episodes: 5,
            checkpoint_every: 400_000,
            ..TrainConfig::default()
        };
        let learner = match algo {
            "ddpg" => AlgoConfig::Ddpg(DdpgConfig::default()),
            _ => AlgoConfig::Td3(Td3Config::default()),
        };
        Setup { algo: algo.into(), learner, train, task: FormationTaskConfig::default(), tilt: None }
    }

    fn validate(config: &FormationTaskConfig) -> Result<()> {
        config.validate()
    }

    fn scenario(config: &FormationTaskConfig, name: &str) -> Result<FormationTaskConfig> {
        Ok(FormationTaskConfig { scenario: FormationScenario::by_name(name)?, ..config.clone() })
    }

    fn baseline(name: &str, _config: &FormationTaskConfig) -> Result<Box<dyn Baseline<FormationEnv>>> {
        match name {
            "pd" => Ok(Box::new(PdLaw::default())),
            other => Err(crate::RlError::InvalidConfig {
                key: "baseline".into(),
                value: format!("{other:?}"),
                accepted: Self::BASELINES.join(", "),
            }),
        }
    }

    fn build(config: &FormationTaskConfig, seed: u64) -> Result<FormationEnv> {
        FormationEnv::new(config.clone(), seed)
    }
}
