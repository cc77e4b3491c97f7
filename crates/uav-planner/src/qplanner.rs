//! Flying a trained Q-table: Algorithm 1 (section 3.1.3) and Algorithm 2 (section 3.2.3).
//!
//! Each step the sensor encodes every obstacle within the detection range as one state
//! (section 3.1.2). With one obstacle or none, the best action of that state's row is
//! taken; with several, the rows are summed, `Q_total(s, a) = sum_j Q_obj(s, a)` (eq.
//! 3.17, Algorithm 1's composite table), and the best action of the sum is taken. The
//! planner sees nothing beyond the detection range. Moves that would leave the bounds are
//! never chosen: the bounds are the UAV's geofence, known to every planner, and are not
//! part of the state.
//!
//! # The decision, made robust
//!
//! Algorithm 2 takes "the action with the largest Q_total" and says no more. Flown that
//! way ([`DecisionConfig::thesis`]) the greedy policy loops: in front of an obstacle the
//! summed rows push the UAV aside, the obstacle-free row pulls it back once the obstacle
//! leaves the range, and it flies the same few cells until it times out (18 of 20 failures
//! in unseen worlds were such loops). [`DecisionConfig`] holds the choices the thesis
//! leaves open, each off in the thesis-literal setting:
//!
//! - `tie_break`: Q-values within `1e-6` of the best count as tied, and the tie goes to the
//!   move best aligned with the goal rather than to the first move in the list (which is
//!   "up"): rows never updated for some moves are equal, and the list's order is no reason
//!   to climb;
//! - `loop_penalty`: each lattice position the flight has already visited lowers the value
//!   of the move onto it by this much per visit (a tabu on the flight's own trace), so a
//!   loop costs more each time round and the UAV leaves it;
//! - `shield`: moves that would touch an obstacle in sensor range (the swept UAV sphere
//!   against the fixed ones, the closest approach to a moving sphere keeping its velocity
//!   through the step) are not chosen, as the moves that would leave the bounds are not
//!   ([`crate::shield`]); when every move is unsafe the mask is dropped.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::actions::N_ACTIONS;
use crate::flight::{Planner, in_bounds_mask, masked_argmax};
use crate::reward::goal_cosine;
use crate::sensor::{Detection, SensorGrid};
use crate::shield::mask_unsafe;
use crate::table::PolicyTable;
use crate::visits::Visits;
use crate::{Scenario, Vec3, World};

/// How the greedy move is chosen from `Q_total` (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DecisionConfig {
    /// Ties go to the move best aligned with the goal. Default true.
    pub tie_break: bool,
    /// Value taken off a move per earlier visit of the position it leads to. Default 10,
    /// more than the spread of a row's values away from a collision, so a position once
    /// left is not flown again while another safe move exists (chosen on worlds of the
    /// families with seeds from 50,000, apart from the ones reported: 0.3, 1, 3 and 10 gave
    /// 81, 91, 94 and 96 % in `city`).
    pub loop_penalty: f64,
    /// Moves touching an obstacle in sensor range are not chosen. Default true.
    pub shield: bool,
    /// Clearance the shield keeps from moving spheres, m. Default 0.5.
    pub moving_margin: f64,
}

impl Default for DecisionConfig {
    fn default() -> Self {
        Self { tie_break: true, loop_penalty: 10.0, shield: true, moving_margin: 0.5 }
    }
}

impl DecisionConfig {
    /// Algorithm 2 as printed: the first move with the largest `Q_total`.
    pub fn thesis() -> Self {
        Self { tie_break: false, loop_penalty: 0.0, shield: false, moving_margin: 0.0 }
    }
}

/// The allowed move with the largest value, ties (within `1e-6`) to the move best aligned
/// with the line from `pos` to `towards`; `None` when no move is allowed.
pub fn argmax_towards<T: Into<f64> + PartialOrd + Copy>(
    values: &[T; N_ACTIONS],
    mask: &[bool; N_ACTIONS],
    pos: Vec3,
    towards: Vec3,
) -> Option<usize> {
    let best = masked_argmax(values, mask)?;
    let top: f64 = values[best].into();
    let tied: [f64; N_ACTIONS] = std::array::from_fn(|a| {
        if mask[a] && values[a].into() >= top - 1e-6 { goal_cosine(a, pos, towards) } else { f64::NEG_INFINITY }
    });
    masked_argmax(&tied, mask)
}

/// A planner flying a Q-table greedily with the summed rows of eq. 3.17.
#[derive(Debug, Clone)]
pub struct QPlanner {
    name: String,
    table: Arc<PolicyTable>,
    detections: Vec<Detection>,
    /// How the move is chosen.
    pub decision: DecisionConfig,
    visits: Visits,
}

impl QPlanner {
    /// A planner named `name` flying `table` with the default (robust) decision.
    pub fn new(name: impl Into<String>, table: Arc<PolicyTable>) -> Self {
        Self {
            name: name.into(),
            table,
            detections: Vec::with_capacity(32),
            decision: DecisionConfig::default(),
            visits: Visits::default(),
        }
    }

    /// The same planner with another decision rule.
    pub fn with_decision(mut self, decision: DecisionConfig) -> Self {
        self.decision = decision;
        self
    }

    /// The table.
    pub fn table(&self) -> &PolicyTable {
        &self.table
    }

    /// `Q_total` at `pos` (the "none" state's row when nothing is detected).
    pub fn q_total(&mut self, grid: &SensorGrid, world: &World, pos: Vec3, goal: Vec3) -> [f32; N_ACTIONS] {
        grid.observe(pos, goal, &world.obstacles, &mut self.detections);
        let mut total = [0.0f32; N_ACTIONS];
        if self.detections.is_empty() {
            self.table.add_row(grid.empty_state(pos, goal), &mut total);
        }
        for d in &self.detections {
            self.table.add_row(d.key, &mut total);
        }
        total
    }

    /// How many obstacles the last decision saw.
    pub fn detected(&self) -> usize {
        self.detections.len()
    }
}

impl Planner for QPlanner {
    fn name(&self) -> &str {
        &self.name
    }

    fn begin(&mut self, scenario: &Scenario, _world: &World) {
        self.visits.reset(scenario);
    }

    fn decide(&mut self, scenario: &Scenario, world: &World, pos: Vec3) -> usize {
        let grid = SensorGrid::new(scenario.detection_range);
        let total = self.q_total(&grid, world, pos, scenario.goal);
        let step = scenario.step_length();
        let bounds = in_bounds_mask(world, pos, step);
        let d = self.decision;
        let mut mask = bounds;
        if d.shield {
            let seen = self.detections.iter().map(|x| &world.obstacles[x.obstacle]);
            mask_unsafe(&mut mask, seen, world, pos, step, scenario.dt, 0.0, d.moving_margin);
            if !mask.iter().any(|&m| m) {
                mask = bounds;
            }
        }
        if !d.tie_break && d.loop_penalty == 0.0 {
            return masked_argmax(&total, &mask).unwrap_or(0);
        }
        let mut score: [f64; N_ACTIONS] = std::array::from_fn(|a| f64::from(total[a]));
        if d.loop_penalty > 0.0 {
            self.visits.penalise(pos, d.loop_penalty, &mut score);
        }
        if d.tie_break { argmax_towards(&score, &mask, pos, scenario.goal) } else { masked_argmax(&score, &mask) }
            .unwrap_or(0)
    }
}
