//! End to end: what a user sees when training goes wrong or two processes meet. A
//! diverging training stops with exit 1 and a failed status instead of saving a NaN policy;
//! a policy with non-finite weights is refused; a run directory being written is locked
//! against a second writer; SIGTERM stops a training like Ctrl-C does.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use common::{fails_with, ok, s, status, uav};

fn scratch(name: &str) -> PathBuf {
    common::scratch("robustness_cli", name)
}

#[test]
fn a_diverging_training_fails_instead_of_saving_a_nan_policy() {
    // Prioritized replay too: its NaN TD errors once panicked in the sum tree.
    for buffer in ["uniform", "per"] {
        diverges_with(buffer);
    }
}

fn diverges_with(buffer: &str) {
    let dir = scratch(&format!("diverge-{buffer}"));
    let out = uav(&[
        "train",
        "pendulum",
        "--algo",
        "td3",
        "--buffer",
        buffer,
        "--steps",
        "2000",
        "--set",
        "td3.actor_lr=1e30",
        "--set",
        "td3.critic_lr=1e30",
        "--set",
        "train.learning_starts=100",
        "--set",
        "train.checkpoint_every=50",
        "--quiet",
        "--out",
        s(&dir),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("training diverged at step"), "{stderr}");
    let st = status(&dir);
    assert_eq!(st["status"], "failed", "{st}");
    assert!(st["reason"].as_str().unwrap().contains("diverged"), "{st}");
    // The policy on disk is the last checkpoint's, finite (eval refuses non-finite ones).
    ok(&["eval", s(&dir), "--episodes", "1"]);
    // The checkpoints kept are from before the fault: finite, and resuming reaches it again.
    let step = st["step"].as_u64().unwrap();
    let latest = std::fs::read_to_string(dir.join("checkpoints").join("latest")).unwrap();
    let kept: u64 = latest.trim().trim_start_matches("step_").trim_end_matches(".ckpt").parse().unwrap();
    assert!(kept < step, "checkpoint {kept} is not before the fault at {step}");
    let out = uav(&["train", "--resume", s(&dir), "--quiet"]);
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(!dir.join(".uav-lock").exists());
}

#[test]
fn eval_refuses_a_policy_with_non_finite_weights() {
    let dir = scratch("nan-policy");
    ok(&["train", "pendulum", "--steps", "300", "--set", "train.learning_starts=100", "--quiet", "--out", s(&dir)]);
    // The first float of the tensor data (whichever tensor comes first): after the 8-byte
    // header length and the header.
    let path = dir.join("policy.safetensors");
    let mut bytes = std::fs::read(&path).unwrap();
    let header = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    bytes[8 + header..8 + header + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(&path, bytes).unwrap();
    // The sidecar's digest no longer matches ...
    fails_with(&["eval", s(&dir)], &["policy.safetensors", "does not match"]);
    // ... and with a sidecar that matches the NaN (a diverged training's own policy would
    // have one), the weights themselves are refused.
    let json = dir.join("policy.json");
    let mut meta: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let mut digest: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in &std::fs::read(&path).unwrap() {
        digest = (digest ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    meta["weights_digest"] = format!("fnv1a64:{digest:016x}").into();
    std::fs::write(&json, meta.to_string()).unwrap();
    fails_with(&["eval", s(&dir)], &["policy.safetensors", "[0] is NaN", "not a policy"]);
}

fn spawn_long_training(dir: &Path) -> Child {
    let child = common::spawn(&[
        "train",
        "pendulum",
        "--preset",
        "thesis",
        "--steps",
        "100000000",
        "--set",
        "train.learning_starts=100",
        "--set",
        "train.eval_every=0",
        "--set",
        "train.checkpoint_every=0",
        "--quiet",
        "--out",
        s(dir),
    ]);
    // Running: the lock is taken before the status says so.
    let t0 = Instant::now();
    while !std::fs::read_to_string(dir.join("status.json")).is_ok_and(|s| s.contains("running")) {
        assert!(t0.elapsed() < Duration::from_secs(120), "training did not start");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(500));
    child
}

#[test]
fn a_second_writer_is_refused_and_sigterm_stops_with_a_checkpoint() {
    let dir = scratch("locked");
    let child = spawn_long_training(&dir);
    let pid = child.id().to_string();
    fails_with(&["train", "--resume", s(&dir)], &["in use by process", &pid]);
    fails_with(&["train", "pendulum", "--force", "--out", s(&dir)], &["in use by process", &pid]);
    assert!(dir.join("metrics.csv").is_file(), "the refused --force left the directory alone");
    Command::new("kill").args(["-TERM", &pid]).status().unwrap();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("--resume"), "{stderr}");
    assert_eq!(status(&dir)["status"], "interrupted");
    assert!(dir.join("checkpoints").join("latest").is_file());
    assert!(!dir.join(".uav-lock").exists(), "the lock goes with the process");
}

#[test]
fn a_lock_left_by_a_killed_process_does_not_block() {
    let dir = scratch("killed");
    let mut child = spawn_long_training(&dir);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(dir.join(".uav-lock").exists(), "kill -9 leaves the file");
    // The operating system released the lock with the process: the directory can be
    // trained into again.
    ok(&["train", "pendulum", "--steps", "300", "--set", "train.learning_starts=100", "--force", "--quiet", "--out", s(&dir)]);
    assert_eq!(status(&dir)["status"], "complete");
}

#[test]
fn sizes_a_user_sets_are_bounded_before_anything_is_allocated() {
    let out = scratch("sizes");
    let o = s(&out);
    fails_with(&["train", "pendulum", "--set", "train.batch_size=100000000", "--out", o], &["train.batch_size", "1..=65536"]);
    fails_with(
        &["train", "pendulum", "--set", "train.buffer_size=100000000000", "--buffer", "per", "--out", o],
        &["train.buffer_size", "1..=50000000"],
    );
    fails_with(
        &["train", "pendulum", "--set", "train.eval_episodes=4294967295", "--out", o],
        &["train.eval_episodes", "1..=100000"],
    );
    let deep = format!("td3.actor_hidden=[{}]", vec!["4096"; 60].join(","));
    fails_with(&["train", "pendulum", "--set", &deep, "--out", o], &["td3.actor_hidden", "at most 16"]);
    fails_with(
        &["train", "pendulum", "--set", "td3.critic_hidden=[4096,4096,4096,4096,4096,4096]", "--out", o],
        &["td3.critic_hidden", "16,777,216 weights"],
    );
    fails_with(&["train", "pendulum", "--seed", "18446744073709551615", "--out", o], &["--seed", "9223372036854775807"]);
    fails_with(&["train", "pendulum", "--steps", "9223372036854775808", "--out", o], &["--steps", "9223372036854775807"]);
}
