//! The lattice positions a flight has visited, and how often: the trace the loop penalty
//! of the learned planners' decision reads ([`crate::qplanner::DecisionConfig`]).
//!
//! The UAV never leaves the bounds, so its positions are the nodes of the lattice
//! `start + step * k` inside them (the A* baseline's lattice, at most
//! [`crate::scenario::MAX_LATTICE_NODES`] nodes): one byte per node, indexed directly. A
//! lookup is an index and a load; the decision makes 26 of them every step.

use crate::actions::ACTIONS;
use crate::{Scenario, Vec3};

/// Visit counts (saturating at 255) of the lattice nodes of one flight.
#[derive(Debug, Clone, Default)]
pub struct Visits {
    start: Vec3,
    step: f64,
    lo: [i64; 3],
    n: [i64; 3],
    counts: Vec<u8>,
}

impl Visits {
    /// Forgets every visit and sizes the grid for a flight of `scenario`.
    pub fn reset(&mut self, scenario: &Scenario) {
        self.start = scenario.start;
        self.step = scenario.step_length();
        (self.lo, self.n) = crate::astar::lattice_range(scenario, self.step);
        self.counts.clear();
        // Bounded by the scenario's validation (MAX_LATTICE_NODES).
        self.counts.resize((self.n[0] * self.n[1] * self.n[2]) as usize, 0);
    }

    /// The integer offsets of `pos` on the lattice.
    #[inline]
    pub fn cell(&self, pos: Vec3) -> [i64; 3] {
        let k = (pos - self.start) / self.step;
        [k.x.round() as i64, k.y.round() as i64, k.z.round() as i64]
    }

    #[inline]
    fn index(&self, c: [i64; 3]) -> Option<usize> {
        let l: [i64; 3] = std::array::from_fn(|i| c[i] - self.lo[i]);
        ((0..3).all(|i| l[i] >= 0 && l[i] < self.n[i])).then(|| ((l[0] * self.n[1] + l[1]) * self.n[2] + l[2]) as usize)
    }

    /// Counts one more visit of `cell`.
    #[inline]
    pub fn visit(&mut self, cell: [i64; 3]) {
        if let Some(i) = self.index(cell) {
            self.counts[i] = self.counts[i].saturating_add(1);
        }
    }

    /// Counts a visit of `pos` and takes `penalty` per earlier visit of its target position
    /// off each move's score: the loop penalty of the learned planners' decision.
    pub fn penalise(&mut self, pos: Vec3, penalty: f64, score: &mut [f64; crate::actions::N_ACTIONS]) {
        let here = self.cell(pos);
        self.visit(here);
        for (a, v) in score.iter_mut().enumerate() {
            *v -= penalty * f64::from(self.after(here, a));
        }
    }

    /// Visits so far of the position action `a` leads to from `cell` (0 outside the bounds).
    #[inline]
    pub fn after(&self, cell: [i64; 3], a: usize) -> u32 {
        let m = ACTIONS[a];
        let next = [cell[0] + m[0] as i64, cell[1] + m[1] as i64, cell[2] + m[2] as i64];
        self.index(next).map_or(0, |i| u32::from(self.counts[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Bounds;

    #[test]
    fn visits_are_counted_per_position() {
        let s = Scenario::new(Bounds::default(), Vec3::new(5.0, 5.0, 10.0), Vec3::new(90.0, 90.0, 40.0), 0.5, vec![]);
        let mut v = Visits::default();
        v.reset(&s);
        let c = v.cell(Vec3::new(7.0, 4.0, 10.0));
        assert_eq!(c, [2, -1, 0]);
        v.visit(c);
        v.visit(c);
        // Action 9 (forward) from one behind lands on it.
        assert_eq!(v.after([1, -1, 0], 9), 2);
        assert_eq!(v.after([1, -1, 0], 10), 0);
        // Outside the bounds nothing is counted.
        v.visit([-10, 0, 0]);
        assert_eq!(v.after([-11, 0, 0], 9), 0);
        v.reset(&s);
        assert_eq!(v.after([1, -1, 0], 9), 0);
    }
}
