//! End to end: the landing task (section 4.3) through `uav train landing --tilt`,
//! `uav eval --platform/--model/--trials`, `uav train --resume` and `uav reproduce
//! fig-4.28`, run as processes at a tiny budget.

use crate::common;

use std::path::{Path, PathBuf};

use common::{fails_with, ok};

fn scratch(name: &str) -> PathBuf {
    common::scratch("landing_cli", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The settings that make every stage take a second or two.
const TINY: [&str; 16] = [
    "--set",
    "train.total_steps=400",
    "--set",
    "train.eval_every=0",
    "--set",
    "train.eval_episodes=1",
    "--set",
    "tilt.demo_episodes=6",
    "--set",
    "tilt.bc.epochs=20",
    "--set",
    "tilt.warmup_episodes=2",
    "--set",
    "tilt.warmup_updates=50",
    "--set",
    "tilt.transfer.max_episodes=3",
];

fn train(dir: &Path, tilt: &str, seed: &str) {
    let mut args =
        vec!["train", "landing", "--algo", "td3", "--tilt", tilt, "--seed", seed, "--quiet", "--out", s(dir)];
    args.extend_from_slice(&TINY);
    ok(&args);
}

fn bytes(dir: &Path, f: &str) -> Vec<u8> {
    std::fs::read(dir.join(f)).unwrap()
}

#[test]
fn tilt_runs_are_deterministic_and_laid_out_by_stage() {
    let (a, b) = (scratch("tilt-a"), scratch("tilt-b"));
    train(&a, "bc+td3+transfer", "3");
    train(&b, "bc+td3+transfer", "3");
    for stage in ["stage1-bc", "stage2-polish", "stage3-transfer"] {
        let d = a.join(stage);
        assert!(d.join("policy.safetensors").is_file() && d.join("metrics.csv").is_file(), "{stage}");
        assert!(std::fs::read_to_string(d.join("status.json")).unwrap().contains("complete"), "{stage}");
        assert_eq!(bytes(&d, "policy.safetensors"), bytes(&b.join(stage), "policy.safetensors"), "{stage}");
    }
    // The top-level policy is the last stage's.
    assert_eq!(bytes(&a, "policy.safetensors"), bytes(&a.join("stage3-transfer"), "policy.safetensors"));
    assert_eq!(bytes(&a, "policy.safetensors"), bytes(&b, "policy.safetensors"));
    let status = std::fs::read_to_string(a.join("status.json")).unwrap();
    assert!(status.contains("\"complete\"") && status.contains("stage3-transfer"), "{status}");
    // Each stage's training time is recorded.
    let timing = std::fs::read_to_string(a.join("timing.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&timing).unwrap();
    for stage in ["stage1-bc", "stage2-polish", "stage3-transfer"] {
        assert!(v["wall_s"][stage].as_f64().is_some_and(|t| t > 0.0), "{timing}");
    }
    // The transfer stage flew the "real" model and exactly the episode budget.
    let cfg = std::fs::read_to_string(a.join("stage3-transfer").join("config.toml")).unwrap();
    assert!(cfg.contains("model = \"real\""), "{cfg}");
    let rows = std::fs::read_to_string(a.join("stage3-transfer").join("metrics.csv")).unwrap().lines().count();
    assert_eq!(rows, 1 + 3);
    // Another seed gives another policy.
    let c = scratch("tilt-c");
    train(&c, "bc", "4");
    assert_ne!(bytes(&c, "policy.safetensors"), bytes(&a.join("stage1-bc"), "policy.safetensors"));
    // Resuming a complete run changes nothing.
    ok(&["train", "--resume", s(&a), "--quiet"]);
    assert_eq!(bytes(&a, "policy.safetensors"), bytes(&b, "policy.safetensors"));
}

#[test]
fn eval_prints_the_three_landing_classes() {
    let dir = scratch("eval");
    train(&dir, "bc", "1");
    let out = ok(&["eval", s(&dir), "--platform", "circle", "--trials", "4"]);
    assert!(out.contains("over 4 episodes (seeds 0..4), scenario circle-sim"), "{out}");
    for needle in ["centre ", "platform ", "failure ", "pid: "] {
        assert!(out.contains(needle), "{out}");
    }
    let json = ok(&["eval", s(&dir), "--platform", "shuttle", "--model", "real", "--trials", "3", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let classes: Vec<(&str, u64)> =
        v["outcomes"].as_array().unwrap().iter().map(|c| (c[0].as_str().unwrap(), c[1].as_u64().unwrap())).collect();
    assert_eq!(classes.iter().map(|c| c.0).collect::<Vec<_>>(), ["centre", "platform", "failure"], "{json}");
    assert_eq!(classes.iter().map(|c| c.1).sum::<u64>(), 3, "{json}");
    assert_eq!(v["scenario"], "shuttle-real");
    // The PID expert flew the same three trials.
    assert_eq!(v["baselines"][0]["controller"], "pid");
    assert_eq!(v["baselines"][0]["episodes"], 3);
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let dir = scratch("bad");
    train(&dir, "bc", "2");
    fails_with(&["eval", s(&dir), "--trials", "0"], &["--trials", "1..=1000000"]);
    fails_with(&["eval", s(&dir), "--trials", "-5"], &["--trials"]);
    fails_with(&["eval", s(&dir), "--platform", "zigzag"], &["--platform", "shuttle, circle"]);
    fails_with(&["eval", s(&dir), "--model", "moon"], &["--model", "sim, real"]);
    fails_with(&["train", "pendulum", "--tilt", "bc"], &["--tilt", "landing"]);
    fails_with(
        &["train", "landing", "--tilt", "bc+magic", "--out", s(&scratch("bad-tilt"))],
        &["--tilt", "bc+td3+transfer"],
    );
    fails_with(&["train", "landing", "--algo", "sac"], &["--algo", "td3"]);
    fails_with(
        &["train", "landing", "--set", "landing.centre_threshold_m=0.5", "--out", s(&scratch("bad-thr"))],
        &["centre_threshold_m"],
    );
    fails_with(&["reproduce", "fig-4.28", "--trials", "0", "--out", s(&scratch("bad-rep"))], &["--trials"]);
    // Landing flags on another task's run.
    let p = scratch("pendulum");
    ok(&[
        "train",
        "pendulum",
        "--steps",
        "300",
        "--set",
        "train.learning_starts=100",
        "--set",
        "train.eval_every=0",
        "--set",
        "train.eval_episodes=1",
        "--quiet",
        "--out",
        s(&p),
    ]);
    fails_with(&["eval", s(&p), "--platform", "circle"], &["--scenario", "pendulum has one scenario"]);
}

#[test]
fn reproduce_fig_4_28_writes_its_tables_and_plots() {
    let out = scratch("reproduce");
    let mut args = vec!["reproduce", "fig-4.28", "--seeds", "0..2", "--trials", "3", "--jobs", "1", "--out", s(&out)];
    args.extend_from_slice(&TINY);
    let text = ok(&args);
    assert!(text.contains("Fig. 4.28") && text.contains("transfer"), "{text}");
    assert!(text.contains("mean ± sd over seeds 0, 1"), "{text}");
    for f in ["landing_success.csv", "fig-4.28.png", "fig-4.29.png", "summary.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(out.join("landing_success.csv")).unwrap();
    // PID, BC, BC+TD3, the transferred policy and TD3 from scratch, on two models and two
    // motions, for each of the two seeds.
    assert_eq!(csv.lines().count(), 1 + 2 * 5 * 2 * 2, "{csv}");
    for seed in ["0", "1"] {
        assert!(csv.lines().any(|l| l.starts_with(&format!("{seed},pid,real,circle,3,"))), "{csv}");
        assert!(out.join(format!("seed-{seed}/tilt/stage3-transfer/policy.safetensors")).is_file());
    }
    // The cells average the seeds: each cell's mean is the mean of its two rows.
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 5 * 2 * 2);
    let rows = v["rows"].as_array().unwrap();
    for c in cells {
        assert_eq!(c["seeds"], 2);
        let same: Vec<f64> = rows
            .iter()
            .filter(|r| r["controller"] == c["controller"] && r["model"] == c["model"] && r["platform"] == c["platform"])
            .map(|r| 100.0 * r["centre"].as_f64().unwrap() / 3.0)
            .collect();
        assert_eq!(same.len(), 2);
        assert!((c["centre"][0].as_f64().unwrap() - 0.5 * (same[0] + same[1])).abs() < 1e-9, "{c}");
    }
    // Every TILT stage's training time, over the seeds.
    for stage in ["stage1-bc", "stage2-polish", "stage3-transfer", "td3-scratch"] {
        assert!(text.contains(&format!("stage {stage}: ")), "{text}");
    }
    // A second call reuses every training.
    let again = ok(&args);
    for run in ["seed-0/tilt", "seed-0/td3-scratch", "seed-1/tilt", "seed-1/td3-scratch"] {
        assert!(again.contains(&format!("training {run}: reused")), "{again}");
    }
    // A changed TILT plan retrains.
    args.extend_from_slice(&["--set", "tilt.transfer_keep_buffer=false"]);
    let changed = ok(&args);
    assert!(!changed.contains("training seed-0/tilt: reused"), "{changed}");
    fails_with(
        &["reproduce", "fig-4.28", "--seed", "1", "--seeds", "0..2", "--out", s(&scratch("both-seeds"))],
        &["--seed and --seeds"],
    );
}
