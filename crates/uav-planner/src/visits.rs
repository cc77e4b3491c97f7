//! The lattice positions a flight has visited, and how often: the trace the loop penalty
//! of the learned planners' decision reads ([`crate::qplanner::DecisionConfig`]).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use crate::Vec3;
use crate::actions::ACTIONS;

/// A multiply-rotate hash of the three offsets: the keys are small integers the flight
/// chose, not outside input, and the decision runs every step, so SipHash's resistance to
/// chosen keys buys nothing and costs most of the lookup.
#[derive(Debug, Default, Clone, Copy)]
struct LatticeHasher(u64);

impl Hasher for LatticeHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_i64(&mut self, x: i64) {
        self.write_u64(x as u64);
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// Visit counts of lattice positions `start + step * k`, keyed by the integer offsets `k`.
#[derive(Debug, Clone, Default)]
pub struct Visits {
    counts: HashMap<[i64; 3], u32, BuildHasherDefault<LatticeHasher>>,
}

impl Visits {
    /// Forgets every visit (a new flight).
    pub fn clear(&mut self) {
        self.counts.clear();
    }

    /// The offsets of `pos` on the lattice of `start` and `step`.
    #[inline]
    pub fn cell(pos: Vec3, start: Vec3, step: f64) -> [i64; 3] {
        let k = (pos - start) / step;
        [k.x.round() as i64, k.y.round() as i64, k.z.round() as i64]
    }

    /// Counts one more visit of `cell`.
    #[inline]
    pub fn visit(&mut self, cell: [i64; 3]) {
        *self.counts.entry(cell).or_insert(0) += 1;
    }

    /// Visits so far of the position action `a` leads to from `cell`.
    #[inline]
    pub fn after(&self, cell: [i64; 3], a: usize) -> u32 {
        let m = ACTIONS[a];
        let next = [cell[0] + m[0] as i64, cell[1] + m[1] as i64, cell[2] + m[2] as i64];
        self.counts.get(&next).copied().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visits_are_counted_per_position() {
        let mut v = Visits::default();
        let start = Vec3::new(5.0, 5.0, 10.0);
        let c = Visits::cell(Vec3::new(7.0, 4.0, 10.0), start, 1.0);
        assert_eq!(c, [2, -1, 0]);
        v.visit(c);
        v.visit(c);
        // Action 9 (forward) from one behind lands on it.
        assert_eq!(v.after([1, -1, 0], 9), 2);
        assert_eq!(v.after([1, -1, 0], 10), 0);
        v.clear();
        assert_eq!(v.after([1, -1, 0], 9), 0);
    }
}
