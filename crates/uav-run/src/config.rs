//! The run configuration: named presets, overridden by a TOML file and `--set key=value`,
//! resolved into typed configs whose errors name the source, the key and what is accepted.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use uav_rl::RlError;
use uav_rl::algo::{AlgoConfig, DdpgConfig, DqnConfig, SacConfig, Td3Config};
use uav_rl::noise::NoiseConfig;
use uav_rl::replay::{DerbConfig, MemoryConfig};
use uav_rl::tasks::{FormationTaskConfig, PathFollowingConfig};
use uav_rl::trainer::TrainConfig;

use crate::error::RunError;

/// Tasks `uav train` knows.
pub const TASKS: &[&str] = &["pendulum", "path-following", "formation", "landing", "ftc-lon", "ftc-lat"];
/// Hyperparameter presets.
pub const PRESETS: &[&str] = &["zoo", "thesis"];

/// The algorithms `task` accepts; the first is its default.
pub fn algos(task: &str) -> &'static [&'static str] {
    match task {
        "path-following" => &["derb-ddpg", "ddpg", "dqn"],
        "formation" => &["td3", "ddpg"],
        "ftc-lon" | "ftc-lat" => &["sac"],
        "landing" => &["td3"],
        _ => &["td3", "ddpg", "sac"],
    }
}

/// The presets `task` accepts; the first is its default. The thesis's own tasks have only
/// the thesis's settings.
pub fn presets(task: &str) -> &'static [&'static str] {
    match task {
        "pendulum" => PRESETS,
        _ => &["thesis"],
    }
}

/// The config section an algorithm's settings live in (`derb-ddpg` is DDPG with another
/// buffer).
fn section_of(algo: &str) -> &str {
    uav_rl::algo::algorithm(algo).map_or(algo, |a| a.section)
}

/// Everything a run needs, as written to the run directory's `config.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// The task (`pendulum`).
    pub task: String,
    /// The algorithm (`ddpg`, `sac`, `td3`).
    pub algo: String,
    /// The seed of every random draw of the run.
    pub seed: u64,
    /// The preset the values started from (`zoo`, `thesis`).
    pub preset: String,
    /// The training loop.
    pub train: TrainConfig,
    /// TD3's settings, when `algo = "td3"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub td3: Option<Td3Config>,
    /// DDPG's settings, when `algo = "ddpg"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ddpg: Option<DdpgConfig>,
    /// SAC's settings, when `algo = "sac"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sac: Option<SacConfig>,
    /// DQN's settings, when `algo = "dqn"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dqn: Option<DqnConfig>,
    /// The path-following task's settings, when `task = "path-following"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub path_following: Option<PathFollowingConfig>,
    /// The formation task's settings, when `task = "formation"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formation: Option<FormationTaskConfig>,
    /// The fault-tolerant control tasks' settings, when `task = "ftc-lon"` or `"ftc-lat"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ftc: Option<uav_rl::tasks::FtcConfig>,
    /// The landing task's settings, when `task = "landing"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landing: Option<uav_rl::tasks::LandingConfig>,
    /// TILT's stages and settings (Algorithm 5), for a `uav train landing` run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tilt: Option<crate::landing::TiltConfig>,
    /// What the run logs besides `metrics.csv`: MCAP, Rerun, plots, how many
    /// trajectories.
    #[serde(default)]
    pub log: crate::sinks::LogConfig,
}

impl RunConfig {
    /// The algorithm sections that are present, by name.
    fn sections(&self) -> Vec<&'static str> {
        [
            ("td3", self.td3.is_some()),
            ("ddpg", self.ddpg.is_some()),
            ("sac", self.sac.is_some()),
            ("dqn", self.dqn.is_some()),
        ]
        .iter()
        .filter(|(_, present)| *present)
        .map(|(name, _)| *name)
        .collect()
    }

    /// The algorithm sections that are present, as tagged configs.
    fn algo_sections(&self) -> Vec<AlgoConfig> {
        [
            self.td3.clone().map(AlgoConfig::Td3),
            self.ddpg.clone().map(AlgoConfig::Ddpg),
            self.dqn.clone().map(AlgoConfig::Dqn),
            self.sac.clone().map(AlgoConfig::Sac),
        ]
        .into_iter()
        .flatten()
        .collect()
    }

    /// The settings of the algorithm `algo` names, when its section is present.
    pub fn algo_config(&self) -> Option<AlgoConfig> {
        let want = section_of(&self.algo);
        self.algo_sections().into_iter().find(|a| a.section() == want)
    }
}

/// The preset values for a task and algorithm.
pub fn preset(task: &str, algo: &str, preset: &str, seed: u64) -> Result<RunConfig, RunError> {
    one_of("task", task, TASKS)?;
    one_of_for("--algo", algo, task, algos(task))?;
    one_of_for("--preset", preset, task, presets(task))?;
    let mut c = RunConfig {
        task: task.into(),
        algo: algo.into(),
        seed,
        preset: preset.into(),
        train: TrainConfig::default(),
        td3: None,
        ddpg: None,
        sac: None,
        dqn: None,
        path_following: None,
        formation: None,
        ftc: None,
        landing: None,
        tilt: None,
        log: crate::sinks::LogConfig::default(),
    };
    if task == "path-following" {
        path_following_preset(&mut c);
        return Ok(c);
    }
    if task.starts_with("ftc-") {
        crate::ftc::preset(&mut c);
        return Ok(c);
    }
    if task == "formation" {
        formation_preset(&mut c);
        return Ok(c);
    }
    if task == "landing" {
        crate::landing::preset(&mut c);
        return Ok(c);
    }
    match preset {
        // RL Zoo's SAC for Pendulum-v1 (sac.yml): lr 1e-3, 20,000 steps; the rest SB3's
        // defaults: [256, 256], batch 256, gamma 0.99, tau 0.005, learning starts 100,
        // automatic temperature with target entropy -|A|.
        "zoo" if algo == "sac" => {
            c.train = TrainConfig {
                total_steps: 20_000,
                learning_starts: 100,
                batch_size: 256,
                buffer_size: 1_000_000,
                ..TrainConfig::default()
            };
            c.sac = Some(SacConfig {
                actor_hidden: vec![256, 256],
                critic_hidden: vec![256, 256],
                actor_lr: 1e-3,
                critic_lr: 1e-3,
                alpha_lr: 1e-3,
                gamma: 0.99,
                tau: 0.005,
                ..SacConfig::default()
            });
        }
        // RL Zoo's hyperparameters for Pendulum-v1 (td3.yml / ddpg.yml): [400, 300],
        // lr 1e-3, gamma 0.98, buffer 200k, learning starts 10k, Gaussian noise 0.1,
        // batch 256 (SB3's default), tau 0.005 (SB3's default), 20,000 steps.
        "zoo" => {
            let (hidden, lr, gamma, tau) = (vec![400, 300], 1e-3, 0.98, 0.005);
            c.train = TrainConfig {
                total_steps: 20_000,
                learning_starts: 10_000,
                batch_size: 256,
                buffer_size: 200_000,
                noise: NoiseConfig::Gaussian { sigma: 0.1 },
                ..TrainConfig::default()
            };
            match algo {
                "td3" => {
                    c.td3 = Some(Td3Config {
                        actor_hidden: hidden.clone(),
                        critic_hidden: hidden,
                        actor_lr: lr,
                        critic_lr: lr,
                        gamma,
                        tau,
                        ..Td3Config::default()
                    })
                }
                _ => {
                    c.ddpg = Some(DdpgConfig {
                        actor_hidden: hidden.clone(),
                        critic_hidden: hidden,
                        actor_lr: lr,
                        critic_lr: lr,
                        gamma,
                        tau,
                    })
                }
            }
        }
        // The thesis's settings (sections 4.1.3, 4.2.4, 5.3.1): three hidden layers of
        // 32, batch 20, lr 1e-3, gamma 0.98, tau 0.003, learning starts 100. The thesis
        // gives no buffer size or noise for Pendulum: RL Zoo's are kept.
        _ => {
            c.train = TrainConfig {
                total_steps: 20_000,
                learning_starts: 100,
                batch_size: 20,
                buffer_size: 200_000,
                noise: NoiseConfig::Gaussian { sigma: 0.1 },
                ..TrainConfig::default()
            };
            match algo {
                "td3" => c.td3 = Some(Td3Config::default()),
                "sac" => c.sac = Some(SacConfig::default()),
                _ => c.ddpg = Some(DdpgConfig::default()),
            }
        }
    }
    Ok(c)
}

/// Section 4.1.3's settings: lr 1e-3, gamma 0.98, tau 0.003, three hidden layers of 32,
/// batch 20, 2,000 episodes, OU exploration (4.15). The thesis gives no OU parameters, buffer
/// size or warm-up: OU sigma 0.15, theta 0.15, dt 0.1 (a stationary spread of 0.27 of the
/// ±30° command, correlated over about 7 s), 100,000 transitions (DERB's RB1), 1,000 random
/// steps; DERB's `eps_con` is the 50 m cross-track bound, so that its second buffer's share
/// is the error as a fraction of the bound and stays the minority the text describes; DQN
/// decays its epsilon over the first 200,000 steps (about 150 episodes) and picks from 7 yaw
/// commands (every 10°).
fn path_following_preset(c: &mut RunConfig) {
    c.train = TrainConfig {
        total_steps: 100_000_000,
        max_episodes: 2_000,
        learning_starts: 1_000,
        batch_size: 20,
        buffer_size: 100_000,
        memory: MemoryConfig::Uniform,
        noise: NoiseConfig::OrnsteinUhlenbeck { sigma: 0.15, theta: 0.15, dt: 0.1 },
        eval_every: 250_000,
        eval_episodes: 5,
        checkpoint_every: 250_000,
        ..TrainConfig::default()
    };
    let mut env = PathFollowingConfig::default();
    match c.algo.as_str() {
        "dqn" => {
            env.dqn_actions = 7;
            c.dqn = Some(DqnConfig { epsilon_decay_steps: 200_000, ..DqnConfig::default() });
        }
        algo => {
            if algo == "derb-ddpg" {
                c.train.memory = MemoryConfig::Derb {
                    derb: DerbConfig { eps_con_m: env.max_cross_track_m, ..DerbConfig::default() },
                    error_metric: "mean_cross_track_error_m".into(),
                };
            }
            c.ddpg = Some(DdpgConfig::default());
        }
    }
    c.path_following = Some(env);
}

/// Section 4.2.4's settings: TD3 (Algorithm 4) with lr 1e-3, gamma 0.98, tau 0.003, three
/// hidden layers of 32, policy delay 2; the prioritized dynamic-capacity buffer (4.48-4.55);
/// the curriculum of 3 x 2,000 episodes. Not given by the thesis: Gaussian exploration sigma
/// 0.1 (TD3's usual); four updates a step on batches of 64, one update per stored
/// transition (a step stores one per follower; with section 4.1's batch of 20 and one update
/// a step, 1,000 episodes of case 1 ended at 1% success against 14% with these); 1,000
/// random steps; a uniform or prioritized buffer of 100,000 transitions (the DCRB's initial
/// capacity).
fn formation_preset(c: &mut RunConfig) {
    c.train = TrainConfig {
        total_steps: 100_000_000,
        max_episodes: 6_000,
        learning_starts: 1_000,
        batch_size: 64,
        gradient_steps: 4,
        buffer_size: 100_000,
        memory: MemoryConfig::by_name("per-dcrb").expect("a known kind"),
        noise: NoiseConfig::Gaussian { sigma: 0.1 },
        eval_every: 400_000,
        eval_episodes: 5,
        checkpoint_every: 400_000,
        ..TrainConfig::default()
    };
    match c.algo.as_str() {
        "ddpg" => c.ddpg = Some(DdpgConfig::default()),
        _ => c.td3 = Some(Td3Config::default()),
    }
    c.formation = Some(FormationTaskConfig::default());
}

fn one_of_for(what: &str, value: &str, task: &str, accepted: &[&str]) -> Result<(), RunError> {
    if accepted.contains(&value) {
        Ok(())
    } else {
        Err(RunError::usage(format!("unknown {what} '{value}' for task {task} (accepted: {})", accepted.join(", "))))
    }
}

fn one_of(what: &str, value: &str, accepted: &[&str]) -> Result<(), RunError> {
    if accepted.contains(&value) {
        Ok(())
    } else {
        Err(RunError::usage(format!("unknown {what} '{value}' (accepted: {})", accepted.join(", "))))
    }
}

/// The `--set` entry that `--buffer KIND` stands for (checked here, so that an unknown kind
/// is reported as the flag's error).
pub fn buffer_set(kind: &str) -> Result<String, RunError> {
    MemoryConfig::by_name(kind).map_err(|_| {
        RunError::usage(format!("invalid value '{kind}' for '--buffer' (accepted: uniform, per, derb, per-dcrb)"))
    })?;
    Ok(format!("train.memory={{ kind = \"{kind}\" }}"))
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
}

/// Resolves the configuration of a new run of `task`.
pub fn resolve(task: &str, o: &Overrides) -> Result<RunConfig, RunError> {
    let file_table = match &o.file {
        Some(path) => Some(read_table(path)?),
        None => None,
    };
    let from_file = |key: &str| file_table.as_ref().and_then(|t| t.get(key)).and_then(|v| v.as_str().map(String::from));
    one_of("task", task, TASKS)?;
    let algo = o.algo.clone().or_else(|| from_file("algo")).unwrap_or_else(|| algos(task)[0].into());
    let preset_name = o.preset.clone().or_else(|| from_file("preset")).unwrap_or_else(|| presets(task)[0].into());
    if let Some(file_task) = from_file("task")
        && file_task != task
    {
        return Err(RunError::usage(format!(
            "{}: key 'task' is '{file_task}' but the command line asks for '{task}'",
            o.file.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
        )));
    }
    let base = preset(task, &algo, &preset_name, 0)?;
    let mut table = toml::Table::try_from(&base).map_err(|e| RunError::usage(format!("internal: {e}")))?;
    if let Some(ft) = &file_table {
        merge(&mut table, ft);
    }
    table.insert("algo".into(), toml::Value::String(algo));
    table.insert("preset".into(), toml::Value::String(preset_name));
    table.insert("task".into(), toml::Value::String(task.into()));
    if let Some(seed) = o.seed {
        table.insert("seed".into(), toml::Value::Integer(seed as i64));
    }
    if let Some(steps) = o.steps {
        set_path(&mut table, "train.total_steps", toml::Value::Integer(steps as i64));
    }
    if let Some(episodes) = o.episodes {
        set_path(&mut table, "train.max_episodes", toml::Value::Integer(episodes as i64));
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
        if set_keys.iter().any(|k| path.starts_with(k.as_str()) || k.starts_with(path)) {
            "--set".into()
        } else if let Some(f) = &o.file {
            f.display().to_string()
        } else {
            "the preset".into()
        }
    };
    typed(table, &source)
}

/// Reads a resolved `config.toml` back (for `--resume` and `uav eval`).
pub fn load_resolved(path: &Path) -> Result<RunConfig, RunError> {
    let table = read_table(path)?;
    let name = path.display().to_string();
    typed(table, &|_| name.clone())
}

fn typed(table: toml::Table, source: &dyn Fn(&str) -> String) -> Result<RunConfig, RunError> {
    let value = toml::Value::Table(table);
    let config: RunConfig = serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        RunError::usage(format!("{}: key '{path}': {}", source(&path), e.inner()))
    })?;
    one_of("task", &config.task, TASKS)?;
    one_of_for("algo", &config.algo, &config.task, algos(&config.task))?;
    one_of_for("preset", &config.preset, &config.task, presets(&config.task))?;
    config.train.validate().map_err(|e| RunError::usage(format!("{}: {e}", source("train"))))?;
    let want = section_of(&config.algo);
    let sections = config.sections();
    if let Some(other) = sections.iter().find(|s| **s != want) {
        return Err(RunError::usage(format!(
            "{}: section [{other}] does not apply to algo '{}' (accepted: [{want}])",
            source(other),
            config.algo,
        )));
    }
    if sections.is_empty() {
        return Err(RunError::usage(format!("missing section [{want}]")));
    }
    check_task(&config, source)?;
    check_algo(&config).map_err(|e| match e {
        RlError::InvalidConfig { key, value, accepted } => {
            RunError::usage(format!("{}: invalid value for '{key}': {value} (accepted: {accepted})", source(&key)))
        }
        other => RunError::usage(format!("{}: {other}", source(want))),
    })?;
    Ok(config)
}

/// The task section and the algorithm/buffer combinations each task accepts.
fn check_task(c: &RunConfig, source: &dyn Fn(&str) -> String) -> Result<(), RunError> {
    crate::ftc::check_config(c, source)?;
    crate::landing::check_config(c, source)?;
    let kind = c.train.memory.name();
    let combo = |accepted: &str| {
        Err(RunError::usage(format!(
            "{}: buffer '{kind}' cannot be used with algo '{}' on {} (accepted: {accepted})",
            source("train.memory"),
            c.algo,
            c.task
        )))
    };
    match c.task.as_str() {
        "path-following" => {
            if c.formation.is_some() {
                return Err(RunError::usage(format!(
                    "{}: section [formation] does not apply to task 'path-following'",
                    source("formation")
                )));
            }
            let env = c.path_following.as_ref().ok_or_else(|| RunError::usage("missing section [path_following]"))?;
            env.validate()
                .map_err(|e| RunError::usage(format!("{}: [path_following] {e}", source("path_following"))))?;
            match c.algo.as_str() {
                "derb-ddpg" if kind != "derb" => return combo("derb, which is what derb-ddpg means"),
                "ddpg" if kind == "derb" => return combo("uniform or per; derb is --algo derb-ddpg"),
                "dqn" if env.dqn_actions < 2 => {
                    return Err(RunError::usage(format!(
                        "{}: invalid value for 'path_following.dqn_actions': {} (accepted: an integer >= 2 for dqn)",
                        source("path_following.dqn_actions"),
                        env.dqn_actions
                    )));
                }
                "ddpg" | "derb-ddpg" if env.dqn_actions != 0 => {
                    return Err(RunError::usage(format!(
                        "{}: invalid value for 'path_following.dqn_actions': {} (accepted: 0 for {})",
                        source("path_following.dqn_actions"),
                        env.dqn_actions,
                        c.algo
                    )));
                }
                _ => {}
            }
        }
        "formation" => {
            let env = c.formation.as_ref().ok_or_else(|| RunError::usage("missing section [formation]"))?;
            env.validate().map_err(|e| RunError::usage(format!("{}: [formation] {e}", source("formation"))))?;
            if kind == "derb" {
                return combo(
                    "uniform, per or per-dcrb: derb needs a cross-track error, which only path-following reports",
                );
            }
            if c.path_following.is_some() {
                return Err(RunError::usage(format!(
                    "{}: section [path_following] does not apply to task 'formation'",
                    source("path_following")
                )));
            }
        }
        _ => {
            if c.formation.is_some() {
                return Err(RunError::usage(format!(
                    "{}: section [formation] does not apply to task '{}'",
                    source("formation"),
                    c.task
                )));
            }
            if c.path_following.is_some() {
                return Err(RunError::usage(format!(
                    "{}: section [path_following] does not apply to task '{}'",
                    source("path_following"),
                    c.task
                )));
            }
            if kind == "derb" {
                return combo(
                    "uniform, per or per-dcrb: derb needs a cross-track error, which only path-following reports",
                );
            }
        }
    }
    if c.algo == "sac" && kind != "uniform" {
        return combo("uniform: a SAC update reports no TD errors");
    }
    Ok(())
}

/// Each present algorithm section's own checks ([`AlgoConfig::validate`]).
fn check_algo(c: &RunConfig) -> Result<(), RlError> {
    c.algo_sections().iter().try_for_each(AlgoConfig::validate)
}

fn read_table(path: &Path) -> Result<toml::Table, RunError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RunError::usage(format!("cannot read config file '{}': {e}", path.display())))?;
    text.parse::<toml::Table>().map_err(|e| RunError::usage(format!("{}: malformed TOML: {e}", path.display())))
}

fn merge(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("split yields at least one part");
    let mut t = table;
    for p in parts {
        let entry = t.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        t = entry.as_table_mut().expect("just made a table");
    }
    t.insert(last.to_string(), value);
}

/// A `--set` value: TOML syntax when it parses (numbers, booleans, arrays, quoted
/// strings), a bare string otherwise.
fn parse_value(v: &str) -> toml::Value {
    format!("v = {v}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(v.to_string()))
}

/// The TOML text of a resolved config.
pub fn to_toml(config: &RunConfig) -> String {
    toml::to_string_pretty(config).expect("a resolved config always serialises")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_hold_the_documented_values() {
        let zoo = preset("pendulum", "td3", "zoo", 0).unwrap();
        assert_eq!(zoo.td3.as_ref().unwrap().actor_hidden, vec![400, 300]);
        assert_eq!(zoo.train.learning_starts, 10_000);
        assert_eq!(zoo.train.batch_size, 256);
        let thesis = preset("pendulum", "ddpg", "thesis", 0).unwrap();
        assert_eq!(thesis.ddpg.as_ref().unwrap().actor_hidden, vec![32, 32, 32]);
        assert_eq!(thesis.train.batch_size, 20);
        assert_eq!(thesis.ddpg.as_ref().unwrap().tau, 0.003);
    }

    #[test]
    fn set_overrides_and_round_trips() {
        let o = Overrides {
            sets: vec!["train.batch_size=64".into(), "td3.actor_hidden=[8, 8]".into()],
            seed: Some(3),
            ..Default::default()
        };
        let c = resolve("pendulum", &o).unwrap();
        assert_eq!(c.train.batch_size, 64);
        assert_eq!(c.td3.as_ref().unwrap().actor_hidden, vec![8, 8]);
        assert_eq!(c.seed, 3);
        let text = to_toml(&c);
        let back: RunConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn errors_name_the_key_and_what_is_accepted() {
        let o = Overrides { sets: vec!["train.bach_size=64".into()], ..Default::default() };
        let e = resolve("pendulum", &o).unwrap_err().to_string();
        assert!(e.contains("--set") && e.contains("bach_size") && e.contains("batch_size"), "{e}");
        let o = Overrides { sets: vec!["td3.gamma=1.5".into()], ..Default::default() };
        let e = resolve("pendulum", &o).unwrap_err().to_string();
        assert!(e.contains("td3.gamma") && e.contains("(0, 1]"), "{e}");
        let o = Overrides { sets: vec!["train.batch_size=0".into()], ..Default::default() };
        let e = resolve("pendulum", &o).unwrap_err().to_string();
        assert!(e.contains("train.batch_size") && e.contains(">= 1"), "{e}");
        let o = Overrides { algo: Some("ppo".into()), ..Default::default() };
        assert!(resolve("pendulum", &o).unwrap_err().to_string().contains("td3, ddpg, sac"));
        assert!(resolve("cartpole", &Overrides::default()).unwrap_err().to_string().contains("pendulum"));
    }
}
