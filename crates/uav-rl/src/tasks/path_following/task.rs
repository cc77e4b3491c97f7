//! Path following (section 4.1) as a task: DERB-DDPG (the default), DDPG and DQN with the
//! thesis's settings, evaluated on the training missions, the curve and the figure eight.

use crate::algo::{AlgoConfig, DdpgConfig, DqnConfig};
use crate::error::{Result, RlError};
use crate::noise::NoiseConfig;
use crate::replay::{DerbConfig, MemoryConfig};
use crate::task::{Baseline, Setup, Task};
use crate::trainer::TrainConfig;

use super::baseline::VectorField;
use super::{PathFollowing, PathFollowingConfig, Scenario};

/// The path-following task.
#[derive(Debug, Clone, Copy, Default)]
pub struct PathFollowingTask;

fn invalid(key: &str, value: impl ToString, accepted: &str) -> RlError {
    RlError::InvalidConfig { key: key.into(), value: value.to_string(), accepted: accepted.into() }
}

impl Task for PathFollowingTask {
    const NAME: &'static str = "path-following";
    const GYM_ID: &'static str = "uav/PathFollowing-v0";
    const SUMMARY: &'static str =
        "fixed-wing path following with a PID yaw loop (section 4.1): circle, rectangle, sine missions";
    const SECTION: Option<&'static str> = Some("path_following");
    const ALGOS: &'static [&'static str] = &["derb-ddpg", "ddpg", "dqn"];
    const SCENARIOS: &'static [&'static str] = &Scenario::NAMES;
    const BASELINES: &'static [&'static str] = &["vector-field"];
    type Config = PathFollowingConfig;
    type Env = PathFollowing;

    /// Section 4.1.3's settings: lr 1e-3, gamma 0.98, tau 0.003, three hidden layers of 32,
    /// batch 20, 2,000 episodes, OU exploration (4.15). The thesis gives no OU parameters,
    /// buffer size or warm-up: OU sigma 0.15, theta 0.15, dt 0.1 (a stationary spread of
    /// 0.27 of the ±30° command, correlated over about 7 s), 100,000 transitions (DERB's
    /// RB1), 1,000 random steps; DERB's `eps_con` is the 50 m cross-track bound, so that its
    /// second buffer's share is the error as a fraction of the bound and stays the minority
    /// the text describes; DQN decays its epsilon over the first 200,000 steps (about 150
    /// episodes) and picks from 7 yaw commands (every 10°). Beside the thesis's count on
    /// training episodes, the policy is flown deterministically on the same 10 unseen
    /// episodes every 50 episodes (evaluation only: it changes nothing that is learned).
    fn preset(algo: &str, _preset: &str) -> Setup<PathFollowingConfig> {
        let mut train = TrainConfig {
            total_steps: 100_000_000,
            max_episodes: 2_000,
            learning_starts: 1_000,
            batch_size: 20,
            buffer_size: 100_000,
            memory: MemoryConfig::Uniform,
            noise: NoiseConfig::OrnsteinUhlenbeck { sigma: 0.15, theta: 0.15, dt: 0.1 },
            eval_every: 0,
            eval_episodes: 10,
            eval_every_episodes: 50,
            eval_fixed_seeds: true,
            checkpoint_every: 250_000,
            ..TrainConfig::default()
        };
        let mut env = PathFollowingConfig::default();
        let learner = match algo {
            "dqn" => {
                env.dqn_actions = 7;
                AlgoConfig::Dqn(DqnConfig { epsilon_decay_steps: 200_000, ..DqnConfig::default() })
            }
            algo => {
                if algo == "derb-ddpg" {
                    train.memory = MemoryConfig::Derb {
                        derb: DerbConfig { eps_con_m: env.max_cross_track_m, ..DerbConfig::default() },
                        error_metric: "mean_cross_track_error_m".into(),
                    };
                }
                AlgoConfig::Ddpg(DdpgConfig::default())
            }
        };
        Setup { algo: algo.into(), learner, train, task: env, tilt: None }
    }

    fn validate(config: &PathFollowingConfig) -> Result<()> {
        config.validate()
    }

    /// DERB-DDPG is DDPG with the DERB buffer and nothing else; DQN needs a discrete set of
    /// yaw commands and the actor-critics none.
    fn check(s: &Setup<PathFollowingConfig>) -> Result<()> {
        let kind = s.train.memory.name();
        let combo = |accepted: &str| {
            Err(invalid("train.memory", format!("buffer '{kind}' with algo '{}' on path-following", s.algo), accepted))
        };
        match s.algo.as_str() {
            "derb-ddpg" if kind != "derb" => combo("derb, which is what derb-ddpg means"),
            "ddpg" if kind == "derb" => combo("uniform or per; derb is --algo derb-ddpg"),
            "dqn" if s.task.dqn_actions < 2 => {
                Err(invalid("path_following.dqn_actions", s.task.dqn_actions, "an integer >= 2 for dqn"))
            }
            "ddpg" | "derb-ddpg" if s.task.dqn_actions != 0 => {
                Err(invalid("path_following.dqn_actions", s.task.dqn_actions, &format!("0 for {}", s.algo)))
            }
            _ => Ok(()),
        }
    }

    fn scenario(config: &PathFollowingConfig, name: &str) -> Result<PathFollowingConfig> {
        Ok(PathFollowingConfig { scenario: Scenario::by_name(name)?, ..config.clone() })
    }

    fn baseline(name: &str, _config: &PathFollowingConfig) -> Result<Box<dyn Baseline<PathFollowing>>> {
        match name {
            "vector-field" => Ok(Box::new(VectorField::default())),
            other => Err(invalid("baseline", format!("{other:?}"), &Self::BASELINES.join(", "))),
        }
    }

    fn build(config: &PathFollowingConfig, seed: u64) -> Result<PathFollowing> {
        PathFollowing::new(config.clone(), seed)
    }
}
