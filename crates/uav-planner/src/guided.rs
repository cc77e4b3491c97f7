//! The guided planner, beyond the thesis: a global route over the fixed obstacles the map
//! knows, whose next waypoint becomes the destination of a learned local planner that
//! avoids what the map does not know, the moving spheres, within its sensor range.
//!
//! # Global layer
//!
//! At the start of a flight, A* over a 26-connected lattice ([`crate::astar`]) of
//! [`GuidedConfig::route_step`] (2 m, coarser than the flight's 1 m steps so a route across
//! a city costs milliseconds) finds a shortest route from the start to the goal around the
//! fixed obstacles only, keeping [`GuidedConfig::margin`] more than the UAV radius from
//! them; its edges are checked as swept spheres with parry3d. Without a route that keeps
//! the margin, the flight's own lattice without the margin is searched. The global layer
//! has no knowledge of the moving spheres. Each step the planner finds the route position
//! nearest to the UAV among the next few; when the UAV has been pushed more than
//! [`GuidedConfig::repair_distance`] from it, the route is computed again from where the
//! UAV is (a repair). Nothing else changes the route: the fixed obstacles do not move, so
//! a route once found is never blocked.
//!
//! # Local layer
//!
//! The waypoint is the first route position [`GuidedConfig::lookahead`] metres ahead
//! (optionally pulled back until the line to it clears the fixed obstacles,
//! [`GuidedConfig::line_of_sight`]). The local layer is the pedestrian planner's Q-table
//! flown as Algorithm 2: every *moving* sphere within the detection range is encoded as a
//! state of section 3.1.2 with the waypoint as the destination, the rows are summed (eq.
//! 3.17) and the best move is taken, ties towards the waypoint and with the pedestrian
//! planner's loop penalty ([`GuidedConfig::loop_penalty`]). With
//! [`GuidedConfig::far_destination`] the destination is placed far along the line to the
//! waypoint, so the destination cube is on the grid's face, where the table was trained
//! most; the goal itself once the waypoint is the route's end. The fixed obstacles are not
//! encoded: the route already goes around them, and their rows would pull the UAV off it.
//!
//! Masks keep the choice safe, each a map or sensor check rather than learning
//! ([`crate::shield`]): moves whose swept sphere would come within
//! [`GuidedConfig::fixed_margin`] of a fixed obstacle (the map's knowledge), and, with
//! [`GuidedConfig::shield`], moves whose swept sphere would come within
//! [`GuidedConfig::moving_margin`] of a detected moving sphere that keeps its velocity
//! through the step (the sensor reports each detected obstacle's position and velocity, as
//! a tracker would; the thesis's state already quantises the heading). When every move is
//! masked, the moving-sphere mask is dropped, then the fixed margin, then the fixed mask.
//!
//! On 1,000 worlds of each family (README), dropping the shield let 11, 36 and 46 flights
//! hit moving spheres in `sparse`, `dense` and `city`; the other settings change path
//! lengths by a few per cent at most.

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::actions::N_ACTIONS;
use crate::astar::{AStar, Replan};
use crate::flight::{Planner, in_bounds_mask, masked_argmax};
use crate::qplanner::argmax_towards;
use crate::sensor::SensorGrid;
use crate::shield::{clear_of_fixed, mask_fixed, mask_unsafe};
use crate::table::PolicyTable;
use crate::visits::Visits;
use crate::{Obstacle, Scenario, Vec3, World};

/// The guided planner's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuidedConfig {
    /// Clearance the global route keeps from fixed obstacles beyond the UAV radius, m.
    /// Default 1: room for the local layer's detours without touching them.
    pub margin: f64,
    /// How far ahead the waypoint is: the first route position at least this far from the
    /// UAV, past the one nearest to it, m. Default 5 (inside the 10 m sensor).
    pub lookahead: f64,
    /// Distance from the route beyond which it is computed again, m. Default 4.
    pub repair_distance: f64,
    /// Whether the local destination is placed far along the line to the waypoint.
    /// Default true.
    pub far_destination: bool,
    /// Whether moves towards a detected moving sphere's next position are masked.
    /// Default true.
    pub shield: bool,
    /// Clearance the shield keeps from moving spheres, m. Default 0.5.
    pub moving_margin: f64,
    /// Clearance the local moves keep from fixed obstacles where they can, m (moves that
    /// only touch-check are used when none keeps it). Default 0.25.
    pub fixed_margin: f64,
    /// Value taken off a move per earlier visit of the position it leads to, as the
    /// pedestrian planner's [`crate::qplanner::DecisionConfig::loop_penalty`]. Default 10.
    pub loop_penalty: f64,
    /// Whether the waypoint is pulled back until the line to it clears the fixed
    /// obstacles. Default false: on 1,000 worlds of each family it changed no flight's
    /// outcome and path lengths by under 0.1 %, and it costs a shape cast or two per
    /// decision near walls.
    pub line_of_sight: bool,
    /// Spacing of the lattice the global route is searched on, m; 0 for the flight's own
    /// step. Default 2: an eighth of the nodes, so a route across a city costs a few
    /// milliseconds; the local layer flies the flight's own steps between its waypoints.
    pub route_step: f64,
}

impl Default for GuidedConfig {
    fn default() -> Self {
        Self {
            margin: 1.0,
            lookahead: 5.0,
            repair_distance: 4.0,
            far_destination: true,
            shield: true,
            moving_margin: 0.5,
            fixed_margin: 0.25,
            route_step: 2.0,
            line_of_sight: false,
            loop_penalty: 10.0,
        }
    }
}

/// How far ahead along the route the nearest position is looked for.
const PROGRESS_WINDOW: usize = 24;

/// The guided planner.
#[derive(Debug, Clone)]
pub struct Guided {
    /// Its settings.
    pub config: GuidedConfig,
    table: Arc<PolicyTable>,
    global: AStar,
    route: Vec<Vec3>,
    progress: usize,
    route_ms: Vec<f64>,
    fixed: Vec<Obstacle>,
    near: Vec<usize>,
    visits: Visits,
    /// Route repairs in the current flight.
    pub repairs: u32,
}

impl Guided {
    /// A guided planner whose local layer flies `table`.
    pub fn new(table: Arc<PolicyTable>, config: GuidedConfig) -> Self {
        Self {
            config,
            table,
            global: AStar::new(Replan::WhenBlocked),
            route: Vec::new(),
            progress: 0,
            route_ms: Vec::new(),
            fixed: Vec::new(),
            near: Vec::new(),
            visits: Visits::default(),
            repairs: 0,
        }
    }

    /// The current global route (lattice positions).
    pub fn route(&self) -> &[Vec3] {
        &self.route
    }

    fn plan(&mut self, scenario: &Scenario, world: &World, from: Vec3, first: bool) {
        let t = Instant::now();
        let mut coarse = scenario.clone();
        if self.config.route_step > 0.0 {
            coarse.uav_speed = self.config.route_step / scenario.dt;
        }
        if first {
            self.global = AStar::new(Replan::WhenBlocked);
            self.global.margin = self.config.margin;
            self.global.begin(&coarse, world);
        }
        let mut route = self.global.static_route_from(&coarse, from);
        if route.is_none() {
            // The coarse node nearest to the UAV may be blocked, or the margin leave no way
            // through: the flight's own lattice without the margin.
            let mut tight = AStar::new(Replan::WhenBlocked);
            tight.begin(scenario, world);
            route = tight.static_route_from(scenario, from);
        }
        self.route = route.unwrap_or_default();
        self.progress = 0;
        self.route_ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
}

impl Planner for Guided {
    fn name(&self) -> &str {
        "guided"
    }

    fn begin(&mut self, scenario: &Scenario, world: &World) {
        self.route_ms.clear();
        self.visits.reset(scenario);
        self.repairs = 0;
        self.fixed = world.obstacles.iter().filter(|o| !o.is_moving()).cloned().collect();
        self.plan(scenario, world, scenario.start, true);
    }

    fn decide(&mut self, scenario: &Scenario, world: &World, pos: Vec3) -> usize {
        let step = scenario.step_length();
        let c = self.config;
        // Where on the route the UAV is; repaired when it has been pushed off.
        let end = (self.progress + PROGRESS_WINDOW).min(self.route.len());
        if let Some((j, d)) =
            (self.progress..end).map(|j| (j, (self.route[j] - pos).length_squared())).min_by(|a, b| a.1.total_cmp(&b.1))
        {
            self.progress = j;
            if d.sqrt() > c.repair_distance {
                self.repairs += 1;
                self.plan(scenario, world, pos, false);
            }
        }
        let goal = scenario.goal;
        let last = self.route.len().saturating_sub(1);
        let mut k = self.progress;
        while k < last && (self.route[k] - pos).length_squared() < c.lookahead * c.lookahead {
            k += 1;
        }
        // Not past a corner: the waypoint is pulled back along the route until the straight
        // line to it clears the fixed obstacles (the route position nearest the UAV always
        // does, up to the margin).
        if c.line_of_sight {
            let reach = c.lookahead + 2.0 * step;
            self.near.clear();
            self.near.extend((0..self.fixed.len()).filter(|&i| self.fixed[i].distance(pos) < reach));
            while k > self.progress
                && !self.near.iter().all(|&i| clear_of_fixed(&self.fixed[i], pos, self.route[k], world.uav_radius))
            {
                k -= 1;
            }
        } else {
            self.near.clear();
            self.near.extend(0..self.fixed.len());
        }
        let destination = if self.route.is_empty() || k >= last {
            goal
        } else if c.far_destination {
            let d = self.route[k] - pos;
            if d.length_squared() > 0.0 { pos + d.normalize() * 1.0e3 } else { goal }
        } else {
            self.route[k]
        };
        // Algorithm 2 over the moving spheres in range.
        let grid = SensorGrid::new(scenario.detection_range);
        let mut total = [0.0f32; N_ACTIONS];
        let mut seen = 0;
        for o in world.obstacles.iter().filter(|o| o.is_moving()) {
            if let Some(key) = grid.detect(pos, destination, o) {
                self.table.add_row(key, &mut total);
                seen += 1;
            }
        }
        if seen == 0 {
            self.table.add_row(grid.empty_state(pos, destination), &mut total);
        }
        // The masks: the map's fixed obstacles, then the moving spheres in range.
        let bounds = in_bounds_mask(world, pos, step);
        let near = self.near.iter().map(|&i| &self.fixed[i]);
        let (touching, fixed) = mask_fixed(bounds, near, world.uav_radius, pos, step, c.fixed_margin);
        let mut moving = fixed;
        if c.shield {
            let range2 = scenario.detection_range * scenario.detection_range;
            let in_range = world
                .obstacles
                .iter()
                .filter(|o| o.is_moving() && (o.closest_point(pos) - pos).length_squared() <= range2);
            mask_unsafe(&mut moving, in_range, world, pos, step, scenario.dt, 0.0, c.moving_margin);
        }
        // The loop penalty on positions flown before, as the pedestrian planner's.
        let mut score: [f64; N_ACTIONS] = std::array::from_fn(|a| f64::from(total[a]));
        if c.loop_penalty > 0.0 {
            self.visits.penalise(pos, c.loop_penalty, &mut score);
        }
        // Ties (rows never updated for some moves) go towards the waypoint, not to the first
        // move in the list.
        argmax_towards(&score, &moving, pos, destination)
            .or_else(|| argmax_towards(&score, &fixed, pos, destination))
            .or_else(|| argmax_towards(&score, &touching, pos, destination))
            .or_else(|| masked_argmax(&score, &bounds))
            .unwrap_or(0)
    }

    fn route_times_ms(&self) -> &[f64] {
        &self.route_ms
    }
}
