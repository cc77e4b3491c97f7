//! A small, portable digest of floating-point trajectories, for golden determinism tests,
//! and of files (checkpoints, policies, Q-tables), for their integrity checks.
//!
//! FNV-1a over the little-endian bit patterns of every `f64` (or over the bytes): any
//! change of a single bit in any state of any step changes the digest, and the result does
//! not depend on the platform or on hash-map seeds. It guards against truncation and
//! accidental corruption, not against someone forging a file.

/// An FNV-1a 64-bit hasher over `f64` bit patterns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Digest(u64);

impl Default for Digest {
    fn default() -> Self {
        Self::new()
    }
}

impl Digest {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// An empty digest.
    pub const fn new() -> Self {
        Self(Self::OFFSET)
    }

    /// Feeds one value.
    #[inline]
    pub fn push(&mut self, v: f64) {
        for byte in v.to_bits().to_le_bytes() {
            self.0 ^= u64::from(byte);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    /// Feeds raw bytes.
    #[inline]
    pub fn push_bytes(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            self.0 ^= u64::from(byte);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
    }

    /// The digest of `bytes` (a file's contents).
    pub fn of_bytes(bytes: &[u8]) -> u64 {
        let mut d = Self::new();
        d.push_bytes(bytes);
        d.value()
    }

    /// The digest of `bytes` as the files that carry one write it: `fnv1a64:` and 16
    /// lower-case hex digits (a policy's `weights_digest`, a checkpoint's `config_digest`).
    pub fn tagged_hex(bytes: &[u8]) -> String {
        format!("fnv1a64:{:016x}", Self::of_bytes(bytes))
    }

    /// Feeds every value of a slice (a state vector's `as_slice()`).
    #[inline]
    pub fn push_all(&mut self, values: &[f64]) {
        for &v in values {
            self.push(v);
        }
    }

    /// The digest so far.
    pub const fn value(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_reference_fnv1a() {
        // FNV-1a of the eight bytes of 1.0f64 (0x3ff0000000000000, little endian).
        let mut d = Digest::new();
        d.push(1.0);
        let mut h: u64 = 0xcbf29ce484222325;
        for b in [0u8, 0, 0, 0, 0, 0, 0xf0, 0x3f] {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
        assert_eq!(d.value(), h);
    }

    #[test]
    fn bytes_and_values_agree() {
        let mut d = Digest::new();
        d.push(1.0);
        assert_eq!(Digest::of_bytes(&1.0f64.to_le_bytes()), d.value());
        assert_eq!(Digest::of_bytes(b""), 0xcbf29ce484222325);
        assert_eq!(Digest::tagged_hex(b""), "fnv1a64:cbf29ce484222325");
    }

    #[test]
    fn one_bit_changes_the_digest() {
        let mut a = Digest::new();
        let mut b = Digest::new();
        a.push(0.1);
        b.push(f64::from_bits(0.1f64.to_bits() ^ 1));
        assert_ne!(a.value(), b.value());
    }
}
