//! Training the planners' Q-table on random episodes (sections 3.1.3 and 3.2.2).
//!
//! Each episode is a fresh random scenario ([`crate::random()`]) drawn from the run's seed;
//! the UAV flies it epsilon-greedily on `Q_total` (the same sum of rows it flies with)
//! until it reaches the goal, collides or runs out of steps. The pedestrian planner trains
//! in the thesis's three phases, fixed obstacles only, moving obstacles only, then both
//! (section 3.2.2, Table 3.2); the basic planner in one phase with both kinds.
//!
//! # What each state learns from
//!
//! The state describes one obstacle, and flying sums the rows of all detected obstacles
//! (eq. 3.17). Training matches that: after each move, every detected obstacle's state is
//! updated with the reward of that obstacle (its distance terms and its collision penalty,
//! plus the terms that need no obstacle), towards the state of the same obstacle after the
//! move, or towards the "none" state once it has left the range. The "none" state is
//! updated every step with the obstacle-free terms. A collision is terminal for the state
//! of the obstacle that was hit and for none other, whose transitions bootstrap as if the
//! flight had gone on, so an obstacle's row is not blamed for another one's collision.
//! Reaching the goal is terminal for all; running out of steps is a truncation.
//!
//! # Update rule and exploration
//!
//! The update is `uav-rl`'s tabular Q-learning, with the standard learning-rate rule by
//! default (eq. 3.16 as intended; see that module for the printed typo) and eq. 3.5's
//! overwrite rule selectable. Exploration is per phase: epsilon falls linearly from
//! `epsilon_start` to `epsilon_end` over the first `epsilon_decay_fraction` of the phase's
//! episodes, then stays there, so every phase explores its new situations and the last
//! part of each phase measures the greedy planner (the thesis gives no schedule).

use std::sync::Arc;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use uav_rl::algo::{QLearning, QLearningConfig, UpdateRule};

use crate::actions::{self, N_ACTIONS};
use crate::family::{Family, family_draw};
use crate::flight::{in_bounds_mask, masked_argmax};
use crate::random::{RandomScenarioConfig, random};
use crate::reward::{BasicRewardConfig, PedestrianRewardConfig, RewardKind, Step, Subject};
use crate::scenario::goal_reached;
use crate::scenario::{ObstacleSpec, Scenario};
use crate::sensor::{Detection, SensorGrid, cube_of_index};
use crate::table::IndexedTable;
use crate::trained::{EpisodeOutcome, EpisodeRecord, TrainedPlanner, TrainingCurves};
use crate::{Obstacle, Vec3};

/// Which obstacles a training phase's episodes contain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseKind {
    /// Fixed obstacles only.
    Fixed,
    /// Moving obstacles only.
    Moving,
    /// Both.
    Mixed,
}

impl PhaseKind {
    /// The name used in tables and files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fixed => "fixed",
            Self::Moving => "moving",
            Self::Mixed => "mixed",
        }
    }
}

/// One training phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phase {
    /// Which obstacles its episodes contain.
    pub kind: PhaseKind,
    /// Its number of episodes.
    pub episodes: u64,
    /// The family its worlds are drawn from ([`crate::family`], without the route check);
    /// none: [`TrainConfig::scenarios`] (the thesis's phases).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub family: Option<Family>,
}

/// How a planner is trained.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// The reward. Default pedestrian.
    pub reward: RewardKind,
    /// Eq. 3.1's weights.
    pub basic: BasicRewardConfig,
    /// Eqs. 3.10-3.15's weights.
    pub pedestrian: PedestrianRewardConfig,
    /// Learning rate of the standard rule. Default 0.5 (the thesis gives none): most
    /// states are visited a few times only, and a large step lets one collision mark an
    /// action as dangerous at once.
    pub alpha: f64,
    /// Discount rate. Default 0.5 (the thesis gives none). A collision 5 steps (2.5 s)
    /// ahead still weighs -31 against the attraction's at most 2 per step. With 0.9 the
    /// per-step differences between moves (a few tenths) drown in the noise of the
    /// bootstrapped values of rarely visited, aliased states, and the greedy moves in open
    /// space stop being the shortest (measured: 10 % longer paths on an empty area).
    pub gamma: f64,
    /// Value of every state-action pair before training. Default 0 (the thesis's).
    pub initial_value: f64,
    /// Whether a new obstacle state starts from the obstacle-free state's row with the same
    /// destination cube (see [`IndexedTable::new`]) instead of from `initial_value`.
    /// Default true: of the 3.2 million states most are seen a few times, and a zero row
    /// makes the first move tried the greedy one (the rewards are mostly positive), so a
    /// far, harmless obstacle would turn the UAV aside. Starting from the obstacle-free
    /// row means an obstacle changes the plan only where its own experience says so.
    pub obstacle_prior: bool,
    /// The update rule. Default standard (eq. 3.16 as intended); `overwrite` is eq. 3.5.
    pub rule: UpdateRule,
    /// The phases, in order. Default: for the pedestrian reward fixed, moving, mixed with
    /// 30,000 episodes each (3 x 10^4, Table 3.2); for the basic reward one mixed phase of
    /// 30,000.
    pub phases: Vec<Phase>,
    /// Exploration at the start of each phase. Default 0.2.
    pub epsilon_start: f64,
    /// Exploration after the decay. Default 0.0.
    pub epsilon_end: f64,
    /// Fraction of each phase over which epsilon decays. Default 0.5.
    pub epsilon_decay_fraction: f64,
    /// The episodes' random scenarios; each phase keeps only its kinds of obstacles.
    /// Default: the random scenarios' defaults with twice the obstacles (20 fixed, 12
    /// moving), so that an episode meets more of them.
    pub scenarios: RandomScenarioConfig,
    /// Step duration, s. Default 0.5 (as scenario files).
    pub dt: f64,
    /// UAV speed per axis, m/s. Default 2.0 (as scenario files).
    pub uav_speed: f64,
    /// Detection range, m. Default 10.
    pub detection_range: f64,
    /// Steps before an episode times out. Default 600 (as scenario files).
    pub max_steps: u32,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self::for_reward(RewardKind::Pedestrian)
    }
}

impl TrainConfig {
    /// The default configuration for a reward.
    pub fn for_reward(reward: RewardKind) -> Self {
        let phases = match reward {
            RewardKind::Pedestrian => [PhaseKind::Fixed, PhaseKind::Moving, PhaseKind::Mixed]
                .map(|kind| Phase { kind, episodes: 30_000, family: None })
                .to_vec(),
            RewardKind::Basic => vec![Phase { kind: PhaseKind::Mixed, episodes: 30_000, family: None }],
        };
        Self {
            reward,
            basic: BasicRewardConfig::default(),
            pedestrian: PedestrianRewardConfig::default(),
            alpha: 0.5,
            gamma: 0.5,
            rule: UpdateRule::Standard,
            initial_value: 0.0,
            obstacle_prior: true,
            phases,
            epsilon_start: 0.2,
            epsilon_end: 0.0,
            epsilon_decay_fraction: 0.5,
            scenarios: RandomScenarioConfig { fixed: 20, moving: 12, ..RandomScenarioConfig::default() },
            dt: crate::scenario::DEFAULT_DT,
            uav_speed: crate::scenario::DEFAULT_UAV_SPEED,
            detection_range: crate::scenario::DEFAULT_DETECTION_RANGE,
            max_steps: crate::scenario::DEFAULT_MAX_STEPS,
        }
    }

    /// The thesis's phases followed by a curriculum over the families: mixed phases of
    /// `episodes` each on `sparse`, `dense` and `city` worlds, so the table meets the tall
    /// obstacles and crowds it will fly among.
    pub fn with_family_curriculum(mut self, episodes: u64) -> Self {
        for family in [Family::Sparse, Family::Dense, Family::City] {
            self.phases.push(Phase { kind: PhaseKind::Mixed, episodes, family: Some(family) });
        }
        self
    }

    /// The same configuration with `episodes` in every phase.
    pub fn with_episodes(mut self, episodes: u64) -> Self {
        self.phases.iter_mut().for_each(|p| p.episodes = episodes);
        self
    }

    /// Episodes over all phases.
    pub fn total_episodes(&self) -> u64 {
        self.phases.iter().map(|p| p.episodes).sum()
    }

    fn epsilon(&self, episode_in_phase: u64, phase_episodes: u64) -> f64 {
        let decay = (self.epsilon_decay_fraction * phase_episodes as f64).max(1.0);
        let f = (episode_in_phase as f64 / decay).min(1.0);
        self.epsilon_start + f * (self.epsilon_end - self.epsilon_start)
    }
}

/// Where training is, reported every 100 episodes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainProgress {
    /// The current phase.
    pub phase: PhaseKind,
    /// Episodes done over all phases.
    pub episodes_done: u64,
    /// Episodes in all phases.
    pub episodes_total: u64,
    /// Success rate of the last 100 episodes.
    pub recent_success_rate: f64,
    /// Rows in the table so far.
    pub table_rows: usize,
}

/// Trains a planner with the default configuration of `reward`; `episodes` (per phase)
/// overrides the default count. `progress` is called every 100 episodes.
pub fn train(
    reward: RewardKind,
    episodes: Option<u64>,
    seed: u64,
    progress: &mut dyn FnMut(&TrainProgress),
) -> TrainedPlanner {
    let mut cfg = TrainConfig::for_reward(reward);
    if let Some(n) = episodes {
        cfg = cfg.with_episodes(n);
    }
    train_with(&cfg, seed, progress)
}

/// Trains a planner as `cfg` says.
pub fn train_with(cfg: &TrainConfig, seed: u64, progress: &mut dyn FnMut(&TrainProgress)) -> TrainedPlanner {
    let started = std::time::Instant::now();
    let qcfg = QLearningConfig { alpha: cfg.alpha, gamma: cfg.gamma, rule: cfg.rule, ..QLearningConfig::default() };
    let mut agent = QLearning::new(qcfg, IndexedTable::new(cfg.initial_value, cfg.obstacle_prior));
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut ep = Episode::default();
    let mut records = Vec::with_capacity(cfg.total_episodes() as usize);
    let total = cfg.total_episodes();
    for phase in &cfg.phases {
        let mut sc = cfg.scenarios.clone();
        match phase.kind {
            PhaseKind::Fixed => sc.moving = 0,
            PhaseKind::Moving => sc.fixed = 0,
            PhaseKind::Mixed => {}
        }
        for i in 0..phase.episodes {
            let eps = cfg.epsilon(i, phase.episodes);
            let scenario_seed = rng.random::<u64>();
            let s = match phase.family {
                None => random(scenario_seed, &sc),
                Some(f) => {
                    let mut s = family_draw(f, &mut ChaCha8Rng::seed_from_u64(scenario_seed));
                    match phase.kind {
                        PhaseKind::Fixed => s.obstacles.retain(|o| !o.is_moving()),
                        PhaseKind::Moving => s.obstacles.retain(ObstacleSpec::is_moving),
                        PhaseKind::Mixed => {}
                    }
                    s
                }
            };
            let rec = ep.run(cfg, &s, eps, phase.kind, &mut agent, &mut rng);
            records.push(rec);
            if records.len().is_multiple_of(100) {
                let last = &records[records.len() - 100..];
                let ok = last.iter().filter(|r| r.outcome == EpisodeOutcome::Success).count();
                progress(&TrainProgress {
                    phase: phase.kind,
                    episodes_done: records.len() as u64,
                    episodes_total: total,
                    recent_success_rate: ok as f64 / 100.0,
                    table_rows: agent.table.n_rows(),
                });
            }
        }
    }
    TrainedPlanner {
        reward: cfg.reward,
        config: cfg.clone(),
        seed,
        table: Arc::new(agent.table.to_policy()),
        curves: TrainingCurves { records },
        train_seconds: started.elapsed().as_secs_f64(),
    }
}

/// Scratch buffers reused across episodes.
#[derive(Debug, Default)]
struct Episode {
    now: Vec<Detection>,
    next: Vec<Detection>,
    keys: Vec<u64>,
    before: Vec<Obstacle>,
}

impl Episode {
    #[allow(clippy::too_many_arguments)]
    fn run(
        &mut self,
        cfg: &TrainConfig,
        s: &Scenario,
        eps: f64,
        phase: PhaseKind,
        agent: &mut QLearning<IndexedTable>,
        rng: &mut ChaCha8Rng,
    ) -> EpisodeRecord {
        let mut world = s.world();
        let grid = SensorGrid::new(cfg.detection_range);
        let step = cfg.uav_speed * cfg.dt;
        let (goal, tol) = (s.goal, cfg.detection_range / 6.0);
        let mut lattice = [0i64; 3];
        let mut pos = s.start;
        grid.observe(pos, goal, &world.obstacles, &mut self.now);
        let mut total = [0.0f64; N_ACTIONS];
        let mut outcome = EpisodeOutcome::Timeout;
        let mut steps = 0;
        while steps < cfg.max_steps {
            steps += 1;
            let mask = in_bounds_mask(&world, pos, step);
            let a = if rng.random::<f64>() < eps {
                let n = mask.iter().filter(|&&m| m).count();
                let k = rng.random_range(0..n.max(1));
                (0..N_ACTIONS).filter(|&a| mask[a]).nth(k).unwrap_or(0)
            } else {
                self.keys.clear();
                if self.now.is_empty() {
                    self.keys.push(grid.empty_state(pos, goal) as u64);
                }
                self.keys.extend(self.now.iter().map(|d| d.key as u64));
                agent.q_sum(&self.keys, &mut total);
                masked_argmax(&total, &mask).unwrap_or(0)
            };
            for (l, d) in lattice.iter_mut().zip(actions::ACTIONS[a]) {
                *l += d as i64;
            }
            let next = s.start + Vec3::new(lattice[0] as f64, lattice[1] as f64, lattice[2] as f64) * step;
            let sweep = world.sweep(pos, next, cfg.dt, false);
            self.before.clear();
            self.before.extend(self.now.iter().map(|d| world.obstacles[d.obstacle].clone()));
            world.advance(cfg.dt);
            let collided = sweep.collided();
            let reached = !collided && goal_reached(next, goal, tol);
            grid.observe(next, goal, &world.obstacles, &mut self.next);
            let dest = cube_of_index(grid.destination_cube(goal - next));
            let st = Step {
                before: pos,
                after: next,
                goal,
                dt: cfg.dt,
                uav_radius: s.uav_radius,
                detection_range: cfg.detection_range,
                destination_after: next + Vec3::new(dest[0] as f64, dest[1] as f64, dest[2] as f64) * grid.cube,
                reached,
            };
            let reward = |sub: Option<Subject>| match cfg.reward {
                RewardKind::Basic => cfg.basic.reward(&st, sub),
                RewardKind::Pedestrian => cfg.pedestrian.reward(&st, sub),
            };
            let empty_next = grid.empty_state(next, goal) as u64;
            for (d, before) in self.now.iter().zip(&self.before) {
                let hit = sweep.hit == Some(d.obstacle);
                let r = reward(Some(Subject { before, after: &world.obstacles[d.obstacle], collided: hit }));
                let nk = self.next.iter().find(|n| n.obstacle == d.obstacle).map_or(empty_next, |n| n.key as u64);
                agent.update(d.key as u64, a, r, nk, reached || hit);
            }
            agent.update(grid.empty_state(pos, goal) as u64, a, reward(None), empty_next, reached);
            pos = next;
            std::mem::swap(&mut self.now, &mut self.next);
            if collided {
                outcome = EpisodeOutcome::Collision;
                break;
            }
            if reached {
                outcome = EpisodeOutcome::Success;
                break;
            }
        }
        EpisodeRecord { phase, outcome, steps }
    }
}
