//! Every task by name, so front ends (the command line, the Python package) build an
//! environment from a name and a JSON config without knowing its Rust type.

use crate::env::Env;
use crate::error::{Result, RlError};
use crate::tasks::ftc::{Axis, FtcEnv};
use crate::tasks::{FormationEnv, Landing, PathFollowing, Pendulum};

/// An environment behind a pointer, sendable to another thread (a Python binding releases
/// the GIL while it steps, a sweep runs one per core).
pub type BoxedEnv = Box<dyn Env + Send>;

/// What a front end needs to know about a task before it builds one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TaskSpec {
    /// The name the command line uses (`uav train NAME`).
    pub name: &'static str,
    /// The Gymnasium id the Python package registers.
    pub gym_id: &'static str,
    /// Steps after which the environment truncates an episode itself, if it does.
    pub max_episode_steps: Option<u32>,
    /// One line saying what the task is.
    pub summary: &'static str,
}

/// The registered tasks.
pub const TASKS: &[TaskSpec] = &[
    TaskSpec {
        name: "pendulum",
        gym_id: "uav/Pendulum-v1",
        max_episode_steps: Some(200),
        summary: "Gymnasium's Pendulum-v1, the reference task that checks the learning core",
    },
    TaskSpec {
        name: "path-following",
        gym_id: "uav/PathFollowing-v0",
        max_episode_steps: None,
        summary: "fixed-wing path following with a PID yaw loop (section 4.1): circle, rectangle, sine missions",
    },
    TaskSpec {
        name: "formation",
        gym_id: "uav/Formation-v0",
        max_episode_steps: None,
        summary: "four followers hold a triangle behind a leader (section 4.2); the joint observation is 4 x 12, the action 4 x 3",
    },
    TaskSpec {
        name: "landing",
        gym_id: "uav/Landing-v0",
        max_episode_steps: Some(300),
        summary: "a quadrotor lands on a shuttling or circling platform (section 4.3): accelerations through the cascaded controller",
    },
    TaskSpec {
        name: "ftc-lon",
        gym_id: "uav/FtcLongitudinal-v0",
        max_episode_steps: Some(1000),
        summary: "fault-tolerant altitude tracking with the elevator (chapter 5, eqs. 5.29-5.32), faults at 10 s",
    },
    TaskSpec {
        name: "ftc-lat",
        gym_id: "uav/FtcLateral-v0",
        max_episode_steps: Some(1000),
        summary: "fault-tolerant heading and bank tracking with aileron and rudder (chapter 5, eqs. 5.33-5.36), faults at 10 s",
    },
];

/// The spec of the task called `name` (its command-line name or its Gymnasium id).
pub fn spec(name: &str) -> Result<&'static TaskSpec> {
    TASKS.iter().find(|t| t.name == name || t.gym_id == name).ok_or_else(|| RlError::InvalidConfig {
        key: "task".into(),
        value: format!("{name:?}"),
        accepted: TASKS.iter().map(|t| format!("{} ({})", t.name, t.gym_id)).collect::<Vec<_>>().join(", "),
    })
}

/// Builds the task called `name` with `config`, a JSON object of the task's config keys
/// (an empty object or `null` for the defaults); `seed` seeds its generator.
pub fn make(name: &str, config: &serde_json::Value, seed: u64) -> Result<BoxedEnv> {
    let spec = spec(name)?;
    let no_keys = |task: &str| -> Result<()> {
        match config {
            serde_json::Value::Null => Ok(()),
            serde_json::Value::Object(m) if m.is_empty() => Ok(()),
            other => Err(RlError::InvalidConfig {
                key: format!("{task} config"),
                value: other.to_string(),
                accepted: "no keys (this task has no settings)".into(),
            }),
        }
    };
    match spec.name {
        "pendulum" => {
            no_keys("pendulum")?;
            Ok(Box::new(Pendulum::new(seed)))
        }
        "path-following" => Ok(Box::new(PathFollowing::new(parse_config("path-following", config)?, seed)?)),
        "formation" => Ok(Box::new(FormationEnv::new(parse_config("formation", config)?, seed)?)),
        "landing" => Ok(Box::new(Landing::new(parse_config("landing", config)?, seed)?)),
        "ftc-lon" => Ok(Box::new(FtcEnv::new(Axis::Lon, parse_config("ftc-lon", config)?, seed)?)),
        "ftc-lat" => Ok(Box::new(FtcEnv::new(Axis::Lat, parse_config("ftc-lat", config)?, seed)?)),
        other => Err(RlError::Internal(format!("task {other} is listed but not built"))),
    }
}

/// Parses a task's config from JSON into its typed form, naming the offending key.
pub fn parse_config<T: serde::de::DeserializeOwned + Default>(task: &str, config: &serde_json::Value) -> Result<T> {
    if config.is_null() {
        return Ok(T::default());
    }
    serde_json::from_value(config.clone()).map_err(|e| RlError::InvalidConfig {
        key: format!("{task} config"),
        value: config.to_string(),
        accepted: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::ResetOptions;

    #[test]
    fn every_listed_task_builds_and_steps() {
        for t in TASKS {
            let mut env = make(t.name, &serde_json::Value::Null, 0).unwrap();
            let mut obs = vec![0.0; env.observation_space().dim()];
            env.reset(Some(1), &ResetOptions::default(), &mut obs).unwrap();
            let action = vec![0.0; env.action_space().dim()];
            let out = env.step(&action, &mut obs);
            assert!(out.reward.is_finite(), "{}", t.name);
            assert!(obs.iter().all(|v| v.is_finite()), "{}", t.name);
            assert_eq!(spec(t.gym_id).unwrap().name, t.name);
        }
    }

    #[test]
    fn unknown_task_names_the_accepted_ones() {
        let err = make("nope", &serde_json::Value::Null, 0).err().unwrap().to_string();
        assert!(err.contains("pendulum (uav/Pendulum-v1)"), "{err}");
        let err = make("pendulum", &serde_json::json!({"x": 1}), 0).err().unwrap().to_string();
        assert!(err.contains("pendulum config"), "{err}");
    }
}
