//! End to end: `uav train`, `uav train --resume` and `uav eval`, run as processes.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use common::{fails_with, ok};

fn scratch(name: &str) -> PathBuf {
    common::scratch("train_cli", name)
}

/// A tiny budget: the thesis preset (3 x 32, batch 20) for 1,200 steps, 6 episodes.
const TINY: &[&str] = &[
    "--preset",
    "thesis",
    "--steps",
    "1200",
    "--set",
    "train.checkpoint_every=400",
    "--set",
    "train.eval_every=600",
    "--set",
    "train.eval_episodes=2",
    "--quiet",
];

fn train_tiny(dir: &Path, algo: &str, seed: &str) {
    let mut args = vec!["train", "pendulum", "--algo", algo, "--seed", seed, "--out", dir.to_str().unwrap()];
    args.extend_from_slice(TINY);
    ok(&args);
}

fn policy_bytes(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("policy.safetensors")).unwrap()
}

#[test]
fn a_run_directory_has_everything_and_eval_reads_it() {
    let dir = scratch("full");
    train_tiny(&dir, "td3", "1");
    for f in ["config.toml", "metrics.csv", "evaluations.csv", "policy.safetensors", "policy.json", "status.json"] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let status = std::fs::read_to_string(dir.join("status.json")).unwrap();
    assert!(status.contains("\"complete\""), "{status}");
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    // 1,200 steps of 200-step episodes: six rows under the header.
    assert_eq!(metrics.lines().count(), 7, "{metrics}");
    assert!(metrics.starts_with("episode,step,return,length,terminated"));
    let evals = std::fs::read_to_string(dir.join("evaluations.csv")).unwrap();
    assert_eq!(evals.lines().count(), 3, "{evals}");
    let json = ok(&["eval", dir.to_str().unwrap(), "--episodes", "3", "--seed", "5", "--json"]);
    let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    assert_eq!(v["episodes"], 3);
    let mean = v["mean_return"].as_f64().unwrap();
    let returns: Vec<f64> = v["returns"].as_array().unwrap().iter().map(|r| r.as_f64().unwrap()).collect();
    assert!((mean - returns.iter().sum::<f64>() / 3.0).abs() < 1e-9);
    assert!(mean < 0.0 && mean > -2000.0, "Pendulum returns lie in about [-1900, 0]: {mean}");
    assert!(v["std_return"].as_f64().unwrap() >= 0.0);
    // The resolved config is a config file the command accepts again.
    let again = scratch("again");
    ok(&[
        "train",
        "pendulum",
        "--config",
        dir.join("config.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(policy_bytes(&dir), policy_bytes(&again));
}

#[test]
fn an_episode_budget_ends_the_run() {
    let dir = scratch("episodes");
    ok(&[
        "train",
        "pendulum",
        "--preset",
        "thesis",
        "--steps",
        "100000",
        "--episodes",
        "3",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert_eq!(metrics.lines().count(), 4, "{metrics}");
    assert!(std::fs::read_to_string(dir.join("status.json")).unwrap().contains("\"step\":600"));
}

#[test]
fn same_seed_same_policy_bytes_other_seed_differs() {
    for algo in ["td3", "sac", "ddpg"] {
        let a = scratch(&format!("det-a-{algo}"));
        let b = scratch(&format!("det-b-{algo}"));
        let c = scratch(&format!("det-c-{algo}"));
        train_tiny(&a, algo, "7");
        train_tiny(&b, algo, "7");
        train_tiny(&c, algo, "8");
        assert_eq!(policy_bytes(&a), policy_bytes(&b), "{algo}: same seed, different policy");
        assert_ne!(policy_bytes(&a), policy_bytes(&c), "{algo}: other seed, same policy");
        assert_eq!(std::fs::read(a.join("metrics.csv")).unwrap(), std::fs::read(b.join("metrics.csv")).unwrap());
    }
}

#[test]
fn resuming_from_a_checkpoint_gives_the_uninterrupted_policy() {
    let full = scratch("resume-full");
    train_tiny(&full, "td3", "3");
    // The same run, cut at its step-800 checkpoint: everything written after it is gone.
    let cut = scratch("resume-cut");
    train_tiny(&cut, "td3", "3");
    std::fs::write(cut.join("checkpoints/latest"), "step_0000000800.ckpt").unwrap();
    std::fs::remove_file(cut.join("checkpoints/step_0000001200.ckpt")).unwrap();
    std::fs::remove_file(cut.join("policy.safetensors")).unwrap();
    ok(&["train", "--resume", cut.to_str().unwrap(), "--quiet"]);
    assert_eq!(policy_bytes(&full), policy_bytes(&cut));
    assert_eq!(std::fs::read(full.join("metrics.csv")).unwrap(), std::fs::read(cut.join("metrics.csv")).unwrap());
    assert_eq!(
        std::fs::read(full.join("evaluations.csv")).unwrap(),
        std::fs::read(cut.join("evaluations.csv")).unwrap()
    );
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_with_a_checkpoint_and_resume_finishes_identically() {
    let full = scratch("sigint-full");
    let cut = scratch("sigint-cut");
    let args = |dir: &Path| -> Vec<String> {
        [
            "train",
            "pendulum",
            "--algo",
            "ddpg",
            "--seed",
            "4",
            "--preset",
            "thesis",
            "--steps",
            "30000",
            "--set",
            "train.checkpoint_every=0",
            "--set",
            "train.eval_every=0",
            "--quiet",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([dir.to_str().unwrap().to_string()])
        .collect()
    };
    ok(&args(&full).iter().map(String::as_str).collect::<Vec<_>>());
    let mut child = Command::new(env!("CARGO_BIN_EXE_uav"))
        .args(args(&cut))
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until training has begun (metrics.csv holds at least one episode), then interrupt.
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(cut.join("metrics.csv")).map(|m| m.lines().count() < 2).unwrap_or(true) {
        assert!(t0.elapsed().as_secs() < 120, "training did not start");
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    let out = child.wait_with_output().unwrap();
    let status = std::fs::read_to_string(cut.join("status.json")).unwrap();
    // An interrupted training exits 130 (a signal that came after the last step, 0).
    let interrupted = status.contains("\"interrupted\"");
    assert_eq!(out.status.code(), Some(if interrupted { 130 } else { 0 }), "{}", String::from_utf8_lossy(&out.stderr));
    if interrupted {
        assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));
        ok(&["train", "--resume", cut.to_str().unwrap(), "--quiet"]);
    }
    assert_eq!(policy_bytes(&full), policy_bytes(&cut));
}

#[test]
fn bad_input_exits_2_with_a_message_that_names_it() {
    let base = scratch("bad");
    std::fs::create_dir_all(&base).unwrap();
    let out = base.join("run");
    let o = out.to_str().unwrap();
    fails_with(&["train", "cartpole", "--out", o], &["cartpole", "pendulum"]);
    fails_with(&["train", "pendulum", "--algo", "ppo", "--out", o], &["ppo", "td3, ddpg, sac"]);
    fails_with(&["train", "pendulum", "--preset", "fast", "--out", o], &["fast", "zoo, thesis"]);
    let bad_toml = base.join("bad.toml");
    std::fs::write(&bad_toml, "[train\nbatch_size = 3\n").unwrap();
    fails_with(&["train", "pendulum", "--config", bad_toml.to_str().unwrap(), "--out", o], &["bad.toml", "TOML"]);
    let unknown = base.join("unknown.toml");
    std::fs::write(&unknown, "[train]\nbatch_sise = 3\n").unwrap();
    fails_with(
        &["train", "pendulum", "--config", unknown.to_str().unwrap(), "--out", o],
        &["unknown.toml", "batch_sise", "batch_size"],
    );
    fails_with(&["train", "pendulum", "--set", "td3.tau=2", "--out", o], &["--set", "td3.tau", "(0, 1]"]);
    fails_with(&["train", "pendulum", "--set", "train.batch_size=-3", "--out", o], &["train.batch_size"]);
    fails_with(&["train", "pendulum", "--set", "nonsense", "--out", o], &["KEY=VALUE"]);
    fails_with(&["train", "--resume", base.to_str().unwrap()], &["not a run directory"]);
    fails_with(&["eval", base.to_str().unwrap()], &["config.toml"]);
    // An existing run is never overwritten without --force.
    let run = scratch("bad-existing");
    train_tiny(&run, "td3", "0");
    let before = policy_bytes(&run);
    let mut args = vec!["train", "pendulum", "--seed", "9", "--out", run.to_str().unwrap()];
    args.extend_from_slice(TINY);
    fails_with(&args, &["already exists", "--force"]);
    assert_eq!(policy_bytes(&run), before);
    // Corrupt checkpoints are named and refused (one of several is passed over: see
    // faults_cli.rs).
    let mut names = Vec::new();
    for entry in std::fs::read_dir(run.join("checkpoints")).unwrap() {
        let ck = entry.unwrap().path();
        if ck.extension().is_some_and(|e| e == "ckpt") {
            let mut bytes = std::fs::read(&ck).unwrap();
            let n = bytes.len();
            bytes[n / 2] ^= 0xff;
            std::fs::write(&ck, &bytes).unwrap();
            names.push(ck.file_name().unwrap().to_str().unwrap().to_string());
        }
    }
    let mut needles = vec!["no checkpoint to resume from is usable", "corrupt checkpoint"];
    needles.extend(names.iter().map(String::as_str));
    fails_with(&["train", "--resume", run.to_str().unwrap()], &needles);
    std::fs::remove_dir_all(run.join("checkpoints")).unwrap();
    fails_with(&["train", "--resume", run.to_str().unwrap()], &["no checkpoint"]);
    fails_with(&["eval", run.to_str().unwrap(), "--episodes", "0"], &["--episodes"]);
}
