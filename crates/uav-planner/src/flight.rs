//! Flying one scenario with one planner, and what the flight measured.

use std::time::Instant;

use serde::Serialize;

use crate::actions::{self, N_ACTIONS};
use crate::error::{PlannerError, Result};
use crate::{Scenario, Vec3, World};

/// A planner: chooses one of the 26 moves each step.
pub trait Planner {
    /// A short name for tables and files (`qlearning`, `pedestrian`, `astar`, `apf`).
    fn name(&self) -> &str;

    /// Called once before a flight. Planners with full knowledge (A*) read the scenario
    /// here; the learned planners only look at what their sensor sees in
    /// [`Planner::decide`].
    fn begin(&mut self, _scenario: &Scenario, _world: &World) {}

    /// The move to make from `pos`, given the world now.
    fn decide(&mut self, scenario: &Scenario, world: &World, pos: Vec3) -> usize;

    /// The wall-clock times of the global routes computed in the current flight, ms
    /// (planners with a global layer; empty for the others). [`fly`] counts a route
    /// computed during a decision here and not in the decision's time.
    fn route_times_ms(&self) -> &[f64] {
        &[]
    }
}

/// What a flight ran into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionKind {
    /// A fixed obstacle.
    Fixed,
    /// A moving sphere.
    Moving,
    /// The bounds.
    Bounds,
}

/// Which moves keep the UAV sphere inside the bounds (the geofence every planner knows).
#[inline]
pub fn in_bounds_mask(world: &World, pos: Vec3, step: f64) -> [bool; N_ACTIONS] {
    std::array::from_fn(|a| world.in_bounds(pos + actions::offset(a) * step))
}

/// The best allowed action of a row of values (ties to the lower index); `None` when no
/// action is allowed.
#[inline]
pub fn masked_argmax<T: PartialOrd + Copy>(values: &[T; N_ACTIONS], mask: &[bool; N_ACTIONS]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for a in 0..N_ACTIONS {
        if mask[a] && best.is_none_or(|b| values[a] > values[b]) {
            best = Some(a);
        }
    }
    best
}

/// The outcome and measurements of one flight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightResult {
    /// The planner's name.
    pub planner: String,
    /// Reached the goal without collision.
    pub success: bool,
    /// Hit an obstacle or left the bounds.
    pub collided: bool,
    /// Ran out of steps.
    pub timed_out: bool,
    /// UAV positions from the start, one per step, m.
    pub path: Vec<Vec3>,
    /// Length of the flown path, m.
    pub path_length_m: f64,
    /// Smallest surface-to-surface distance to any obstacle along the path, m (0 on a
    /// collision).
    pub min_clearance_m: f64,
    /// Steps flown.
    pub steps: u32,
    /// Mean wall-clock time of one decision (sensing plus choice; a global route computed
    /// meanwhile is counted in `route_ms` instead), microseconds.
    pub mean_decision_us: f64,
    /// What the flight collided with, if it did.
    pub collision: Option<CollisionKind>,
    /// Steps that ended on a lattice position visited before in the flight: 0 for a flight
    /// that never turns back, large for one that loops.
    pub revisits: u32,
    /// Every decision's wall-clock time, microseconds (for percentiles; not serialised).
    #[serde(skip)]
    pub decision_us: Vec<f32>,
    /// The wall-clock time of each global route the planner computed, ms.
    #[serde(skip)]
    pub route_ms: Vec<f64>,
}

impl FlightResult {
    /// The summary object of the command line's `--json`: success, collided, collision
    /// (`fixed`, `moving`, `bounds` or null), timed_out, revisits, path_length_m,
    /// min_clearance_m, steps, mean_decision_us.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "success": self.success,
            "collided": self.collided,
            "collision": self.collision,
            "timed_out": self.timed_out,
            "revisits": self.revisits,
            "path_length_m": self.path_length_m,
            "min_clearance_m": if self.min_clearance_m.is_finite() { self.min_clearance_m } else { -1.0 },
            "steps": self.steps,
            "mean_decision_us": self.mean_decision_us,
        })
    }

    /// The path as CSV text: `step,t_s,x_m,y_m,z_m`.
    pub fn path_csv(&self, dt: f64) -> String {
        let mut s = String::from("step,t_s,x_m,y_m,z_m\n");
        for (i, p) in self.path.iter().enumerate() {
            s.push_str(&format!("{i},{},{},{},{}\n", i as f64 * dt, p.x, p.y, p.z));
        }
        s
    }

    /// Writes [`FlightResult::path_csv`] to `path`.
    pub fn write_csv(&self, path: impl AsRef<std::path::Path>, dt: f64) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.path_csv(dt)).map_err(|e| PlannerError::io(path, e))
    }
}

/// Flies `scenario` with `planner` until the goal, a collision or `max_steps`.
///
/// Each step the planner chooses a move, the move is checked as a swept sphere against the
/// obstacles' motion during the step and against the bounds, and the obstacles advance.
/// Positions are kept on the lattice `start + step * (i, j, k)` with integer offsets so
/// that long flights accumulate no rounding drift.
pub fn fly(scenario: &Scenario, planner: &mut dyn Planner) -> FlightResult {
    let mut world = scenario.world();
    planner.begin(scenario, &world);
    let step = scenario.step_length();
    let mut lattice = [0i64; 3];
    let mut pos = scenario.start;
    let mut r = FlightResult {
        planner: planner.name().to_string(),
        success: false,
        collided: false,
        timed_out: false,
        path: vec![pos],
        path_length_m: 0.0,
        min_clearance_m: world.clearance(pos),
        steps: 0,
        mean_decision_us: 0.0,
        collision: None,
        revisits: 0,
        decision_us: Vec::new(),
        route_ms: Vec::new(),
    };
    let mut visited = std::collections::HashSet::new();
    visited.insert(lattice);
    let mut decide_s = 0.0;
    while r.steps < scenario.max_steps {
        let routes = planner.route_times_ms().len();
        let t = Instant::now();
        let a = planner.decide(scenario, &world, pos);
        let routed_ms: f64 = planner.route_times_ms()[routes..].iter().sum();
        let took = (t.elapsed().as_secs_f64() - routed_ms * 1e-3).max(0.0);
        decide_s += took;
        r.decision_us.push((took * 1e6) as f32);
        for (l, d) in lattice.iter_mut().zip(actions::ACTIONS[a]) {
            *l += d as i64;
        }
        let next = scenario.start + Vec3::new(lattice[0] as f64, lattice[1] as f64, lattice[2] as f64) * step;
        let sweep = world.sweep(pos, next, scenario.dt, true);
        world.advance(scenario.dt);
        r.path_length_m += (next - pos).length();
        r.min_clearance_m = r.min_clearance_m.min(sweep.min_clearance);
        pos = next;
        r.path.push(pos);
        r.steps += 1;
        r.revisits += u32::from(!visited.insert(lattice));
        if sweep.collided() {
            r.collision = Some(match sweep.hit {
                Some(i) if world.obstacles[i].is_moving() => CollisionKind::Moving,
                Some(_) => CollisionKind::Fixed,
                None => CollisionKind::Bounds,
            });
            r.collided = true;
            r.min_clearance_m = 0.0;
            break;
        }
        if scenario.reached(pos) {
            r.success = true;
            break;
        }
    }
    r.timed_out = !r.success && !r.collided;
    r.route_ms = planner.route_times_ms().to_vec();
    r.mean_decision_us = if r.steps > 0 { decide_s * 1e6 / r.steps as f64 } else { 0.0 };
    r
}
