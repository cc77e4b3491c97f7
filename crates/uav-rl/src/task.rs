//! What a task is to the rest of the project: an environment with its settings (a config
//! section), its presets per algorithm, its named scenarios, its evaluation figures and,
//! where it has them, classical controllers to compare against and an expert to imitate.
//!
//! Each task implements [`Task`] once, in its folder under `tasks/`, and is listed on one
//! line of the registry (`tasks/registry.rs`). Everything that needs to know about tasks
//! (the command line, the Python package, sweeps, benches, reproductions) reads them from
//! the registry, so adding a task touches nothing outside its folder and that line.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::algo::AlgoConfig;
use crate::env::{Env, StepOutcome};
use crate::error::Result;
use crate::tasks::registry::Registered;
use crate::tilt::TiltConfig;
use crate::trainer::TrainConfig;

/// The settings of a task: its config section (`[path_following]` in a run's
/// `config.toml`), plain serde data whose `Default` is the thesis's.
pub trait TaskConfig:
    Clone + std::fmt::Debug + Default + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static
{
}

impl<T> TaskConfig for T where
    T: Clone + std::fmt::Debug + Default + PartialEq + Serialize + DeserializeOwned + Send + Sync + 'static
{
}

/// Everything a training of a task starts from: what a preset gives and a run's
/// `config.toml` records (besides the seed and the logging).
#[derive(Debug, Clone, PartialEq)]
pub struct Setup<C> {
    /// The algorithm's name (`td3`, `derb-ddpg`).
    pub algo: String,
    /// The learner's settings.
    pub learner: AlgoConfig,
    /// The training loop.
    pub train: TrainConfig,
    /// The task's settings.
    pub task: C,
    /// TILT's stages and settings (Algorithm 5), for tasks that train that way.
    pub tilt: Option<TiltConfig>,
}

/// How the episodes of a task fall into named classes (Fig. 4.27's centre, platform and
/// failure landings): the episode metric holding the class index and the class names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outcomes {
    /// The metric (a name of [`Env::episode_metric_names`]) whose value is the class index.
    pub metric: &'static str,
    /// The class names, by index.
    pub classes: &'static [&'static str],
}

/// A classical controller flying a task's environment (the PID baseline of the
/// fault-tolerant controllers, a guidance law), compared with the learned policy on the
/// same scenarios and seeds. It may read the environment's full state and command the
/// vehicle in the task's physical units, which is why it steps the environment itself.
pub trait Baseline<E>: Send {
    /// A new episode has been reset.
    fn reset(&mut self, env: &E);
    /// Chooses a command for the current state and takes one step with it.
    fn step(&mut self, env: &mut E, obs: &mut [f32]) -> StepOutcome;
}

/// A controller acting on observations alone, in the agent's normalised action units: the
/// expert whose demonstrations TILT clones.
pub trait Expert: Send {
    /// A new episode begins.
    fn reset(&mut self);
    /// The expert's action for `obs`.
    fn act(&mut self, obs: &[f32], action: &mut [f32]);
}

/// An [`Expert`] flying an environment through its ordinary action interface.
#[derive(Debug)]
pub struct ExpertBaseline<X>(pub X);

impl<X: Expert, E: Env> Baseline<E> for ExpertBaseline<X> {
    fn reset(&mut self, _env: &E) {
        self.0.reset();
    }

    fn step(&mut self, env: &mut E, obs: &mut [f32]) -> StepOutcome {
        let mut action = vec![0.0f32; env.action_space().dim()];
        self.0.act(obs, &mut action);
        env.step(&action, obs)
    }
}

/// A task. See the module documentation.
pub trait Task: Registered + 'static {
    /// Its name on the command line (`uav train NAME`).
    const NAME: &'static str;
    /// The Gymnasium id the Python package registers.
    const GYM_ID: &'static str;
    /// One line saying what it is.
    const SUMMARY: &'static str;
    /// Steps after which the environment truncates an episode itself, if it does.
    const MAX_EPISODE_STEPS: Option<u32> = None;
    /// Its config section in a run's `config.toml`; `None` for a task without settings.
    const SECTION: Option<&'static str>;
    /// The algorithms it trains with; the first is the default.
    const ALGOS: &'static [&'static str];
    /// Its presets; the first is the default.
    const PRESETS: &'static [&'static str] = &["thesis"];
    /// Its named evaluation scenarios (`uav eval RUN --scenario NAME`); the first is the
    /// default of an evaluation.
    const SCENARIOS: &'static [&'static str] = &[];
    /// The scenario an evaluation flies when the caller names none; `None`: the run's own
    /// settings (what it trained on).
    const DEFAULT_SCENARIO: Option<&'static str> = None;
    /// Episodes of an evaluation when the caller does not say.
    const EVAL_EPISODES: u32 = 10;
    /// How its episodes fall into classes, if they do.
    const OUTCOMES: Option<Outcomes> = None;
    /// Whether it trains by TILT (Algorithm 5) when its config has a `[tilt]` section; such
    /// a task provides [`Task::expert`] and [`Task::transfer`].
    const TILT: bool = false;
    /// Its classical controllers, by name, for [`Task::baseline`].
    const BASELINES: &'static [&'static str] = &[];

    /// Its settings.
    type Config: TaskConfig;
    /// Its environment: cloneable (evaluations run on a copy), serialisable (it is part of
    /// a checkpoint) and sendable (runs train on worker threads).
    type Env: Env + Clone + Serialize + DeserializeOwned + Send + 'static;

    /// The preset `preset` for algorithm `algo` (both already checked against
    /// [`Task::ALGOS`] and [`Task::PRESETS`]).
    fn preset(algo: &str, preset: &str) -> Setup<Self::Config>;

    /// Checks the task's settings, naming the key (`path_following.max_cross_track_m`).
    fn validate(config: &Self::Config) -> Result<()>;

    /// Checks a whole setup: the combinations of algorithm, replay buffer and settings the
    /// task accepts (DERB needs a cross-track error). Default: any.
    fn check(setup: &Setup<Self::Config>) -> Result<()> {
        let _ = setup;
        Ok(())
    }

    /// The settings with evaluation scenario `name` (one of [`Task::SCENARIOS`]) applied.
    fn scenario(config: &Self::Config, name: &str) -> Result<Self::Config>;

    /// Builds the environment; `seed` seeds its generator.
    fn build(config: &Self::Config, seed: u64) -> Result<Self::Env>;

    /// The classical controller `name` (one of [`Task::BASELINES`]) for these settings.
    fn baseline(name: &str, config: &Self::Config) -> Result<Box<dyn Baseline<Self::Env>>> {
        let _ = config;
        Err(crate::RlError::InvalidConfig {
            key: "baseline".into(),
            value: format!("{name:?}"),
            accepted: if Self::BASELINES.is_empty() {
                "none (the task has none)".into()
            } else {
                Self::BASELINES.join(", ")
            },
        })
    }

    /// A tag for the learned controller these settings make when they make a variant of
    /// it (the FTC ablation without robust terms: `no-robust`), so that an evaluation
    /// names it `sac-no-robust`. Default none.
    fn variant(config: &Self::Config) -> Option<&'static str> {
        let _ = config;
        None
    }

    /// The expert TILT imitates, for tasks trained by TILT (Algorithm 5). Default none.
    fn expert(config: &Self::Config) -> Option<Box<dyn Expert>> {
        let _ = config;
        None
    }

    /// The settings of the system a TILT policy is transferred to (the "real" vehicle),
    /// for tasks trained by TILT. Default none.
    fn transfer(config: &Self::Config) -> Option<Self::Config> {
        let _ = config;
        None
    }
}
