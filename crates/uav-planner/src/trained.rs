//! A trained planner: its Q-table, how it was trained, and its training curves; saving
//! and loading a run directory.
//!
//! A run directory holds `qtable.bin` (the compact table of [`PolicyTable::to_bytes`],
//! whose header is the JSON of the reward, seed and training configuration) and
//! `training_curves.csv` (one row per 100 episodes). Training time is reported but not
//! stored, so the same seed always writes the same bytes.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::error::{PlannerError, Result};
use crate::qplanner::QPlanner;
use crate::reward::RewardKind;
use crate::table::PolicyTable;
use crate::training::{PhaseKind, TrainConfig};

/// The file name of the table in a run directory.
pub const TABLE_FILE: &str = "qtable.bin";
/// The file name of the training curves in a run directory.
pub const CURVES_FILE: &str = "training_curves.csv";

/// How a training episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EpisodeOutcome {
    /// Reached the goal.
    Success,
    /// Hit an obstacle or the bounds.
    Collision,
    /// Ran out of steps.
    Timeout,
}

/// One training episode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// Its phase.
    pub phase: PhaseKind,
    /// How it ended.
    pub outcome: EpisodeOutcome,
    /// Its steps.
    pub steps: u32,
}

/// One window of training episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CurveRow {
    /// The phase of the window's episodes.
    pub phase: PhaseKind,
    /// Episodes since the start of training at the end of the window.
    pub episodes_end: u64,
    /// Episodes in the window.
    pub episodes: u64,
    /// Successful episodes.
    pub successes: u64,
    /// Episodes ended by a collision.
    pub collisions: u64,
    /// Episodes that ran out of steps.
    pub timeouts: u64,
}

impl CurveRow {
    /// Successes over episodes.
    pub fn success_rate(&self) -> f64 {
        self.successes as f64 / self.episodes.max(1) as f64
    }

    /// Failures (collisions and timeouts) over episodes: Table 3.2's miss rate.
    pub fn miss_rate(&self) -> f64 {
        1.0 - self.success_rate()
    }
}

/// Every training episode's outcome, and the windows the thesis tabulates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrainingCurves {
    /// The episodes in order.
    pub records: Vec<EpisodeRecord>,
}

impl TrainingCurves {
    /// Consecutive windows of `window` episodes, never spanning two phases (a phase's last
    /// window may be shorter).
    pub fn windows(&self, window: u64) -> Vec<CurveRow> {
        let mut out: Vec<CurveRow> = Vec::new();
        for (i, r) in self.records.iter().enumerate() {
            let open = out.last().is_some_and(|w| w.phase == r.phase && w.episodes < window);
            if !open {
                out.push(CurveRow {
                    phase: r.phase,
                    episodes_end: 0,
                    episodes: 0,
                    successes: 0,
                    collisions: 0,
                    timeouts: 0,
                });
            }
            let w = out.last_mut().expect("a window was just opened");
            w.episodes += 1;
            w.episodes_end = i as u64 + 1;
            match r.outcome {
                EpisodeOutcome::Success => w.successes += 1,
                EpisodeOutcome::Collision => w.collisions += 1,
                EpisodeOutcome::Timeout => w.timeouts += 1,
            }
        }
        out
    }

    /// Table 3.1: cumulative successful episodes and rate at every 100 episodes.
    pub fn cumulative_success(&self, every: u64) -> Vec<(u64, u64, f64)> {
        let mut ok = 0;
        let mut out = Vec::new();
        for (i, r) in self.records.iter().enumerate() {
            ok += u64::from(r.outcome == EpisodeOutcome::Success);
            let n = i as u64 + 1;
            if n.is_multiple_of(every) {
                out.push((n, ok, ok as f64 / n as f64));
            }
        }
        out
    }

    /// The CSV of 100-episode windows.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("phase,episodes_end,episodes,successes,collisions,timeouts,success_rate\n");
        for w in self.windows(100) {
            s.push_str(&format!(
                "{},{},{},{},{},{},{}\n",
                w.phase.name(),
                w.episodes_end,
                w.episodes,
                w.successes,
                w.collisions,
                w.timeouts,
                w.success_rate()
            ));
        }
        s
    }
}

#[derive(Serialize, Deserialize)]
struct Header {
    reward: RewardKind,
    seed: u64,
    config: TrainConfig,
}

/// What [`TrainedPlanner::save`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SavedPolicy {
    /// The table file.
    pub table_path: PathBuf,
    /// Its size, bytes.
    pub table_bytes: u64,
    /// The curves file.
    pub curves_path: PathBuf,
}

/// A trained planner.
#[derive(Debug, Clone)]
pub struct TrainedPlanner {
    /// The reward it was trained with.
    pub reward: RewardKind,
    /// Its training configuration.
    pub config: TrainConfig,
    /// Its training seed.
    pub seed: u64,
    /// Its Q-table.
    pub table: Arc<PolicyTable>,
    /// Its training curves (empty when loaded from a file).
    pub curves: TrainingCurves,
    /// Wall-clock training time, s (0 when loaded).
    pub train_seconds: f64,
}

impl TrainedPlanner {
    /// The planner name of its reward: `qlearning` (eq. 3.1) or `pedestrian`.
    pub fn planner_name(&self) -> &'static str {
        match self.reward {
            RewardKind::Basic => "qlearning",
            RewardKind::Pedestrian => "pedestrian",
        }
    }

    /// A planner flying the table.
    pub fn planner(&self) -> QPlanner {
        QPlanner::new(self.planner_name(), Arc::clone(&self.table))
    }

    /// The table file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = Header { reward: self.reward, seed: self.seed, config: self.config.clone() };
        self.table.to_bytes(&serde_json::to_vec(&header).expect("the header always serialises"))
    }

    /// Reads a table file's bytes; `name` is used in errors.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<Self> {
        let (table, header) = PolicyTable::from_bytes(bytes, name)?;
        let h: Header = serde_json::from_slice(&header)
            .map_err(|e| PlannerError::BadFile { path: name.to_string(), message: format!("bad header: {e}") })?;
        Ok(Self {
            reward: h.reward,
            config: h.config,
            seed: h.seed,
            table: Arc::new(table),
            curves: TrainingCurves::default(),
            train_seconds: 0.0,
        })
    }

    /// Writes `qtable.bin` and `training_curves.csv` into `dir` (created if needed).
    pub fn save(&self, dir: impl AsRef<Path>) -> Result<SavedPolicy> {
        let dir = dir.as_ref();
        std::fs::create_dir_all(dir).map_err(|e| PlannerError::io(dir, e))?;
        let table_path = dir.join(TABLE_FILE);
        let bytes = self.to_bytes();
        // Atomically: a crash or a full disk never leaves a truncated table under the name.
        uav_rl::policy::write_atomic(&table_path, &bytes).map_err(|e| match e {
            // The path is the error's own; the message alone, so it is not named twice.
            uav_rl::RlError::Io { path, message } => PlannerError::Io { path, message },
            other => PlannerError::Io { path: table_path.display().to_string(), message: other.to_string() },
        })?;
        let curves_path = dir.join(CURVES_FILE);
        std::fs::write(&curves_path, self.curves.to_csv()).map_err(|e| PlannerError::io(&curves_path, e))?;
        Ok(SavedPolicy { table_path, table_bytes: bytes.len() as u64, curves_path })
    }

    /// Loads the planner saved in `dir` (or the table file itself).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let file = if path.is_dir() { path.join(TABLE_FILE) } else { path.to_path_buf() };
        let bytes = std::fs::read(&file).map_err(|e| PlannerError::io(&file, e))?;
        Self::from_bytes(&bytes, &file.display().to_string())
    }
}
