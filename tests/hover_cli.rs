//! End to end: the hover/waypoint task trains from the command line, logs MCAP and Rerun
//! recordings, and evaluates against the PID position loop on held-out scenarios.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{fails_with, ok};

fn scratch(name: &str) -> PathBuf {
    common::scratch("hover_cli", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn train(dir: &Path, algo: &str, seed: &str) {
    ok(&[
        "train",
        "hover",
        "--algo",
        algo,
        "--seed",
        seed,
        "--steps",
        "800",
        "--set",
        "train.learning_starts=200",
        "--set",
        "train.eval_every=400",
        "--set",
        "train.eval_episodes=1",
        "--set",
        "train.checkpoint_every=400",
        "--set",
        "log.trajectory_every=1",
        "--quiet",
        "--out",
        s(dir),
    ]);
}

#[test]
fn trains_logs_and_reproduces_with_either_algorithm() {
    for algo in ["td3", "sac"] {
        let (a, b) = (scratch(&format!("{algo}-a")), scratch(&format!("{algo}-b")));
        train(&a, algo, "4");
        train(&b, algo, "4");
        for f in ["policy.safetensors", "policy.json", "metrics.csv", "evaluations.csv", "log.mcap", "log.rrd", "run.json"]
        {
            assert!(a.join(f).is_file(), "{algo}: {f} missing");
        }
        assert_eq!(
            std::fs::read(a.join("policy.safetensors")).unwrap(),
            std::fs::read(b.join("policy.safetensors")).unwrap(),
            "{algo}: same seed, same policy bytes"
        );
        let meta: serde_json::Value = serde_json::from_slice(&std::fs::read(a.join("policy.json")).unwrap()).unwrap();
        assert_eq!((meta["obs_dim"].as_u64(), meta["action_dim"].as_u64()), (Some(11), Some(3)), "{meta}");
        let config = std::fs::read_to_string(a.join("config.toml")).unwrap();
        assert!(config.contains("[hover]") && config.contains("reach_radius_m = 0.3"), "{config}");
    }
}

#[test]
fn the_recordings_open_in_the_official_readers() {
    let dir = scratch("logs");
    train(&dir, "td3", "1");
    let Some(python) = std::env::var_os("UAV_PYTHON").map(PathBuf::from) else {
        assert!(std::env::var("UAV_REQUIRE_READERS").map_or(true, |v| v != "1"), "UAV_REQUIRE_READERS=1 needs UAV_PYTHON");
        eprintln!("SKIPPED the reader checks: UAV_PYTHON is not set (scripts/test-all sets it)");
        return;
    };
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/readers/check_mcap.py");
    let out = Command::new(&python).arg(script).arg(dir.join("log.mcap")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(out.stdout.split(|b| *b == b'\n').next().unwrap()).unwrap();
    assert_eq!(v["metadata"]["uav.run"]["task"], "hover", "{v}");
    for topic in ["/tf", "/scene", "/trajectory/uav", "/metrics", "/train/episodes"] {
        assert!(v["topics"][topic]["count"].as_u64().unwrap_or(0) >= 1, "{topic}: {v}");
    }
    let rerun = python.parent().unwrap().join("rerun");
    let out = Command::new(&rerun).args(["rrd", "print", "-v"]).arg(dir.join("log.rrd")).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let printed = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
    for needle in ["/world/bodies/uav", "/world/bodies/waypoint", "/metrics/distance_m"] {
        assert!(printed.contains(needle), "the recording lacks {needle}");
    }
}

#[test]
fn eval_compares_with_the_pid_loop_on_held_out_scenarios() {
    let dir = scratch("eval");
    train(&dir, "td3", "2");
    for scenario in ["nominal", "gusty", "far", "heavy"] {
        let out = ok(&["eval", s(&dir), "--scenario", scenario, "--episodes", "3", "--baseline", "pid", "--json"]);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["episodes"], 3, "{v}");
        let pid = &v["baselines"][0];
        assert_eq!(pid["controller"], "pid", "{v}");
        // The PID loop reaches every waypoint on every scenario (a feasible task).
        assert_eq!(pid["success_rate"], 1.0, "{scenario}: {pid}");
        for who in [&v, pid] {
            let names: Vec<&str> =
                who["metrics"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
            assert!(names.contains(&"waypoints_reached") && names.contains(&"mean_error_m"), "{names:?}");
        }
    }
    let text = ok(&["eval", s(&dir), "--scenario", "gusty", "--episodes", "2"]);
    assert!(text.contains("pid") && text.contains("mean_error_m"), "{text}");
    fails_with(&["eval", s(&dir), "--scenario", "windy"], &["--scenario", "gusty, far, heavy"]);
    fails_with(&["train", "hover", "--set", "hover.waypoints=0", "--out", s(&scratch("bad"))], &["[hover]", "waypoints", "1 to 1,000"]);
    fails_with(&["train", "hover", "--algo", "ddpg", "--out", s(&scratch("bad-algo"))], &["td3, sac"]);
}
