//! The run configuration: a task's preset, overridden by a TOML file, the command line's
//! flags and `--set key=value`, resolved into typed settings whose errors name the source
//! (the preset, the file or `--set`), the key and what is accepted.
//!
//! A run's `config.toml` is this config exactly as resolved:
//!
//! ```toml
//! task = "path-following"   # a registered task
//! algo = "derb-ddpg"        # one of the task's algorithms
//! seed = 0
//! preset = "thesis"         # one of the task's presets
//! [train]                   # the training loop (uav_rl::trainer::TrainConfig)
//! [ddpg]                    # the algorithm's section (uav_rl::algo::AlgoConfig)
//! [path_following]          # the task's section, if it has settings
//! [tilt]                    # TILT's stages, for tasks trained by TILT
//! [log]                     # what the run logs (crate::sinks::LogConfig)
//! ```

use std::path::{Path, PathBuf};

use serde::ser::SerializeMap;
use serde::{Serialize, Serializer};
use uav_rl::Env;
use uav_rl::algo::AlgoConfig;
use uav_rl::task::{Setup, Task};
use uav_rl::tasks::registry::{self, TaskSettings, TaskVisitor};
use uav_rl::tilt::TiltConfig;
use uav_rl::trainer::TrainConfig;

use crate::error::{Result, RunError};
use crate::sinks::LogConfig;

mod table;

pub use table::{merge, parse_value, set_path};

/// Everything a run needs, as written to the run directory's `config.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// The task (`pendulum`).
    pub task: String,
    /// The algorithm (`td3`, `derb-ddpg`).
    pub algo: String,
    /// The seed of every random draw of the run.
    pub seed: u64,
    /// The preset the values started from (`zoo`, `thesis`).
    pub preset: String,
    /// The training loop.
    pub train: TrainConfig,
    /// The algorithm's settings (its section is named after it: `[td3]`).
    pub learner: AlgoConfig,
    /// The task's settings (its section is the task's: `[path_following]`).
    pub settings: TaskSettings,
    /// TILT's stages and settings (Algorithm 5), for tasks trained by TILT.
    pub tilt: Option<TiltConfig>,
    /// What the run logs besides `metrics.csv`: MCAP, Rerun, plots, how many trajectories.
    pub log: LogConfig,
}

impl Serialize for RunConfig {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("task", &self.task)?;
        m.serialize_entry("algo", &self.algo)?;
        m.serialize_entry("seed", &self.seed)?;
        m.serialize_entry("preset", &self.preset)?;
        m.serialize_entry("train", &self.train)?;
        m.serialize_entry(self.learner.section(), &Settings(&self.learner))?;
        if let Some(section) = registry::info(&self.task).ok().and_then(|t| t.section) {
            m.serialize_entry(section, &self.settings)?;
        }
        if let Some(t) = &self.tilt {
            m.serialize_entry("tilt", t)?;
        }
        m.serialize_entry("log", &self.log)?;
        m.end()
    }
}

/// An algorithm's settings without their tag, as the body of their section.
struct Settings<'a>(&'a AlgoConfig);

impl Serialize for Settings<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize_settings(s)
    }
}

impl RunConfig {
    /// The run config of task `T` from a setup.
    pub fn from_setup<T: Task>(setup: Setup<T::Config>, seed: u64, preset: &str, log: LogConfig) -> Self {
        Self {
            task: T::NAME.into(),
            algo: setup.algo,
            seed,
            preset: preset.into(),
            train: setup.train,
            learner: setup.learner,
            settings: T::wrap(setup.task),
            tilt: setup.tilt,
            log,
        }
    }

    /// The setup of task `T` this config holds (an internal error when it is another task's).
    pub fn setup<T: Task>(&self) -> Result<Setup<T::Config>> {
        let task = T::unwrap(&self.settings).cloned().ok_or_else(|| {
            RunError::failed(format!("internal: settings of {} read as {}", self.settings.task(), T::NAME))
        })?;
        Ok(Setup {
            algo: self.algo.clone(),
            learner: self.learner.clone(),
            train: self.train.clone(),
            task,
            tilt: self.tilt.clone(),
        })
    }

    /// The TOML text of the config (what `config.toml` holds).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a resolved config always serialises")
    }
}

/// The TOML text of a resolved config.
pub fn to_toml(config: &RunConfig) -> String {
    config.to_toml()
}

/// What the command line asks of the configuration.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--config FILE`.
    pub file: Option<PathBuf>,
    /// `--algo`.
    pub algo: Option<String>,
    /// `--preset`.
    pub preset: Option<String>,
    /// `--seed`.
    pub seed: Option<u64>,
    /// `--steps`.
    pub steps: Option<u64>,
    /// `--episodes`.
    pub episodes: Option<u64>,
    /// `--set key=value`, in order.
    pub sets: Vec<String>,
    /// `KEY=VALUE` settings that flags stand for (`--buffer`, `--tilt`), with the flag that
    /// errors name: applied after the other flags and before `--set`.
    pub flag_sets: Vec<(String, String)>,
}

fn one_of_for(what: &str, value: &str, task: &str, accepted: &[&str]) -> Result<()> {
    if accepted.contains(&value) {
        Ok(())
    } else {
        Err(RunError::usage(format!("unknown {what} '{value}' for task {task} (accepted: {})", accepted.join(", "))))
    }
}

fn task_info(task: &str) -> Result<&'static registry::TaskInfo> {
    registry::info(task).map_err(|_| {
        let names: Vec<&str> = registry::TASKS.iter().map(|t| t.name).collect();
        RunError::usage(format!("unknown task '{task}' (accepted: {})", names.join(", ")))
    })
}

/// The preset values for a task and algorithm.
pub fn preset(task: &str, algo: &str, preset: &str, seed: u64) -> Result<RunConfig> {
    let info = task_info(task)?;
    one_of_for("--algo", algo, task, info.algos)?;
    one_of_for("--preset", preset, task, info.presets)?;
    struct Preset<'a>(&'a str, &'a str, u64);
    impl TaskVisitor for Preset<'_> {
        type Output = RunConfig;
        fn visit<T: Task>(self) -> RunConfig {
            RunConfig::from_setup::<T>(T::preset(self.0, self.1), self.2, self.1, LogConfig::default())
        }
    }
    Ok(registry::visit(task, Preset(algo, preset, seed))?)
}

/// The `--set` entry that `--buffer KIND` stands for (checked here, so that an unknown kind
/// is reported as the flag's error).
pub fn buffer_set(kind: &str) -> Result<String> {
    uav_rl::replay::MemoryConfig::by_name(kind).map_err(|_| {
        RunError::usage(format!("invalid value '{kind}' for '--buffer' (accepted: uniform, per, derb, per-dcrb)"))
    })?;
    Ok(format!("train.memory={{ kind = \"{kind}\" }}"))
}

/// Resolves the configuration of a new run of `task`.
pub fn resolve(task: &str, o: &Overrides) -> Result<RunConfig> {
    let file_table = match &o.file {
        Some(path) => Some(read_table(path)?),
        None => None,
    };
    let from_file = |key: &str| file_table.as_ref().and_then(|t| t.get(key)).and_then(|v| v.as_str().map(String::from));
    let info = task_info(task)?;
    let algo = o.algo.clone().or_else(|| from_file("algo")).unwrap_or_else(|| info.algos[0].into());
    let preset_name = o.preset.clone().or_else(|| from_file("preset")).unwrap_or_else(|| info.presets[0].into());
    if let Some(file_task) = from_file("task")
        && file_task != task
    {
        return Err(RunError::usage(format!(
            "{}: key 'task' is '{file_task}' but the command line asks for '{task}'",
            o.file.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
        )));
    }
    let base = preset(task, &algo, &preset_name, 0)?;
    let mut table = toml::Table::try_from(&base).map_err(|e| RunError::failed(format!("internal: {e}")))?;
    if let Some(ft) = &file_table {
        merge(&mut table, ft);
    }
    table.insert("algo".into(), toml::Value::String(algo));
    table.insert("preset".into(), toml::Value::String(preset_name));
    table.insert("task".into(), toml::Value::String(task.into()));
    if let Some(seed) = o.seed {
        table.insert("seed".into(), toml_u64(seed));
    }
    if let Some(steps) = o.steps {
        set_path(&mut table, "train.total_steps", toml_u64(steps));
    }
    if let Some(episodes) = o.episodes {
        set_path(&mut table, "train.max_episodes", toml_u64(episodes));
    }
    let mut flag_keys: Vec<(String, String)> = Vec::new();
    for (flag, s) in &o.flag_sets {
        let (key, value) =
            s.split_once('=').ok_or_else(|| RunError::failed(format!("internal: {flag} stands for '{s}'")))?;
        set_path(&mut table, key.trim(), parse_value(value.trim()));
        flag_keys.push((key.trim().to_string(), flag.clone()));
    }
    let mut set_keys = Vec::new();
    for s in &o.sets {
        let (key, value) = s
            .split_once('=')
            .ok_or_else(|| RunError::usage(format!("--set '{s}': expected KEY=VALUE, e.g. train.batch_size=64")))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(RunError::usage(format!("--set '{s}': empty key")));
        }
        if ["task", "algo", "preset"].contains(&key) {
            // These pick the preset the other values start from, so a later --set cannot change them.
            return Err(RunError::usage(format!(
                "--set '{s}': '{key}' chooses the preset's values; give it as --{key} (or the task argument)"
            )));
        }
        set_path(&mut table, key, parse_value(value.trim()));
        set_keys.push(key.to_string());
    }
    let source = |path: &str| -> String {
        let matches = |k: &str| path.starts_with(k) || k.starts_with(path);
        if set_keys.iter().any(|k| matches(k)) {
            "--set".into()
        } else if let Some((_, flag)) = flag_keys.iter().find(|(k, _)| matches(k)) {
            flag.clone()
        } else if let Some(f) = &o.file {
            f.display().to_string()
        } else {
            "the preset".into()
        }
    };
    typed(table, &source)
}

/// A TOML integer for a `u64`, which TOML holds as `i64`: values past `i64::MAX` cannot be
/// written and are refused by the typed check with the key named.
fn toml_u64(v: u64) -> toml::Value {
    i64::try_from(v).map(toml::Value::Integer).unwrap_or_else(|_| toml::Value::String(v.to_string()))
}

/// Reads a resolved `config.toml` back (for `--resume` and `uav eval`).
pub fn load_resolved(path: &Path) -> Result<RunConfig> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RunError::usage(format!("cannot read config file '{}': {e}", path.display())))?;
    from_resolved_text(&text, &path.display().to_string())
}

/// A resolved config from its text; `name` (the file) is what errors name.
pub fn from_resolved_text(text: &str, name: &str) -> Result<RunConfig> {
    let table = text.parse::<toml::Table>().map_err(|e| RunError::usage(format!("{name}: malformed TOML: {e}")))?;
    typed(table, &|_| name.to_string())
}

fn read_table(path: &Path) -> Result<toml::Table> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RunError::usage(format!("cannot read config file '{}': {e}", path.display())))?;
    text.parse::<toml::Table>().map_err(|e| RunError::usage(format!("{}: malformed TOML: {e}", path.display())))
}

/// The typed config of a table, checked: sections that belong, values in range,
/// combinations the task accepts.
fn typed(mut table: toml::Table, source: &dyn Fn(&str) -> String) -> Result<RunConfig> {
    let text = |table: &toml::Table, key: &str| -> Result<String> {
        match table.get(key) {
            Some(toml::Value::String(s)) => Ok(s.clone()),
            Some(other) => {
                Err(RunError::usage(format!("{}: key '{key}': expected a string, found {other}", source(key))))
            }
            None => Err(RunError::usage(format!("{}: missing key '{key}'", source(key)))),
        }
    };
    let task = text(&table, "task")?;
    let info = task_info(&task)?;
    let algo = text(&table, "algo")?;
    one_of_for("algo", &algo, &task, info.algos)?;
    let preset = text(&table, "preset")?;
    one_of_for("preset", &preset, &task, info.presets)?;
    let seed: u64 = section(&mut table, "seed", source)?
        .ok_or_else(|| RunError::usage(format!("{}: missing key 'seed'", source("seed"))))?;
    let section_name = uav_rl::algo::algorithm(&algo)
        .map(|a| a.section)
        .ok_or_else(|| RunError::usage(format!("{}: unknown algo '{algo}'", source("algo"))))?;
    for key in table.keys() {
        let known = ["task", "algo", "seed", "preset", "train", "log", "tilt", section_name].contains(&key.as_str())
            || Some(key.as_str()) == info.section;
        if known {
            continue;
        }
        if uav_rl::algo::ALGORITHMS.iter().any(|a| a.section == key) {
            return Err(RunError::usage(format!(
                "{}: section [{key}] does not apply to algo '{algo}' (accepted: [{section_name}])",
                source(key)
            )));
        }
        let owners: Vec<&str> =
            registry::TASKS.iter().filter(|t| t.section == Some(key.as_str())).map(|t| t.name).collect();
        if !owners.is_empty() {
            return Err(RunError::usage(format!(
                "{}: section [{key}] does not apply to task '{task}' (it is the section of {})",
                source(key),
                owners.join(", ")
            )));
        }
        return Err(RunError::usage(format!(
            "{}: unknown key '{key}' (accepted: task, algo, seed, preset, train, [{section_name}]{}, tilt, log)",
            source(key),
            info.section.map(|s| format!(", [{s}]")).unwrap_or_default()
        )));
    }
    let train: TrainConfig = section(&mut table, "train", source)?
        .ok_or_else(|| RunError::usage(format!("{}: missing section [train]", source("train"))))?;
    train.validate().map_err(|e| RunError::usage(format!("{}: {e}", source("train"))))?;
    let learner_value = table
        .remove(section_name)
        .ok_or_else(|| RunError::usage(format!("{}: missing section [{section_name}]", source(section_name))))?;
    let mut track = serde_path_to_error::Track::new();
    let learner = AlgoConfig::deserialize_section(
        section_name,
        serde_path_to_error::Deserializer::new(learner_value, &mut track),
    )
    .map_err(|e| {
        let key = format!("{section_name}.{}", track.path());
        RunError::usage(format!("{}: key '{key}': {e}", source(&key)))
    })?;
    learner.validate().map_err(|e| RunError::usage(format!("{}: {e}", source(section_name))))?;
    let tilt: Option<TiltConfig> = section(&mut table, "tilt", source)?;
    let log: LogConfig = section(&mut table, "log", source)?.unwrap_or_default();
    let head = Head { algo, seed, preset, train, learner, tilt, log };
    registry::visit(&task, Typed { head, table, source })?
}

/// The parts of a config every task has, read before the task's own section.
struct Head {
    algo: String,
    seed: u64,
    preset: String,
    train: TrainConfig,
    learner: AlgoConfig,
    tilt: Option<TiltConfig>,
    log: LogConfig,
}

struct Typed<'a> {
    head: Head,
    table: toml::Table,
    source: &'a dyn Fn(&str) -> String,
}

impl TaskVisitor for Typed<'_> {
    type Output = Result<RunConfig>;

    fn visit<T: Task>(mut self) -> Result<RunConfig> {
        let source = self.source;
        let settings: T::Config = match T::SECTION {
            Some(name) => section(&mut self.table, name, source)?
                .ok_or_else(|| RunError::usage(format!("{}: missing section [{name}]", source(name))))?,
            None => T::Config::default(),
        };
        let sec = T::SECTION.unwrap_or(T::NAME);
        T::validate(&settings).map_err(|e| RunError::usage(format!("{}: [{sec}] {e}", source(sec))))?;
        let h = self.head;
        let setup = Setup { algo: h.algo, learner: h.learner, train: h.train, task: settings, tilt: h.tilt };
        T::check(&setup).map_err(|e| RunError::usage(format!("{}: {e}", source("train.memory"))))?;
        check_learner_and_buffer::<T>(&setup, source)?;
        if let Some(t) = &setup.tilt {
            if !T::TILT {
                let tilt: Vec<&str> = registry::TASKS.iter().filter(|t| t.tilt).map(|t| t.name).collect();
                return Err(RunError::usage(format!(
                    "{}: section [tilt] does not apply to task '{}' (tasks trained by TILT: {})",
                    source("tilt.stages"),
                    T::NAME,
                    tilt.join(", ")
                )));
            }
            t.validate().map_err(|e| RunError::usage(format!("{}: {e}", source("tilt"))))?;
        }
        Ok(RunConfig::from_setup::<T>(setup, h.seed, &h.preset, h.log))
    }
}

/// What the learner and the buffer need of each other and of the task: prioritized
/// buffers and DERB rank by TD errors, DERB mixes by one of the task's episode metrics.
fn check_learner_and_buffer<T: Task>(s: &Setup<T::Config>, source: &dyn Fn(&str) -> String) -> Result<()> {
    let memory = &s.train.memory;
    let kind = memory.name();
    if memory.wants_td() && !s.learner.reports_td() {
        return Err(RunError::usage(format!(
            "{}: buffer '{kind}' cannot be used with algo '{}' on {} (accepted: uniform: a {} update reports no TD errors)",
            source("train.memory"),
            s.algo,
            T::NAME,
            s.learner.section()
        )));
    }
    if let Some(metric) = memory.error_metric() {
        let env =
            T::build(&s.task, 0).map_err(|e| RunError::usage(format!("[{}] {e}", T::SECTION.unwrap_or(T::NAME))))?;
        let names = env.episode_metric_names();
        if !names.contains(&metric) {
            return Err(RunError::usage(format!(
                "{}: buffer '{kind}' cannot be used on {}: it mixes by the episode metric '{metric}', which {} does not report (its metrics: {})",
                source("train.memory"),
                T::NAME,
                T::NAME,
                if names.is_empty() { "none".to_string() } else { names.join(", ") }
            )));
        }
    }
    Ok(())
}

/// Removes `key` from `table` and reads it as a `D`, naming the full key path of a bad
/// value.
fn section<D: serde::de::DeserializeOwned>(
    table: &mut toml::Table,
    key: &str,
    source: &dyn Fn(&str) -> String,
) -> Result<Option<D>> {
    let Some(value) = table.remove(key) else { return Ok(None) };
    serde_path_to_error::deserialize(value).map(Some).map_err(|e| {
        let inner = e.path().to_string();
        let path = if inner.is_empty() || inner == "." { key.to_string() } else { format!("{key}.{inner}") };
        RunError::usage(format!("{}: key '{path}': {}", source(&path), e.inner()))
    })
}
