//! A training's progress as its caller sees it: a counter of steps or episodes with the
//! rate and the recent return, evaluations as notes.

use std::time::Instant;

use uav_rl::trainer::{EpisodeRecord, EvalRecord, TrainConfig};

use super::Control;
use crate::progress::{Counter, CounterSpec};

/// A training's progress: steps (or episodes, when the budget is in episodes) with
/// steps/s, the episode, the recent return (and success rate, for tasks that define
/// success); evaluations as notes.
pub(crate) struct TrainProgress {
    counter: Box<dyn Counter>,
    /// The budget counts episodes (`max_episodes`), not steps.
    by_episode: bool,
    start_step: u64,
    t0: Instant,
    step: u64,
    episodes: u64,
    recent: std::collections::VecDeque<(f64, Option<bool>)>,
}

impl TrainProgress {
    pub(crate) fn new(control: &Control, step: u64, episode: u64, train: &TrainConfig) -> Self {
        let by_episode = train.max_episodes > 0;
        let counter = control.progress.counter(CounterSpec {
            label: control.label.clone(),
            total: if by_episode { train.max_episodes } else { train.total_steps },
            unit: if by_episode { "episodes" } else { "steps" },
            position: if by_episode { episode } else { step },
        });
        Self {
            counter,
            by_episode,
            start_step: step,
            t0: Instant::now(),
            step,
            episodes: episode,
            recent: Default::default(),
        }
    }

    fn rate(&self) -> f64 {
        (self.step - self.start_step) as f64 / self.t0.elapsed().as_secs_f64().max(1e-9)
    }

    /// "recent return -150.2, success 80 %" over the last 10 episodes.
    fn recent(&self) -> String {
        let n = self.recent.len().max(1) as f64;
        let ret = self.recent.iter().map(|(r, _)| r).sum::<f64>() / n;
        let flags: Vec<bool> = self.recent.iter().filter_map(|(_, s)| *s).collect();
        let success = if flags.is_empty() {
            String::new()
        } else {
            format!(", success {:.0} %", 100.0 * flags.iter().filter(|&&f| f).count() as f64 / flags.len() as f64)
        };
        format!("recent return {ret:.1}{success}")
    }

    fn message(&self) -> String {
        format!("{:.0} steps/s, episode {}, {}", self.rate(), self.episodes, self.recent())
    }

    pub(crate) fn step(&mut self, step: u64) {
        self.step = step;
        // A message costs a format; a thousand steps apart is several times a second.
        if !self.by_episode && step.is_multiple_of(1024) {
            let message = self.message();
            self.counter.update(step, &message);
        }
    }

    pub(crate) fn episode(&mut self, r: &EpisodeRecord) {
        self.episodes = r.episode + 1;
        self.step = r.step;
        self.recent.push_back((r.episode_return, r.info.success));
        if self.recent.len() > 10 {
            self.recent.pop_front();
        }
        if self.by_episode {
            let message = self.message();
            self.counter.update(self.episodes, &message);
        }
    }

    pub(crate) fn eval(&mut self, r: &EvalRecord) {
        let success = r.success_rate().map(|v| format!(", success {:.0} %", 100.0 * v)).unwrap_or_default();
        self.counter.note(&format!("eval at step {}: mean return {:.1} ± {:.1}{success}", r.step, r.mean(), r.std()));
    }

    pub(crate) fn finish(&mut self) {
        self.counter.finish();
    }
}
