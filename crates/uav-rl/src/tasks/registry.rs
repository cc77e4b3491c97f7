//! Every task, once. Front ends (the command line, the Python package, sweeps, benches,
//! the reproductions) find tasks here by name and build them without knowing their Rust
//! types; nothing outside this list matches on a task's name.
//!
//! The list is one line per task in the [`registry!`] call at the bottom. From it come:
//! [`TASKS`] (what each task declares), [`TaskSettings`] (any task's settings, as a run
//! config holds them), [`visit`] (calls generic code with the task's type) and [`make`]
//! (an environment behind a pointer). A task's `impl Task` that is not listed does not
//! compile: [`Task`] requires [`Registered`], which only the list implements.

use serde::Serialize;

use crate::env::Env;
use crate::error::{Result, RlError};
use crate::task::{Outcomes, Task};

/// An environment behind a pointer, sendable to another thread (a Python binding releases
/// the GIL while it steps, a sweep runs one per core).
pub type BoxedEnv = Box<dyn Env + Send>;

/// What a front end needs to know about a task before it builds one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskInfo {
    /// The name the command line uses (`uav train NAME`).
    pub name: &'static str,
    /// The Gymnasium id the Python package registers.
    pub gym_id: &'static str,
    /// Steps after which the environment truncates an episode itself, if it does.
    pub max_episode_steps: Option<u32>,
    /// One line saying what the task is.
    pub summary: &'static str,
    /// Its config section, if it has settings.
    pub section: Option<&'static str>,
    /// Its algorithms, the default first.
    pub algos: &'static [&'static str],
    /// Its presets, the default first.
    pub presets: &'static [&'static str],
    /// Its named evaluation scenarios.
    pub scenarios: &'static [&'static str],
    /// Its classical controllers.
    pub baselines: &'static [&'static str],
    /// Whether it trains by TILT when its config has a `[tilt]` section.
    pub tilt: bool,
    /// The scenario an evaluation flies by default (`None`: the run's own settings).
    pub default_scenario: Option<&'static str>,
    /// Default episodes of an evaluation.
    pub eval_episodes: u32,
    /// How its episodes fall into classes, if they do.
    pub outcomes: Option<Outcomes>,
}

impl TaskInfo {
    /// What `T` declares.
    pub const fn of<T: Task>() -> Self {
        Self {
            name: T::NAME,
            gym_id: T::GYM_ID,
            max_episode_steps: T::MAX_EPISODE_STEPS,
            summary: T::SUMMARY,
            section: T::SECTION,
            algos: T::ALGOS,
            presets: T::PRESETS,
            scenarios: T::SCENARIOS,
            baselines: T::BASELINES,
            tilt: T::TILT,
            default_scenario: T::DEFAULT_SCENARIO,
            eval_episodes: T::EVAL_EPISODES,
            outcomes: T::OUTCOMES,
        }
    }
}

/// A run of several tasks trained side by side into one directory, one sub-run each (the
/// fault-tolerant controller: its longitudinal and its lateral agent).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GroupInfo {
    /// The name the command line uses (`uav train ftc`).
    pub name: &'static str,
    /// One line saying what it is.
    pub summary: &'static str,
    /// Its members: sub-directory and task name.
    pub members: &'static [(&'static str, &'static str)],
}

/// The groups: what trains as several agents at once.
pub const GROUPS: &[GroupInfo] = &[GroupInfo {
    name: "ftc",
    summary: "the fault-tolerant controller of chapter 5: its longitudinal (ftc-lon) and lateral (ftc-lat) agents",
    members: &[("lon", "ftc-lon"), ("lat", "ftc-lat")],
}];

/// Generic code run with a task's type, found by name ([`visit`]).
pub trait TaskVisitor {
    /// What it gives back.
    type Output;
    /// Runs with task `T`.
    fn visit<T: Task>(self) -> Self::Output;
}

/// What the registry adds to each listed task: its place in [`TaskSettings`].
pub trait Registered: Sized {
    /// The task's settings as [`TaskSettings`].
    fn wrap(config: <Self as Task>::Config) -> TaskSettings
    where
        Self: Task;
    /// The task's settings, when `settings` are its.
    fn unwrap(settings: &TaskSettings) -> Option<&<Self as Task>::Config>
    where
        Self: Task;
}

/// The error for a name that is not a task.
pub fn unknown_task(name: &str) -> RlError {
    RlError::InvalidConfig {
        key: "task".into(),
        value: format!("{name:?}"),
        accepted: TASKS.iter().map(|t| format!("{} ({})", t.name, t.gym_id)).collect::<Vec<_>>().join(", "),
    }
}

/// The task called `name` (its command-line name or its Gymnasium id).
pub fn info(name: &str) -> Result<&'static TaskInfo> {
    TASKS.iter().find(|t| t.name == name || t.gym_id == name).ok_or_else(|| unknown_task(name))
}

/// The group called `name`, if it is one.
pub fn group(name: &str) -> Option<&'static GroupInfo> {
    GROUPS.iter().find(|g| g.name == name)
}

/// Builds the task called `name` with `config`, a JSON object of the task's config keys
/// (an empty object or `null` for the defaults); `seed` seeds its generator.
pub fn make(name: &str, config: &serde_json::Value, seed: u64) -> Result<BoxedEnv> {
    struct Make<'a>(&'a serde_json::Value, u64);
    impl TaskVisitor for Make<'_> {
        type Output = Result<BoxedEnv>;
        fn visit<T: Task>(self) -> Self::Output {
            let config = parse_json::<T>(self.0)?;
            T::validate(&config)?;
            Ok(Box::new(T::build(&config, self.1)?))
        }
    }
    visit(name, Make(config, seed))?
}

/// Parses a task's settings from JSON into its typed form, naming the offending key.
pub fn parse_json<T: Task>(config: &serde_json::Value) -> Result<T::Config> {
    let empty = match config {
        serde_json::Value::Null => true,
        serde_json::Value::Object(m) => m.is_empty(),
        _ => false,
    };
    if empty {
        return Ok(T::Config::default());
    }
    if T::SECTION.is_none() {
        return Err(RlError::InvalidConfig {
            key: format!("{} config", T::NAME),
            value: config.to_string(),
            accepted: "no keys (this task has no settings)".into(),
        });
    }
    serde_json::from_value(config.clone()).map_err(|e| RlError::InvalidConfig {
        key: format!("{} config", T::NAME),
        value: config.to_string(),
        accepted: e.to_string(),
    })
}

macro_rules! registry {
    ($($variant:ident => $task:ty),* $(,)?) => {
        /// The registered tasks, in the order of the list.
        pub const TASKS: &[TaskInfo] = &[$(TaskInfo::of::<$task>()),*];

        /// Any registered task's settings.
        #[derive(Debug, Clone, PartialEq)]
        pub enum TaskSettings {
            $(
                #[doc = concat!("The settings of `", stringify!($task), "`.")]
                $variant(<$task as Task>::Config),
            )*
        }

        impl TaskSettings {
            /// The name of the task these settings belong to.
            pub fn task(&self) -> &'static str {
                match self {
                    $(TaskSettings::$variant(_) => <$task as Task>::NAME,)*
                }
            }
        }

        impl Serialize for TaskSettings {
            fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
                match self {
                    $(TaskSettings::$variant(c) => c.serialize(s),)*
                }
            }
        }

        $(
            impl Registered for $task {
                fn wrap(config: <Self as Task>::Config) -> TaskSettings {
                    TaskSettings::$variant(config)
                }
                #[allow(unreachable_patterns)]
                fn unwrap(settings: &TaskSettings) -> Option<&<Self as Task>::Config> {
                    match settings {
                        TaskSettings::$variant(c) => Some(c),
                        _ => None,
                    }
                }
            }
        )*

        /// Runs `visitor` with the type of the task called `name` (its command-line name or
        /// its Gymnasium id).
        pub fn visit<V: TaskVisitor>(name: &str, visitor: V) -> Result<V::Output> {
            $(
                if name == <$task as Task>::NAME || name == <$task as Task>::GYM_ID {
                    return Ok(visitor.visit::<$task>());
                }
            )*
            Err(unknown_task(name))
        }
    };
}

registry! {
    Pendulum => crate::tasks::pendulum::task::PendulumTask,
    PathFollowing => crate::tasks::path_following::task::PathFollowingTask,
    Formation => crate::tasks::formation::task::FormationTask,
    Landing => crate::tasks::landing::task::LandingTask,
    FtcLon => crate::tasks::ftc::task::FtcLonTask,
    FtcLat => crate::tasks::ftc::task::FtcLatTask,
    Hover => crate::tasks::hover::task::HoverTask,
}
