//! Pendulum-v1 as a task: the reference that checks the learners against published
//! results, with RL Zoo's settings (`zoo`, the default) and the thesis's (`thesis`).

use crate::algo::{AlgoConfig, DdpgConfig, SacConfig, Td3Config};
use crate::error::{Result, RlError};
use crate::noise::NoiseConfig;
use crate::task::{Setup, Task};
use crate::trainer::TrainConfig;

use super::Pendulum;

/// The Pendulum-v1 task.
#[derive(Debug, Clone, Copy, Default)]
pub struct PendulumTask;

impl Task for PendulumTask {
    const NAME: &'static str = "pendulum";
    const GYM_ID: &'static str = "uav/Pendulum-v1";
    const SUMMARY: &'static str = "Gymnasium's Pendulum-v1, the reference task that checks the learning core";
    const MAX_EPISODE_STEPS: Option<u32> = Some(200);
    const SECTION: Option<&'static str> = None;
    const ALGOS: &'static [&'static str] = &["td3", "ddpg", "sac"];
    const PRESETS: &'static [&'static str] = &["zoo", "thesis"];
    type Config = ();
    type Env = Pendulum;

    fn preset(algo: &str, preset: &str) -> Setup<()> {
        let (train, learner) = match (preset, algo) {
            // RL Zoo's SAC for Pendulum-v1 (sac.yml): lr 1e-3, 20,000 steps; the rest SB3's
            // defaults: [256, 256], batch 256, gamma 0.99, tau 0.005, learning starts 100,
            // automatic temperature with target entropy -|A|.
            ("zoo", "sac") => (
                TrainConfig {
                    total_steps: 20_000,
                    learning_starts: 100,
                    batch_size: 256,
                    buffer_size: 1_000_000,
                    ..TrainConfig::default()
                },
                AlgoConfig::Sac(SacConfig {
                    actor_hidden: vec![256, 256],
                    critic_hidden: vec![256, 256],
                    actor_lr: 1e-3,
                    critic_lr: 1e-3,
                    alpha_lr: 1e-3,
                    gamma: 0.99,
                    tau: 0.005,
                    ..SacConfig::default()
                }),
            ),
            // RL Zoo's hyperparameters for Pendulum-v1 (td3.yml / ddpg.yml): [400, 300],
            // lr 1e-3, gamma 0.98, buffer 200k, learning starts 10k, Gaussian noise 0.1,
            // batch 256 (SB3's default), tau 0.005 (SB3's default), 20,000 steps.
            ("zoo", algo) => {
                let (hidden, lr, gamma, tau) = (vec![400, 300], 1e-3, 0.98, 0.005);
                let train = TrainConfig {
                    total_steps: 20_000,
                    learning_starts: 10_000,
                    batch_size: 256,
                    buffer_size: 200_000,
                    noise: NoiseConfig::Gaussian { sigma: 0.1 },
                    ..TrainConfig::default()
                };
                let learner = if algo == "td3" {
                    AlgoConfig::Td3(Td3Config {
                        actor_hidden: hidden.clone(),
                        critic_hidden: hidden,
                        actor_lr: lr,
                        critic_lr: lr,
                        gamma,
                        tau,
                        ..Td3Config::default()
                    })
                } else {
                    AlgoConfig::Ddpg(DdpgConfig {
                        actor_hidden: hidden.clone(),
                        critic_hidden: hidden,
                        actor_lr: lr,
                        critic_lr: lr,
                        gamma,
                        tau,
                    })
                };
                (train, learner)
            }
            // The thesis's settings (sections 4.1.3, 4.2.4, 5.3.1): three hidden layers of
            // 32, batch 20, lr 1e-3, gamma 0.98, tau 0.003, learning starts 100. The thesis
            // gives no buffer size or noise for Pendulum: RL Zoo's are kept.
            (_, algo) => (
                TrainConfig {
                    total_steps: 20_000,
                    learning_starts: 100,
                    batch_size: 20,
                    buffer_size: 200_000,
                    noise: NoiseConfig::Gaussian { sigma: 0.1 },
                    ..TrainConfig::default()
                },
                match algo {
                    "td3" => AlgoConfig::Td3(Td3Config::default()),
                    "sac" => AlgoConfig::Sac(SacConfig::default()),
                    _ => AlgoConfig::Ddpg(DdpgConfig::default()),
                },
            ),
        };
        Setup { algo: algo.into(), learner, train, task: (), tilt: None }
    }

    fn validate(_config: &()) -> Result<()> {
        Ok(())
    }

    fn scenario(_config: &(), name: &str) -> Result<()> {
        Err(RlError::InvalidConfig {
            key: "scenario".into(),
            value: format!("{name:?}"),
            accepted: "none: pendulum has one scenario".into(),
        })
    }

    fn build(_config: &(), seed: u64) -> Result<Pendulum> {
        Ok(Pendulum::new(seed))
    }
}
