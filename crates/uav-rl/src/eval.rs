//! Flying episodes for evaluation: a policy or a classical controller on a task's
//! environment, seeded episode by episode, every step open to an observer (the run
//! machinery's telemetry recorder), and the figures of the episodes by name.

use serde::Serialize;

use crate::env::{Env, EpisodeInfo, ResetOptions};
use crate::error::Result;
use crate::task::{Baseline, Outcomes};
use crate::trainer::act_rows;

/// Who flies.
pub enum Pilot<'a, E> {
    /// A policy acting on one agent's observation row (applied to every row of a task whose
    /// agents share it).
    Policy(&'a mut dyn FnMut(&[f32], &mut [f32])),
    /// A classical controller.
    Baseline(Box<dyn Baseline<E>>),
}

impl<E> std::fmt::Debug for Pilot<'_, E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Pilot::Policy(_) => "Pilot::Policy",
            Pilot::Baseline(_) => "Pilot::Baseline",
        })
    }
}

/// What sees every step of the flown episodes.
pub trait FlightObserver<E> {
    /// Episode `episode` has been reset; `step` counts the steps of every episode so far.
    fn begin(&mut self, env: &E, episode: u64, step: u64) -> Result<()>;
    /// A step was taken (the global step count after it).
    fn step(&mut self, env: &E, step: u64) -> Result<()>;
    /// The episode ended with these figures (return, length, success, metrics).
    fn end(&mut self, episode: u64, step: u64, values: &[(String, f64)]) -> Result<()>;
}

/// Sees nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unobserved;

impl<E> FlightObserver<E> for Unobserved {
    fn begin(&mut self, _: &E, _: u64, _: u64) -> Result<()> {
        Ok(())
    }
    fn step(&mut self, _: &E, _: u64) -> Result<()> {
        Ok(())
    }
    fn end(&mut self, _: u64, _: u64, _: &[(String, f64)]) -> Result<()> {
        Ok(())
    }
}

/// One flown episode.
#[derive(Debug, Clone, PartialEq)]
pub struct Episode {
    /// The seed it was reset with.
    pub seed: u64,
    /// Its undiscounted return.
    pub ret: f64,
    /// Its steps.
    pub length: u64,
    /// Its success and metrics.
    pub info: EpisodeInfo,
}

/// The figures of an episode that every sink gets: return, length, success (for tasks
/// that define it) and the task's metrics by name.
pub fn episode_values(ret: f64, length: u64, info: &EpisodeInfo, names: &[&str]) -> Vec<(String, f64)> {
    let mut v = vec![("return".to_string(), ret), ("length".to_string(), length as f64)];
    if let Some(s) = info.success {
        v.push(("success".into(), f64::from(u8::from(s))));
    }
    v.extend(names.iter().zip(&info.metrics).map(|(n, m)| (n.to_string(), *m)));
    v
}

/// Flies `episodes` episodes of `env` with seeds `seed, seed + 1, ...`; `after` is told
/// each episode as it ends (a progress display).
pub fn fly<E: Env>(
    env: &mut E,
    mut pilot: Pilot<'_, E>,
    episodes: u32,
    seed: u64,
    observer: &mut dyn FlightObserver<E>,
    mut after: impl FnMut(&Episode),
) -> Result<Vec<Episode>> {
    let k = env.shared_agents().max(1);
    let mut obs = vec![0.0; env.observation_space().dim()];
    let mut action = vec![0.0; env.action_space().dim()];
    let names = env.episode_metric_names();
    let mut out = Vec::with_capacity(episodes as usize);
    let mut global = 0u64;
    for i in 0..episodes {
        let s = seed + u64::from(i);
        env.reset(Some(s), &ResetOptions::default(), &mut obs)?;
        if let Pilot::Baseline(b) = &mut pilot {
            b.reset(env);
        }
        observer.begin(env, u64::from(i), global)?;
        let (mut ret, mut length) = (0.0, 0u64);
        loop {
            let step = match &mut pilot {
                Pilot::Policy(act) => {
                    act_rows(k, &obs, &mut action, |o, a| act(o, a));
                    env.step(&action, &mut obs)
                }
                Pilot::Baseline(b) => b.step(env, &mut obs),
            };
            ret += step.reward;
            length += 1;
            global += 1;
            observer.step(env, global)?;
            if step.done() {
                break;
            }
        }
        let info = env.episode_info();
        observer.end(u64::from(i), global, &episode_values(ret, length, &info, &names))?;
        let e = Episode { seed: s, ret, length, info };
        after(&e);
        out.push(e);
    }
    Ok(out)
}

/// A metric over the episodes: its mean over the episodes where it is finite, the worst
/// (largest) value, and over how many episodes it was finite.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricSummary {
    /// The metric's name.
    pub name: String,
    /// Mean over the episodes where it is finite (NaN when it never is).
    pub mean: f64,
    /// Largest finite value (NaN when it is never finite).
    pub worst: f64,
    /// Episodes where it is finite.
    pub episodes: usize,
}

/// The figures of a batch of episodes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Mean return.
    pub mean_return: f64,
    /// Population standard deviation of the returns.
    pub std_return: f64,
    /// Number of episodes.
    pub episodes: usize,
    /// Every episode's return, in seed order.
    pub returns: Vec<f64>,
    /// Share of successful episodes, for tasks that define success.
    pub success_rate: Option<f64>,
    /// The task's episode metrics.
    pub metrics: Vec<MetricSummary>,
    /// Episodes per class, for tasks whose episodes fall into classes.
    pub outcomes: Vec<(String, usize)>,
}

impl Summary {
    /// The figures of `episodes` of a task with episode metrics `names` and classes
    /// `outcomes`.
    pub fn of(episodes: &[Episode], names: &[&str], outcomes: Option<Outcomes>) -> Self {
        let n = episodes.len();
        let returns: Vec<f64> = episodes.iter().map(|e| e.ret).collect();
        let mean = returns.iter().sum::<f64>() / n.max(1) as f64;
        let std = (returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n.max(1) as f64).sqrt();
        let flags: Vec<bool> = episodes.iter().filter_map(|e| e.info.success).collect();
        let metrics = names
            .iter()
            .enumerate()
            .map(|(j, name)| {
                let vals: Vec<f64> =
                    episodes.iter().filter_map(|e| e.info.metrics.get(j).copied()).filter(|v| v.is_finite()).collect();
                MetricSummary {
                    name: name.to_string(),
                    mean: if vals.is_empty() { f64::NAN } else { vals.iter().sum::<f64>() / vals.len() as f64 },
                    worst: vals.iter().copied().fold(f64::NAN, f64::max),
                    episodes: vals.len(),
                }
            })
            .collect();
        let outcomes = outcomes
            .and_then(|o| names.iter().position(|n| *n == o.metric).map(|j| (o, j)))
            .map(|(o, j)| {
                o.classes
                    .iter()
                    .enumerate()
                    .map(|(c, name)| {
                        let count = episodes.iter().filter(|e| e.info.metrics.get(j) == Some(&(c as f64))).count();
                        (name.to_string(), count)
                    })
                    .collect()
            })
            .unwrap_or_default();
        Summary {
            mean_return: mean,
            std_return: std,
            episodes: n,
            returns,
            success_rate: (!flags.is_empty()).then(|| flags.iter().filter(|&&f| f).count() as f64 / flags.len() as f64),
            metrics,
            outcomes,
        }
    }

    /// The summary of metric `name`.
    pub fn metric(&self, name: &str) -> Option<&MetricSummary> {
        self.metrics.iter().find(|m| m.name == name)
    }
}
