//! Checkpoint files: the whole training state in one file, written atomically.
//!
//! Layout: the 8-byte magic `UAVCKPT1`, the payload length (u64 little endian), the
//! FNV-1a 64 digest of the payload (u64 little endian), then the payload, which is the
//! state in the `postcard` serde format. A truncated or altered file fails the length or
//! digest check and is reported as corrupt rather than half-loaded.

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::{Result, RlError};
use crate::policy::write_atomic;

const MAGIC: &[u8; 8] = b"UAVCKPT1";

fn fnv1a(bytes: &[u8]) -> u64 {
    uav_dynamics::digest::Digest::of_bytes(bytes)
}

/// The bytes of a checkpoint of `state`.
pub fn encode<T: Serialize>(state: &T) -> Result<Vec<u8>> {
    let payload = postcard::to_allocvec(state).map_err(|e| RlError::Internal(format!("checkpoint encoding: {e}")))?;
    let mut out = Vec::with_capacity(payload.len() + 24);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&fnv1a(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    Ok(out)
}

/// Decodes checkpoint bytes read from `path` (named in errors).
pub fn decode<T: DeserializeOwned>(bytes: &[u8], path: &Path) -> Result<T> {
    let bad =
        |m: &str| RlError::BadFile { path: path.display().to_string(), message: format!("corrupt checkpoint: {m}") };
    if bytes.len() < 24 || &bytes[..8] != MAGIC {
        return Err(bad("not a uav checkpoint (missing the UAVCKPT1 header)"));
    }
    let len = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes")) as usize;
    let digest = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
    let payload = &bytes[24..];
    if payload.len() != len {
        return Err(bad(&format!("{} payload bytes, header says {len} (truncated?)", payload.len())));
    }
    if fnv1a(payload) != digest {
        return Err(bad("digest mismatch"));
    }
    postcard::from_bytes(payload).map_err(|e| bad(&format!("cannot decode the state ({e})")))
}

/// Writes a checkpoint of `state` to `path` atomically.
pub fn save<T: Serialize>(path: &Path, state: &T) -> Result<()> {
    write_atomic(path, &encode(state)?)
}

/// Reads the checkpoint at `path`.
pub fn load<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let bytes = std::fs::read(path).map_err(|e| RlError::Io {
        path: path.display().to_string(),
        message: format!("cannot read checkpoint: {e}"),
    })?;
    decode(&bytes, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_corruption() {
        let state = (vec![1.5f32, -2.0, f32::MIN_POSITIVE], 42u64, "x".to_string());
        let bytes = encode(&state).unwrap();
        let p = Path::new("mem.ckpt");
        let back: (Vec<f32>, u64, String) = decode(&bytes, p).unwrap();
        assert_eq!(back, state);
        let mut flipped = bytes.clone();
        let last = flipped.len() - 1;
        flipped[last] ^= 1;
        let err = decode::<(Vec<f32>, u64, String)>(&flipped, p).unwrap_err().to_string();
        assert!(err.contains("mem.ckpt") && err.contains("digest"), "{err}");
        let err = decode::<(Vec<f32>, u64, String)>(&bytes[..bytes.len() - 3], p).unwrap_err().to_string();
        assert!(err.contains("truncated"), "{err}");
        assert!(decode::<u64>(b"hello world, not a checkpoint", p).is_err());
    }
}
