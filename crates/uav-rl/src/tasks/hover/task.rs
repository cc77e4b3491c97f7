//! Hover and waypoint flight as a task: TD3 or SAC against the PID position loop, on the
//! settings it trained on or on held-out scenarios (gusts, farther waypoints, a payload).

use uav_dynamics::wind::gauss_markov::GaussMarkovConfig;

use crate::algo::{AlgoConfig, SacConfig, Td3Config};
use crate::error::{Result, RlError};
use crate::noise::NoiseConfig;
use crate::task::{Baseline, Setup, Task};
use crate::trainer::TrainConfig;

use super::{Hover, HoverConfig, PidBaseline};

/// The hover/waypoint task.
#[derive(Debug, Clone, Copy, Default)]
pub struct HoverTask;

impl Task for HoverTask {
    const NAME: &'static str = "hover";
    const GYM_ID: &'static str = "uav/Hover-v0";
    const SUMMARY: &'static str =
        "a quadrotor reaches and holds three random waypoints: accelerations through the cascaded controller";
    const MAX_EPISODE_STEPS: Option<u32> = Some(600);
    const SECTION: Option<&'static str> = Some("hover");
    const ALGOS: &'static [&'static str] = &["td3", "sac"];
    const PRESETS: &'static [&'static str] = &["default"];
    /// `nominal`: the run's own settings. Held out from training: `gusty` (Gauss-Markov
    /// gusts of 1 m/s horizontally, 0.5 m/s vertically), `far` (waypoints over a disc of
    /// 8 m and 1-8 m high instead of 4 m and 1.5-5 m), `heavy` (20 % more mass than the
    /// controller is built for).
    const SCENARIOS: &'static [&'static str] = &["nominal", "gusty", "far", "heavy"];
    const EVAL_EPISODES: u32 = 20;
    const BASELINES: &'static [&'static str] = &["pid"];
    type Config = HoverConfig;
    type Env = Hover;

    /// Not from the thesis (it has no such task): two hidden layers of 64, lr 1e-3, gamma
    /// 0.98 (a 2.5 s horizon at 20 Hz, a few times the time to reach a waypoint), tau
    /// 0.005, batch 128, 100,000 decisions (83 simulated minutes), 2,000 random ones
    /// first, Gaussian exploration 0.2 (with 0.1 TD3 settled on hovering in place).
    fn preset(algo: &str, _preset: &str) -> Setup<HoverConfig> {
        let train = TrainConfig {
            total_steps: 100_000,
            max_episodes: 0,
            learning_starts: 2_000,
            batch_size: 128,
            buffer_size: 200_000,
            noise: NoiseConfig::Gaussian { sigma: 0.2 },
            eval_every: 10_000,
            eval_episodes: 10,
            checkpoint_every: 10_000,
            ..TrainConfig::default()
        };
        let hidden = vec![64, 64];
        let learner = if algo == "sac" {
            AlgoConfig::Sac(SacConfig {
                actor_hidden: hidden.clone(),
                critic_hidden: hidden,
                actor_lr: 1e-3,
                critic_lr: 1e-3,
                alpha_lr: 1e-3,
                gamma: 0.98,
                tau: 0.005,
                ..SacConfig::default()
            })
        } else {
            AlgoConfig::Td3(Td3Config {
                actor_hidden: hidden.clone(),
                critic_hidden: hidden,
                actor_lr: 1e-3,
                critic_lr: 1e-3,
                gamma: 0.98,
                tau: 0.005,
                ..Td3Config::default()
            })
        };
        Setup { algo: algo.into(), learner, train, task: HoverConfig::default(), tilt: None }
    }

    fn validate(config: &HoverConfig) -> Result<()> {
        config.validate()
    }

    fn scenario(config: &HoverConfig, name: &str) -> Result<HoverConfig> {
        let mut c = config.clone();
        match name {
            "nominal" => {}
            "gusty" => c.wind = Some(GaussMarkovConfig::default()),
            "far" => {
                c.waypoint_radius_m = 8.0;
                c.min_altitude_m = 1.0;
                c.max_altitude_m = 8.0;
            }
            "heavy" => c.mass_scale = 1.2,
            other => {
                return Err(RlError::InvalidConfig {
                    key: "scenario".into(),
                    value: format!("{other:?}"),
                    accepted: Self::SCENARIOS.join(", "),
                });
            }
        }
        c.validate()?;
        Ok(c)
    }

    fn build(config: &HoverConfig, seed: u64) -> Result<Hover> {
        Hover::new(config.clone(), seed)
    }

    fn baseline(name: &str, config: &HoverConfig) -> Result<Box<dyn Baseline<Hover>>> {
        match name {
            "pid" => Ok(Box::new(PidBaseline::new(config)?)),
            other => Err(RlError::InvalidConfig {
                key: "baseline".into(),
                value: format!("{other:?}"),
                accepted: Self::BASELINES.join(", "),
            }),
        }
    }
}
