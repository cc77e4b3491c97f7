//! The A* baseline: a shortest path on the 26-connected lattice of the step length (the
//! lattice the learned planners' moves form), with full knowledge of the fixed obstacles.
//!
//! Moving obstacles are known only where they are now: each step the planner checks the
//! rest of its plan against the moving spheres' current positions and, when it is blocked
//! (or on every step, with [`Replan::EveryStep`]), plans again from where it is with the
//! spheres frozen in place. A node is free when the UAV sphere there clears every
//! obstacle; an edge is free when the swept sphere along it does. Edge costs are the move
//! lengths (1, `sqrt 2`, `sqrt 3` steps) and the heuristic is the exact 26-connected
//! distance on an empty lattice, so the plan is optimal for the world as frozen.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use parry3d_f64::math::Pose;
use parry3d_f64::query::{ShapeCastOptions, cast_shapes};
use parry3d_f64::shape::Ball;
use serde::{Deserialize, Serialize};

use crate::actions::{ACTIONS, N_ACTIONS, length_in_steps};
use crate::flight::{Planner, in_bounds_mask, masked_argmax};
use crate::reward::goal_cosine;
use crate::scenario::goal_reached;
use crate::{Obstacle, Scenario, Vec3, World};

/// When the A* baseline plans again.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Replan {
    /// Every step.
    EveryStep,
    /// When the moving spheres' current positions block the rest of the plan.
    WhenBlocked,
}

/// The 26-connected distance between lattice offsets, in steps: `sqrt 3` per move along
/// all three axes, `sqrt 2` per move along two, 1 per move along one.
pub fn lattice_distance(d: [i64; 3]) -> f64 {
    let mut a = d.map(|x| x.abs() as f64);
    a.sort_by(|x, y| y.total_cmp(x));
    const S3: f64 = 1.732_050_807_568_877_2;
    S3 * a[2] + std::f64::consts::SQRT_2 * (a[1] - a[2]) + (a[0] - a[1])
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Open {
    f: f64,
    g: f64,
    node: u32,
}

impl Eq for Open {}

impl Ord for Open {
    // A min-heap on f, then on larger g (deeper first), then on the node index, so the
    // expansion order and the plan are the same on every run.
    fn cmp(&self, o: &Self) -> Ordering {
        o.f.total_cmp(&self.f).then(self.g.total_cmp(&o.g)).then(o.node.cmp(&self.node))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// The lattice `start + step * k` of the positions where the UAV sphere fits inside the
/// bounds: the lowest offsets `k` and the node count per axis (at least 1).
pub(crate) fn lattice_range(s: &Scenario, step: f64) -> ([i64; 3], [i64; 3]) {
    let r = s.uav_radius;
    let lo: [i64; 3] = std::array::from_fn(|i| ((s.bounds.min[i] + r - s.start[i]) / step).ceil() as i64);
    let hi: [i64; 3] = std::array::from_fn(|i| ((s.bounds.max[i] - r - s.start[i]) / step).floor() as i64);
    (lo, std::array::from_fn(|i| (hi[i] - lo[i] + 1).max(1)))
}

#[derive(Debug, Clone, Default)]
struct Lattice {
    origin: Vec3,
    step: f64,
    lo: [i64; 3],
    n: [i64; 3],
    static_clearance: Vec<f32>,
    fixed: Vec<Obstacle>,
    radius: f64,
    /// The fixed obstacles that can come within `CAP_STEPS` steps of some node of each
    /// cell of `CELL` x `CELL` x `CELL` nodes, computed when a cell is first needed.
    cells: Vec<Option<Box<[u32]>>>,
    cn: [i64; 3],
}

/// Nodes per side of a cell of the obstacle lists.
const CELL: i64 = 4;
/// Node clearances are kept up to this many steps: an edge is at most `sqrt 3` steps long,
/// so nothing farther can touch it or decide whether it is free.
const CAP_STEPS: f64 = 2.0;

impl Lattice {
    /// The lattice of `s`; `margin` (m) is added to the UAV radius in every clearance
    /// test, not to the bounds, so the nodes are the same with any margin.
    fn new(s: &Scenario, world: &World, margin: f64) -> Self {
        let step = s.step_length();
        let r = s.uav_radius;
        let (lo, n) = lattice_range(s, step);
        let count = (n[0] * n[1] * n[2]) as usize;
        let cn: [i64; 3] = std::array::from_fn(|i| (n[i] + CELL - 1) / CELL);
        Self {
            origin: s.start,
            step,
            lo,
            n,
            static_clearance: vec![f32::NAN; count],
            fixed: world.obstacles.iter().filter(|o| !o.is_moving()).cloned().collect(),
            radius: r + margin,
            cells: vec![None; (cn[0] * cn[1] * cn[2]) as usize],
            cn,
        }
    }

    /// The indices of the fixed obstacles that can come within `CAP_STEPS` steps of the UAV
    /// surface at a node of the cell of `c`.
    fn near(&mut self, c: [i64; 3]) -> usize {
        let k: [i64; 3] = std::array::from_fn(|i| ((c[i] - self.lo[i]) / CELL).clamp(0, self.cn[i] - 1));
        let idx = ((k[0] * self.cn[1] + k[1]) * self.cn[2] + k[2]) as usize;
        if self.cells[idx].is_none() {
            let half = (CELL - 1) as f64 / 2.0;
            let centre = self.pos(std::array::from_fn(|i| self.lo[i] + k[i] * CELL)) + Vec3::splat(half * self.step);
            let reach = 3f64.sqrt() * half * self.step + self.radius + CAP_STEPS * self.step;
            let list: Vec<u32> =
                (0..self.fixed.len()).filter(|&i| self.fixed[i].distance(centre) <= reach).map(|i| i as u32).collect();
            self.cells[idx] = Some(list.into_boxed_slice());
        }
        idx
    }

    fn len(&self) -> usize {
        self.static_clearance.len()
    }

    fn id(&self, c: [i64; 3]) -> Option<u32> {
        let l: [i64; 3] = std::array::from_fn(|i| c[i] - self.lo[i]);
        if (0..3).all(|i| l[i] >= 0 && l[i] < self.n[i]) {
            Some(((l[0] * self.n[1] + l[1]) * self.n[2] + l[2]) as u32)
        } else {
            None
        }
    }

    fn coords(&self, id: u32) -> [i64; 3] {
        let id = id as i64;
        [
            id / (self.n[1] * self.n[2]) + self.lo[0],
            (id / self.n[2]) % self.n[1] + self.lo[1],
            id % self.n[2] + self.lo[2],
        ]
    }

    fn pos(&self, c: [i64; 3]) -> Vec3 {
        self.origin + Vec3::new(c[0] as f64, c[1] as f64, c[2] as f64) * self.step
    }

    fn lattice_of(&self, p: Vec3) -> [i64; 3] {
        let d = (p - self.origin) / self.step;
        [d.x.round() as i64, d.y.round() as i64, d.z.round() as i64]
    }

    fn clearance(&mut self, id: u32) -> f64 {
        let c = self.static_clearance[id as usize];
        if !c.is_nan() {
            return c as f64;
        }
        let c = self.coords(id);
        let p = self.pos(c);
        let cap = CAP_STEPS * self.step;
        let radius = self.radius;
        let cell = self.near(c);
        let near = self.cells[cell].as_deref().unwrap_or(&[]);
        // Capped: an obstacle not listed is farther than the cap from every node of the cell.
        let d = near.iter().map(|&i| self.fixed[i as usize].distance(p) - radius).fold(cap, f64::min);
        self.static_clearance[id as usize] = d as f32;
        d
    }

    /// Whether the UAV sphere sweeping from `a` to `b` (node ids) clears the fixed
    /// obstacles and the frozen moving spheres.
    fn edge_free(&mut self, a: u32, b: u32, len: f64, moving: &[(Vec3, f64)]) -> bool {
        let (ca, cb) = (self.clearance(a), self.clearance(b));
        let (pa, pb) = (self.pos(self.coords(a)), self.pos(self.coords(b)));
        for &(c, r) in moving {
            if segment_point_distance(pa, pb, c) <= r + self.radius {
                return false;
            }
        }
        if ca <= 0.0 || cb <= 0.0 {
            return false;
        }
        // Clearance changes by at most the distance moved, and every point of the edge is
        // within half its length of an end.
        if ca >= len / 2.0 && cb >= len / 2.0 {
            return true;
        }
        let ball = Ball::new(self.radius);
        let opts = ShapeCastOptions::with_max_time_of_impact(1.0);
        let radius = self.radius;
        let cell = self.near(self.coords(a));
        let near = self.cells[cell].as_deref().unwrap_or(&[]);
        near.iter().map(|&i| &self.fixed[i as usize]).all(|o| {
            o.distance(pa) - radius > len
                || cast_shapes(
                    &Pose::from_translation(pa),
                    pb - pa,
                    &ball,
                    &o.pose(),
                    Vec3::ZERO,
                    o.parry_shape(),
                    opts,
                )
                .expect("parry3d supports these shapes")
                .is_none()
        })
    }
}

fn segment_point_distance(a: Vec3, b: Vec3, p: Vec3) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}

/// The A* baseline planner.
#[derive(Debug, Clone)]
pub struct AStar {
    /// Extra clearance from the fixed obstacles every node and edge must keep, m. Default 0.
    pub margin: f64,
    /// When to plan again. Default [`Replan::EveryStep`], as the baseline is specified: it replans around the moving spheres' current positions at every step.
    pub replan: Replan,
    lattice: Lattice,
    plan: Vec<u32>,
    g: Vec<f64>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    generation: u32,
    /// Searches run in the current flight.
    pub searches: u32,
}

impl Default for AStar {
    fn default() -> Self {
        Self::new(Replan::EveryStep)
    }
}

impl AStar {
    /// A planner with the given replanning policy.
    pub fn new(replan: Replan) -> Self {
        Self {
            margin: 0.0,
            replan,
            lattice: Lattice::default(),
            plan: Vec::new(),
            g: Vec::new(),
            parent: Vec::new(),
            stamp: Vec::new(),
            generation: 0,
            searches: 0,
        }
    }

    fn moving_now(world: &World) -> Vec<(Vec3, f64)> {
        world.obstacles.iter().filter(|o| o.is_moving()).map(|o| (o.center(), o.bounding_radius())).collect()
    }

    /// A shortest path from `from` to a node within `tol` of `goal`, the moving spheres
    /// frozen at `moving`; the node ids after `from`, or `None` when there is none.
    fn search(&mut self, from: u32, goal: Vec3, tol: f64, moving: &[(Vec3, f64)]) -> Option<Vec<u32>> {
        self.searches += 1;
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.generation = 1;
        }
        let lat = &self.lattice;
        // The flight ends at any node within `tol` of the goal on every axis: a box of
        // lattice nodes. The heuristic is the lattice distance to its nearest node, the
        // per-axis distances to the box's intervals (the 26-connected distance grows with
        // each of them), admissible and consistent.
        let lo_t: [i64; 3] = std::array::from_fn(|i| ((goal[i] - tol - lat.origin[i]) / lat.step).ceil() as i64);
        let hi_t: [i64; 3] = std::array::from_fn(|i| ((goal[i] + tol - lat.origin[i]) / lat.step).floor() as i64);
        let step = lat.step;
        let h = move |c: [i64; 3]| {
            let d: [i64; 3] = std::array::from_fn(|i| (lo_t[i] - c[i]).max(c[i] - hi_t[i]).max(0));
            lattice_distance(d) * step
        };
        let mut open = BinaryHeap::new();
        self.g[from as usize] = 0.0;
        self.stamp[from as usize] = self.generation;
        self.parent[from as usize] = from;
        open.push(Open { f: h(lat.coords(from)), g: 0.0, node: from });
        while let Some(Open { g, node, .. }) = open.pop() {
            if g > self.g[node as usize] {
                continue;
            }
            let c = self.lattice.coords(node);
            if goal_reached(self.lattice.pos(c), goal, tol) {
                let mut path = vec![node];
                let mut n = node;
                while n != from {
                    n = self.parent[n as usize];
                    path.push(n);
                }
                path.pop();
                path.reverse();
                return Some(path);
            }
            for (a, d) in ACTIONS.iter().enumerate() {
                let nc = [c[0] + d[0] as i64, c[1] + d[1] as i64, c[2] + d[2] as i64];
                let Some(nb) = self.lattice.id(nc) else { continue };
                let len = length_in_steps(a) * self.lattice.step;
                let ng = g + len;
                let seen = self.stamp[nb as usize] == self.generation;
                if seen && ng >= self.g[nb as usize] {
                    continue;
                }
                if !self.lattice.edge_free(node, nb, len, moving) {
                    continue;
                }
                self.stamp[nb as usize] = self.generation;
                self.g[nb as usize] = ng;
                self.parent[nb as usize] = node;
                open.push(Open { f: ng + h(nc), g: ng, node: nb });
            }
        }
        None
    }

    fn plan_blocked(&mut self, from: u32, moving: &[(Vec3, f64)]) -> bool {
        let mut prev = from;
        for i in 0..self.plan.len() {
            let n = self.plan[i];
            let (a, b) = (self.lattice.coords(prev), self.lattice.coords(n));
            let len = lattice_distance([b[0] - a[0], b[1] - a[1], b[2] - a[2]]) * self.lattice.step;
            if !self.lattice.edge_free(prev, n, len, moving) {
                return true;
            }
            prev = n;
        }
        false
    }
}

impl AStar {
    /// A shortest route from `from` to the goal around the fixed obstacles only (the moving
    /// ones are ignored), as lattice positions after `from`; `None` when there is none or
    /// `from` is not a free lattice node. [`Planner::begin`] must have been called.
    pub fn static_route_from(&mut self, scenario: &Scenario, from: Vec3) -> Option<Vec<Vec3>> {
        let here = self.lattice.id(self.lattice.lattice_of(from))?;
        let ids = self.search(here, scenario.goal, scenario.goal_tolerance(), &[])?;
        Some(ids.into_iter().map(|n| self.lattice.pos(self.lattice.coords(n))).collect())
    }

    /// Whether action `a` from the lattice position `pos` keeps the UAV sphere (plus the
    /// margin) clear of the fixed obstacles and inside the lattice.
    pub fn move_clear_of_fixed(&mut self, pos: Vec3, a: usize) -> bool {
        let c = self.lattice.lattice_of(pos);
        let d = ACTIONS[a];
        let (Some(here), Some(nb)) =
            (self.lattice.id(c), self.lattice.id([c[0] + d[0] as i64, c[1] + d[1] as i64, c[2] + d[2] as i64]))
        else {
            return false;
        };
        self.lattice.edge_free(here, nb, length_in_steps(a) * self.lattice.step, &[])
    }

    /// Nodes in the lattice (its memory is about 20 bytes per node).
    pub fn lattice_nodes(&self) -> usize {
        self.lattice.len()
    }
}

/// A shortest lattice route from the start to the goal of `scenario` around its fixed
/// obstacles, keeping `margin` metres more than the UAV radius from them; `None` when there
/// is none.
pub fn static_route(scenario: &Scenario, margin: f64) -> Option<Vec<Vec3>> {
    let mut a = AStar { margin, ..AStar::new(Replan::WhenBlocked) };
    a.begin(scenario, &scenario.world());
    a.static_route_from(scenario, scenario.start)
}

impl Planner for AStar {
    fn name(&self) -> &str {
        "astar"
    }

    fn begin(&mut self, scenario: &Scenario, world: &World) {
        self.lattice = Lattice::new(scenario, world, self.margin);
        let n = self.lattice.len();
        self.g = vec![0.0; n];
        self.parent = vec![0; n];
        self.stamp = vec![0; n];
        self.generation = 0;
        self.plan.clear();
        self.searches = 0;
    }

    fn decide(&mut self, scenario: &Scenario, world: &World, pos: Vec3) -> usize {
        let c = self.lattice.lattice_of(pos);
        let moving = Self::moving_now(world);
        let Some(here) = self.lattice.id(c) else { return 0 };
        if self.plan.first() == Some(&here) {
            self.plan.remove(0);
        }
        let stale = self.plan.is_empty() || self.replan == Replan::EveryStep || self.plan_blocked(here, &moving);
        if stale {
            self.plan = self.search(here, scenario.goal, scenario.goal_tolerance(), &moving).unwrap_or_default();
        }
        if let Some(&next) = self.plan.first() {
            let n = self.lattice.coords(next);
            let d = [n[0] - c[0], n[1] - c[1], n[2] - c[2]];
            if let Some(a) = ACTIONS.iter().position(|x| [x[0] as i64, x[1] as i64, x[2] as i64] == d) {
                return a;
            }
        }
        // No path with the spheres frozen where they are: head for the goal on any free
        // edge, or any move that stays inside the bounds.
        let step = scenario.step_length();
        let mut mask = in_bounds_mask(world, pos, step);
        let free: [bool; N_ACTIONS] = std::array::from_fn(|a| {
            let d = ACTIONS[a];
            mask[a]
                && self
                    .lattice
                    .id([c[0] + d[0] as i64, c[1] + d[1] as i64, c[2] + d[2] as i64])
                    .is_some_and(|nb| self.lattice.edge_free(here, nb, length_in_steps(a) * step, &moving))
        });
        if free.iter().any(|&f| f) {
            mask = free;
        }
        let cos: [f64; N_ACTIONS] = std::array::from_fn(|a| goal_cosine(a, pos, scenario.goal));
        masked_argmax(&cos, &mask).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::fly;
    use crate::scenario::ObstacleSpec;
    use crate::{Bounds, ObstacleShape};

    #[test]
    fn finds_the_optimal_length_on_an_empty_lattice() {
        // (5, 5, 10) -> (35, 25, 15): offsets (30, 20, 5) steps of 1 m. The flight ends
        // when the goal is within 10/6 m on every axis, so at best at (29, 19, 4):
        // 4 sqrt 3 + 15 sqrt 2 + 10.
        let s = Scenario::new(Bounds::default(), Vec3::new(5.0, 5.0, 10.0), Vec3::new(35.0, 25.0, 15.0), 0.5, vec![]);
        let r = fly(&s, &mut AStar::default());
        let want = 4.0 * 3f64.sqrt() + 15.0 * 2f64.sqrt() + 10.0;
        assert!(r.success);
        assert!((r.path_length_m - want).abs() < 1e-9, "{} vs {want}", r.path_length_m);
        assert_eq!(lattice_distance([29, -19, 4]), want);
    }

    #[test]
    fn goes_around_a_wall_it_knows_about() {
        // A wall across x = 20 from y = 0 to 40, full height; start and goal on the line
        // y = 10 either side of it: the path must pass y > 40.5.
        let wall = ObstacleSpec {
            shape: ObstacleShape::Box { half_extents: [0.5, 20.0, 25.0] },
            center: Vec3::new(20.0, 20.0, 25.0),
            velocity: None,
        };
        let s =
            Scenario::new(Bounds::default(), Vec3::new(10.0, 10.0, 10.0), Vec3::new(30.0, 10.0, 10.0), 0.5, vec![wall]);
        let r = fly(&s, &mut AStar::default());
        assert!(r.success && !r.collided);
        assert!(r.path.iter().any(|p| p.y > 40.5));
        assert!(r.min_clearance_m >= 0.0);
        // Around the end of the wall and back, less the last 2 m.
        assert!(r.path_length_m > 2.0 * 9.5f64.hypot(30.5) - 2.0);
    }
}
