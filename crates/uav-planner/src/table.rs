//! The Q-tables of the planners.
//!
//! The state space has [`N_STATES`] = 3.2 million keys, of which training visits a small
//! part, so both tables keep a dense `u32` index from key to row and store only the rows
//! that were written. A lookup is two array reads with no hashing, fast enough for the
//! planners' per-step sum over 20 obstacles, and iteration is in key order, so saving is
//! reproducible.
//!
//! Training writes an [`IndexedTable`] of `f64` through `uav-rl`'s [`QTable`] trait; the
//! planners fly a [`PolicyTable`] of `f32`, half the memory and the file format, converted
//! once after training so that a saved and re-loaded planner flies exactly like the one
//! that was trained.

use uav_rl::algo::QTable;

use crate::actions::N_ACTIONS;
use crate::error::{PlannerError, Result};
use crate::sensor::{N_STATES, StateParts};

const ABSENT: u32 = u32::MAX;
/// The file form with a digest (written); [`MAGIC_V1`] files, without one, still load.
const MAGIC: &[u8; 8] = b"UAVQTAB2";
const MAGIC_V1: &[u8; 8] = b"UAVQTAB1";

/// A training table: dense index, `f64` rows created on first write.
#[derive(Debug, Clone)]
pub struct IndexedTable {
    index: Vec<u32>,
    keys: Vec<u32>,
    values: Vec<f64>,
    initial: f64,
    prior: bool,
}

impl Default for IndexedTable {
    fn default() -> Self {
        Self::new(0.0, false)
    }
}

impl IndexedTable {
    /// An empty table whose values all read as `initial`. With `prior`, a state with an
    /// obstacle that has no row yet reads as (and starts from) the row of the obstacle-free
    /// state with the same destination cube, when that one exists.
    pub fn new(initial: f64, prior: bool) -> Self {
        Self { index: vec![ABSENT; N_STATES], keys: Vec::new(), values: Vec::new(), initial, prior }
    }

    /// The row a state without one starts from.
    fn start_row(&self, key: u32, row: &mut [f64]) {
        if self.prior {
            let p = StateParts::from_key(key);
            if p.obstacle != 0 {
                let empty = StateParts { obstacle: 0, heading: 0, destination: p.destination }.key();
                if let Some(r) = self.row(empty) {
                    row.copy_from_slice(r);
                    return;
                }
            }
        }
        row.fill(self.initial);
    }

    /// The number of stored rows.
    pub fn n_rows(&self) -> usize {
        self.keys.len()
    }

    /// The row of `key`, if stored.
    pub fn row(&self, key: u32) -> Option<&[f64]> {
        match self.index[key as usize] {
            ABSENT => None,
            r => Some(&self.values[r as usize * N_ACTIONS..(r as usize + 1) * N_ACTIONS]),
        }
    }

    /// The table in `f32` for flying. An action never tried in a state still holds the
    /// initial value; with an optimistic initial value it would be the one flown, so it
    /// takes the lowest value of the tried actions of its row instead.
    pub fn to_policy(&self) -> PolicyTable {
        let mut order: Vec<usize> = (0..self.keys.len()).collect();
        order.sort_unstable_by_key(|&r| self.keys[r]);
        let mut p = PolicyTable::with_capacity(order.len());
        for r in order {
            let src = &self.values[r * N_ACTIONS..(r + 1) * N_ACTIONS];
            let tried = src.iter().copied().filter(|&v| v != self.initial);
            let floor = tried.fold(f64::INFINITY, f64::min);
            let floor = if floor.is_finite() { floor } else { self.initial };
            let row: [f32; N_ACTIONS] =
                std::array::from_fn(|a| if src[a] == self.initial { floor } else { src[a] } as f32);
            p.push(self.keys[r], &row);
        }
        p
    }
}

impl QTable for IndexedTable {
    fn n_actions(&self) -> usize {
        N_ACTIONS
    }

    fn read(&self, state: u64, row: &mut [f64]) {
        match self.row(state as u32) {
            Some(r) => row.copy_from_slice(r),
            None => self.start_row(state as u32, row),
        }
    }

    fn row_mut(&mut self, state: u64) -> &mut [f64] {
        let k = state as usize;
        if self.index[k] == ABSENT {
            let mut start = [0.0; N_ACTIONS];
            self.start_row(state as u32, &mut start);
            self.index[k] = self.keys.len() as u32;
            self.keys.push(state as u32);
            self.values.extend_from_slice(&start);
        }
        let r = self.index[k] as usize;
        &mut self.values[r * N_ACTIONS..(r + 1) * N_ACTIONS]
    }
}

/// A flying table: dense index, `f32` rows in key order.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyTable {
    index: Vec<u32>,
    keys: Vec<u32>,
    values: Vec<f32>,
}

impl PolicyTable {
    fn with_capacity(rows: usize) -> Self {
        Self {
            index: vec![ABSENT; N_STATES],
            keys: Vec::with_capacity(rows),
            values: Vec::with_capacity(rows * N_ACTIONS),
        }
    }

    fn push(&mut self, key: u32, row: &[f32; N_ACTIONS]) {
        self.index[key as usize] = self.keys.len() as u32;
        self.keys.push(key);
        self.values.extend_from_slice(row);
    }

    /// The number of stored rows.
    pub fn n_rows(&self) -> usize {
        self.keys.len()
    }

    /// The stored keys, ascending.
    pub fn keys(&self) -> &[u32] {
        &self.keys
    }

    /// Adds the row of `key` (zeros when absent) to `total`.
    #[inline]
    pub fn add_row(&self, key: u32, total: &mut [f32; N_ACTIONS]) {
        let r = self.index[key as usize];
        if r != ABSENT {
            let row = &self.values[r as usize * N_ACTIONS..(r as usize + 1) * N_ACTIONS];
            for (t, &q) in total.iter_mut().zip(row) {
                *t += q;
            }
        }
    }

    /// The row of `key`, if stored.
    pub fn row(&self, key: u32) -> Option<&[f32]> {
        match self.index[key as usize] {
            ABSENT => None,
            r => Some(&self.values[r as usize * N_ACTIONS..(r as usize + 1) * N_ACTIONS]),
        }
    }

    /// Bytes the table holds in memory: the dense index plus keys and rows.
    pub fn memory_bytes(&self) -> usize {
        self.index.len() * 4 + self.keys.len() * 4 + self.values.len() * 4
    }

    /// The compact file form: the magic `UAVQTAB2`, the header's length (u32) and the
    /// header, the number of actions and of rows (u32 each), then per row in key order its
    /// key (u32) and its values (f32), and last the FNV-1a 64 digest (u64) of every byte
    /// before it; all little-endian. Files of the first form (`UAVQTAB1`) are the same
    /// without the digest.
    pub fn to_bytes(&self, header: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(28 + header.len() + self.keys.len() * (4 + 4 * N_ACTIONS));
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(header);
        out.extend_from_slice(&(N_ACTIONS as u32).to_le_bytes());
        out.extend_from_slice(&(self.keys.len() as u32).to_le_bytes());
        for (r, &k) in self.keys.iter().enumerate() {
            out.extend_from_slice(&k.to_le_bytes());
            for &v in &self.values[r * N_ACTIONS..(r + 1) * N_ACTIONS] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        let digest = uav_dynamics::digest::Digest::of_bytes(&out);
        out.extend_from_slice(&digest.to_le_bytes());
        out
    }

    /// Reads [`PolicyTable::to_bytes`]; returns the table and the header. `name` is used in
    /// error messages.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<(Self, Vec<u8>)> {
        let bad = |m: &str| PlannerError::BadFile { path: name.to_string(), message: m.to_string() };
        let bytes = match bytes.get(..8) {
            Some(m) if m == MAGIC => {
                let Some(split) = bytes.len().checked_sub(8).filter(|&n| n >= 8) else {
                    return Err(bad("truncated Q-table file"));
                };
                let (body, tail) = bytes.split_at(split);
                let want = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
                if uav_dynamics::digest::Digest::of_bytes(body) != want {
                    return Err(bad("corrupt Q-table file: digest mismatch (truncated or altered)"));
                }
                body
            }
            Some(m) if m == MAGIC_V1 => bytes,
            _ => return Err(bad("not a Q-table file (bad magic)")),
        };
        let mut at = 8usize;
        let mut take = |n: usize| -> Result<&[u8]> {
            let s = bytes.get(at..at + n).ok_or_else(|| bad("truncated Q-table file"))?;
            at += n;
            Ok(s)
        };
        let u32_at = |s: &[u8]| u32::from_le_bytes(s.try_into().expect("4 bytes"));
        let hlen = u32_at(take(4)?) as usize;
        let header = take(hlen)?.to_vec();
        if u32_at(take(4)?) as usize != N_ACTIONS {
            return Err(bad("the table has a different number of actions"));
        }
        let n = u32_at(take(4)?) as usize;
        let mut t = Self::with_capacity(n.min(N_STATES));
        let mut last = None;
        for _ in 0..n {
            let k = u32_at(take(4)?);
            if k as usize >= N_STATES || last.is_some_and(|l| k <= l) {
                return Err(bad("state keys out of range or not ascending"));
            }
            last = Some(k);
            let raw = take(4 * N_ACTIONS)?;
            let row: [f32; N_ACTIONS] =
                std::array::from_fn(|a| f32::from_le_bytes(raw[4 * a..4 * a + 4].try_into().expect("4 bytes")));
            if let Some(a) = row.iter().position(|v| !v.is_finite()) {
                return Err(bad(&format!(
                    "state {k}, action {a}: the value is {} (a Q-table's values are finite)",
                    row[a]
                )));
            }
            t.push(k, &row);
        }
        if at != bytes.len() {
            return Err(bad("trailing bytes after the Q-table"));
        }
        Ok((t, header))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_store_written_rows_and_round_trip_through_bytes() {
        let mut t = IndexedTable::new(0.0, false);
        t.row_mut(900)[3] = 2.5;
        t.row_mut(7)[25] = -1.0;
        let mut row = [1.0; N_ACTIONS];
        t.read(5, &mut row);
        assert_eq!(row, [0.0; N_ACTIONS]);
        assert_eq!(t.n_rows(), 2);
        let p = t.to_policy();
        assert_eq!(p.keys(), [7, 900]);
        let bytes = p.to_bytes(b"hdr");
        assert_eq!(bytes.len(), 8 + 4 + 3 + 8 + 2 * (4 + 4 * N_ACTIONS) + 8);
        let (q, h) = PolicyTable::from_bytes(&bytes, "t").unwrap();
        assert_eq!((q, h.as_slice()), (p.clone(), &b"hdr"[..]));
        let mut total = [0.0f32; N_ACTIONS];
        p.add_row(900, &mut total);
        p.add_row(900, &mut total);
        p.add_row(11, &mut total);
        assert_eq!(total[3], 5.0);
        assert!(PolicyTable::from_bytes(&bytes[..bytes.len() - 1], "t").is_err());
    }

    #[test]
    fn altered_truncated_and_non_finite_tables_are_refused_and_old_files_load() {
        let mut t = IndexedTable::new(0.0, false);
        t.row_mut(42)[1] = 1.5;
        let p = t.to_policy();
        let bytes = p.to_bytes(b"{}");
        let mut flipped = bytes.clone();
        flipped[30] ^= 1;
        let e = PolicyTable::from_bytes(&flipped, "q.bin").unwrap_err().to_string();
        assert!(e.contains("q.bin") && e.contains("digest mismatch"), "{e}");
        for n in [0, 7, 8, 15, 16, bytes.len() - 8] {
            assert!(PolicyTable::from_bytes(&bytes[..n], "q.bin").is_err(), "{n} bytes");
        }
        // The first form: no digest.
        let mut v1 = bytes[..bytes.len() - 8].to_vec();
        v1[..8].copy_from_slice(MAGIC_V1);
        assert_eq!(PolicyTable::from_bytes(&v1, "q.bin").unwrap().0, p);
        // A NaN value, with a digest that matches it.
        let at = v1.len() - 4 * N_ACTIONS;
        v1[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
        let e = PolicyTable::from_bytes(&v1, "q.bin").unwrap_err().to_string();
        assert!(e.contains("state 42, action 0") && e.contains("NaN"), "{e}");
        let mut v2 = v1.clone();
        v2[..8].copy_from_slice(MAGIC);
        let d = uav_dynamics::digest::Digest::of_bytes(&v2);
        v2.extend_from_slice(&d.to_le_bytes());
        assert!(PolicyTable::from_bytes(&v2, "q.bin").unwrap_err().to_string().contains("NaN"));
    }
}
