//! A sum tree and a min tree over the same leaves, for proportional prioritized sampling.
//!
//! Both trees live in flat arrays of `2 * width` nodes, `width` the smallest power of two
//! holding all leaves; node 1 is the root, node `k` has children `2k` and `2k + 1`, and
//! leaf `i` is node `width + i`.
//!
//! Priorities are `f64`. In `f32` the root of a tree over a million priorities carries a
//! rounding error of about 1e-6 of the total, as large as a typical leaf's share, so a
//! leaf's interval could shift by its own width; in `f64` the error is about 1e-15 of the
//! total. Every parent is recomputed from its two children on each update (never by adding a
//! difference), so no drift builds up over millions of updates and the whole tree is a pure
//! function of its leaves: the same leaves give the same tree, bit for bit.

use serde::{Deserialize, Serialize};

/// The min tree's value for a leaf that holds nothing. A finite sentinel rather than
/// infinity, so that every checkpoint format (JSON included) can store the tree.
const EMPTY_MIN: f64 = f64::MAX;

/// A sum tree and a min tree over `len` non-negative priorities, all zero at first.
///
/// A leaf with priority zero is absent: it is never found by [`SumTree::find_prefix`] and
/// does not count in [`SumTree::min`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SumTree {
    len: usize,
    width: usize,
    sum: Vec<f64>,
    min: Vec<f64>,
}

impl SumTree {
    /// A tree over `len` leaves, all with priority zero.
    pub fn new(len: usize) -> Self {
        assert!(len > 0, "a sum tree needs at least one leaf");
        let width = len.next_power_of_two();
        Self { len, width, sum: vec![0.0; 2 * width], min: vec![EMPTY_MIN; 2 * width] }
    }

    /// Number of leaves.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the tree has no leaves (never: a tree has at least one).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Sets leaf `i` to priority `p` (finite, `>= 0`; zero removes the leaf from sampling).
    pub fn update(&mut self, i: usize, p: f64) {
        self.set_leaf(i, p);
        let mut k = self.width + i;
        while k > 1 {
            k /= 2;
            self.refresh(k);
        }
    }

    /// Recomputes node `k` from its two children.
    #[inline]
    fn refresh(&mut self, k: usize) {
        self.sum[k] = self.sum[2 * k] + self.sum[2 * k + 1];
        self.min[k] = self.min[2 * k].min(self.min[2 * k + 1]);
    }

    /// One level of a prefix search: from node `k`, the child whose interval holds `mass`
    /// (taking the left child's sum off `mass` when it steps right).
    #[inline]
    fn descend(&self, k: usize, mass: &mut f64) -> usize {
        let (left, right) = (self.sum[2 * k], self.sum[2 * k + 1]);
        if left > 0.0 && (*mass < left || right <= 0.0) {
            2 * k
        } else {
            *mass -= left;
            2 * k + 1
        }
    }

    /// Sets leaf `i` to priority `p` (as [`SumTree::update`]) without recomputing its
    /// ancestors: the tree is inconsistent until [`SumTree::propagate`] is given `i`.
    pub fn set_leaf(&mut self, i: usize, p: f64) {
        assert!(i < self.len, "leaf {i} out of range for a sum tree of {} leaves", self.len);
        assert!((0.0..EMPTY_MIN).contains(&p), "a priority must be finite and >= 0, got {p}");
        let k = self.width + i;
        self.sum[k] = p;
        self.min[k] = if p > 0.0 { p } else { EMPTY_MIN };
    }

    /// Recomputes the ancestors of the leaves `leaves` set by [`SumTree::set_leaf`], a level
    /// at a time for all of them. `scratch` is working memory.
    ///
    /// The tree afterwards is the one [`SumTree::update`] of each leaf in turn gives, bit for
    /// bit: a parent is a pure function of its two children, and every level is done after
    /// the one below it. A batch's leaves lie far apart in a large tree, so each level's
    /// reads miss the cache; taking them level by level lets those misses overlap instead of
    /// queueing one path behind the other.
    pub fn propagate(&mut self, leaves: &[usize], scratch: &mut Vec<usize>) {
        scratch.clear();
        scratch.extend(leaves.iter().map(|&i| {
            assert!(i < self.len, "leaf {i} out of range for a sum tree of {} leaves", self.len);
            self.width + i
        }));
        // Every leaf sits at the same depth, so all the paths reach the root together.
        let mut level = self.width;
        while level > 1 {
            level /= 2;
            for k in scratch.iter_mut() {
                *k /= 2;
                self.refresh(*k);
            }
        }
    }

    /// The priority of leaf `i`.
    pub fn get(&self, i: usize) -> f64 {
        assert!(i < self.len, "leaf {i} out of range for a sum tree of {} leaves", self.len);
        self.sum[self.width + i]
    }

    /// The sum of all priorities.
    pub fn total(&self) -> f64 {
        self.sum[1]
    }

    /// The smallest positive priority, `None` when every leaf is zero.
    pub fn min(&self) -> Option<f64> {
        (self.min[1] < EMPTY_MIN).then_some(self.min[1])
    }

    /// The leaf `i` whose cumulative interval `[sum of p_j for j < i, ... + p_i)` holds
    /// `mass`, for `mass` in `[0, total)`.
    ///
    /// Rounding can put a mass drawn from `[0, total)` on or past the end of the last
    /// interval, and a parent's sum can differ from the sum of its leaves in the last bit.
    /// The search therefore never steps into a subtree whose sum is zero: a mass below zero
    /// finds the first positive leaf, a mass at or above the total finds the last positive
    /// leaf, and the result is always a leaf `< len` with a positive priority.
    pub fn find_prefix(&self, mass: f64) -> usize {
        assert!(self.total() > 0.0, "cannot search a sum tree whose priorities are all zero");
        assert!(!mass.is_nan(), "the mass searched for must be a number");
        let mut mass = mass.max(0.0);
        let mut k = 1;
        while k < self.width {
            k = self.descend(k, &mut mass);
        }
        k - self.width
    }

    /// [`SumTree::find_prefix`] of each of `masses`, in order, into `out` (cleared first).
    ///
    /// The searches step down the tree together, a level at a time, so that their reads,
    /// which miss the cache in a large tree, overlap; each search takes the same steps as
    /// [`SumTree::find_prefix`] and finds the same leaf. `masses` is
    /// used as working memory.
    pub fn find_prefixes(&self, masses: &mut [f64], out: &mut Vec<usize>) {
        assert!(self.total() > 0.0, "cannot search a sum tree whose priorities are all zero");
        assert!(masses.iter().all(|m| !m.is_nan()), "the masses searched for must be numbers");
        out.clear();
        out.resize(masses.len(), 1);
        masses.iter_mut().for_each(|m| *m = m.max(0.0));
        let mut level = 1;
        while level < self.width {
            for (k, mass) in out.iter_mut().zip(masses.iter_mut()) {
                *k = self.descend(*k, mass);
            }
            level *= 2;
        }
        out.iter_mut().for_each(|k| *k -= self.width);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_and_minima_follow_updates() {
        let mut t = SumTree::new(5);
        assert_eq!(t.total(), 0.0);
        assert_eq!(t.min(), None);
        for (i, p) in [3.0, 1.0, 4.0, 1.5, 9.0].into_iter().enumerate() {
            t.update(i, p);
        }
        assert_eq!(t.total(), 18.5);
        assert_eq!(t.min(), Some(1.0));
        t.update(1, 0.0);
        assert_eq!(t.total(), 17.5);
        assert_eq!(t.min(), Some(1.5));
        assert_eq!(t.get(4), 9.0);
    }

    #[test]
    fn prefix_search_at_the_boundaries() {
        let mut t = SumTree::new(6);
        // Leaves 0 and 5 are zero; 6 and 7 are padding.
        for (i, p) in [0.0, 1.0, 2.0, 0.0, 3.0, 0.0].into_iter().enumerate() {
            t.update(i, p);
        }
        assert_eq!(t.find_prefix(-1.0), 1);
        assert_eq!(t.find_prefix(0.0), 1);
        assert_eq!(t.find_prefix(0.999), 1);
        assert_eq!(t.find_prefix(1.0), 2);
        assert_eq!(t.find_prefix(2.999), 2);
        assert_eq!(t.find_prefix(3.0), 4);
        assert_eq!(t.find_prefix(6.0), 4);
        assert_eq!(t.find_prefix(1e300), 4);
        assert_eq!(t.find_prefix(f64::INFINITY), 4);
    }

    #[test]
    fn batched_search_and_propagation_match_one_at_a_time() {
        let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        for len in [1, 2, 5, 64, 1000, 4097] {
            let (mut one, mut many) = (SumTree::new(len), SumTree::new(len));
            let mut scratch = Vec::new();
            for round in 0..20 {
                // A batch with repeats and zeros, as sampled slots and retired ones give.
                let leaves: Vec<(usize, f64)> = (0..64)
                    .map(|j| {
                        let i = ((next() * len as f64) as usize).min(len - 1);
                        let p = if (j + round) % 7 == 0 { 0.0 } else { next() * 10.0 };
                        (i, p)
                    })
                    .collect();
                for &(i, p) in &leaves {
                    one.update(i, p);
                    many.set_leaf(i, p);
                }
                let idx: Vec<usize> = leaves.iter().map(|l| l.0).collect();
                many.propagate(&idx, &mut scratch);
                assert_eq!(one, many, "len {len}, round {round}");
                if one.total() > 0.0 {
                    let t = one.total();
                    let mut masses: Vec<f64> = (0..64).map(|_| (next() * 1.2 - 0.1) * t).collect();
                    masses.push(t);
                    masses.push(f64::INFINITY);
                    let expected: Vec<usize> = masses.iter().map(|&m| one.find_prefix(m)).collect();
                    let mut found = Vec::new();
                    many.find_prefixes(&mut masses, &mut found);
                    assert_eq!(found, expected, "len {len}, round {round}");
                }
            }
        }
    }

    #[test]
    fn a_single_leaf_is_always_found() {
        let mut t = SumTree::new(1);
        t.update(0, 0.25);
        assert_eq!(t.find_prefix(0.0), 0);
        assert_eq!(t.find_prefix(0.25), 0);
    }
}
