//! Every parser of input from outside the program, each from raw bytes: scenario JSON,
//! config TOML and `--set` entries, checkpoints, policies (safetensors and their JSON
//! sidecar) and Q-tables. These are what the fuzz targets in `fuzz/` call, and what the
//! test that replays their corpus calls: any input may be refused, none may panic, hang or
//! allocate without a bound.

use std::path::Path;

use uav_rl::checkpoint;
use uav_rl::tasks::{Landing, Pendulum};
use uav_rl::trainer::TrainState;

/// A scenario file (`uav plan --scenario FILE`).
pub fn scenario(data: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(data) else { return false };
    uav_planner::Scenario::from_json_str(text).is_ok()
}

/// A resolved `config.toml` (`--resume`, `uav eval`), then each line as a `--set` entry
/// over the pendulum preset (`uav train pendulum --set ...`).
pub fn config(data: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(data) else { return false };
    let file = crate::config::from_resolved_text(text, "config.toml").is_ok();
    let o = crate::config::Overrides { sets: text.lines().map(String::from).collect(), ..Default::default() };
    let sets = crate::config::resolve("pendulum", &o).is_ok();
    file || sets
}

/// A checkpoint file, as the training states of two tasks (a small one and one with the
/// most state).
pub fn checkpoint(data: &[u8]) -> bool {
    let p = Path::new("step.ckpt");
    let a = checkpoint::decode::<TrainState<Pendulum>>(data, p).is_ok();
    let b = checkpoint::decode::<TrainState<Landing>>(data, p).is_ok();
    a || b
}

/// A policy: the input is the length of `policy.json` (u32, little endian), its bytes, then
/// the bytes of `policy.safetensors`. A policy that loads also acts once.
pub fn policy(data: &[u8]) -> bool {
    let Some((len, rest)) = data.split_first_chunk::<4>() else { return false };
    let len = (u32::from_le_bytes(*len) as usize).min(rest.len());
    let (json, weights) = rest.split_at(len);
    match uav_rl::policy::Policy::from_bytes(json, weights, Path::new("policy.json"), Path::new("policy.safetensors")) {
        Ok(mut p) => {
            let obs = vec![0.5f32; p.meta.obs_dim];
            let mut action = vec![0.0f32; p.meta.action_dim];
            p.act(&obs, &mut action);
            true
        }
        Err(_) => false,
    }
}

/// A planner's `qtable.bin`.
pub fn qtable(data: &[u8]) -> bool {
    uav_planner::TrainedPlanner::from_bytes(data, "qtable.bin").is_ok()
}

/// A parser of one kind of input: whether it accepted the bytes.
pub type Parser = fn(&[u8]) -> bool;

/// The parsers by the names of their fuzz targets.
pub const TARGETS: &[(&str, Parser)] =
    &[("scenario", scenario), ("config", config), ("checkpoint", checkpoint), ("policy", policy), ("qtable", qtable)];
