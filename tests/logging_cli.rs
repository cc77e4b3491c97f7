//! End to end: a tiny training and its evaluation write logs that the official readers
//! accept: the Python `mcap` reader (CRCs validated) and Rerun 0.36's own `rerun rrd verify`
//! and `rerun rrd print`. The PNG plots exist and are real images.
//!
//! The readers come from `pip install mcap 'rerun-sdk==0.36.*'`; the test finds them in
//! the Python of `$UAV_PYTHON` (the project's test environment, which `scripts/test-all`
//! sets up and exports). Without one, the reader checks are skipped with a message,
//! unless `UAV_REQUIRE_READERS=1` (as `scripts/test-all` sets), which makes them required.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{fails_with, ok, uav};

fn scratch(name: &str) -> PathBuf {
    common::scratch("logging_cli", name)
}

/// The Python that has `mcap` and `rerun-sdk` 0.36, if there is one.
fn readers() -> Option<PathBuf> {
    let required = std::env::var("UAV_REQUIRE_READERS").is_ok_and(|v| v == "1");
    let python = std::env::var_os("UAV_PYTHON").map(PathBuf::from);
    let usable = python.filter(|p| {
        Command::new(p)
            .args(["-c", "import mcap, rerun; assert rerun.__version__.startswith('0.36.'), rerun.__version__"])
            .status()
            .is_ok_and(|s| s.success())
    });
    match usable {
        Some(p) => Some(p),
        None if required => panic!(
            "UAV_REQUIRE_READERS=1 but $UAV_PYTHON is not a Python with mcap and rerun-sdk 0.36 \
             (pip install mcap 'rerun-sdk==0.36.*')"
        ),
        None => {
            eprintln!(
                "SKIPPED the reader checks: set UAV_PYTHON to a Python with `mcap` and `rerun-sdk==0.36.*` \
                 (scripts/test-all does)"
            );
            None
        }
    }
}

fn rerun_bin(python: &Path) -> PathBuf {
    python.parent().expect("python is in a bin folder").join("rerun")
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().expect("the reader starts");
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr)
}

/// Width and height from a PNG's header, and its size in bytes.
fn png_size(path: &Path) -> (u32, u32, usize) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", path.display());
    let be = |i: usize| u32::from_be_bytes(bytes[i..i + 4].try_into().unwrap());
    (be(16), be(20), bytes.len())
}

fn check_mcap(python: &Path, path: &Path, body: &str) -> serde_json::Value {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/readers/check_mcap.py");
    let out = run(Command::new(python).arg(script).arg(path));
    let v: serde_json::Value = serde_json::from_str(out.lines().next().unwrap_or_default())
        .unwrap_or_else(|e| panic!("check_mcap printed no JSON ({e}): {out}"));
    let topics = &v["topics"];
    for (topic, schema) in [
        ("/tf", "foxglove.FrameTransforms"),
        ("/scene", "foxglove.SceneUpdate"),
        (&format!("/trajectory/{body}") as &str, "foxglove.PosesInFrame"),
        ("/metrics", "uav.Scalars"),
        ("/train/episodes", "uav.EpisodeMetrics"),
    ] {
        assert_eq!(topics[topic]["schema"], schema, "{}: topic {topic}: {v}", path.display());
        assert_eq!(topics[topic]["message_encoding"], "json");
        assert_eq!(topics[topic]["schema_encoding"], "jsonschema");
        assert!(topics[topic]["count"].as_u64().unwrap() >= 1);
    }
    assert_eq!(v["compression"], serde_json::json!(["zstd"]), "{v}");
    assert_eq!(v["metadata"]["uav.run"]["task"], "path-following");
    assert!(v["metadata"]["uav.run"]["config"].as_str().unwrap().contains("[log]"));
    let tf = &topics["/tf"]["first"]["transforms"][0];
    assert_eq!(tf["parent_frame_id"], "world");
    assert_eq!(tf["child_frame_id"], body);
    v
}

fn check_rrd(python: &Path, path: &Path) -> String {
    let rerun = rerun_bin(python);
    run(Command::new(&rerun).args(["rrd", "verify"]).arg(path));
    let printed = run(Command::new(&rerun).args(["rrd", "print", "-v"]).arg(path));
    for needle in [
        "/world/bodies/uav",
        "/world/geometry/",
        "/world/trajectories/episode_",
        "/metrics/cross_track_m",
        "Transform3D",
        "LineStrips3D",
        "Scalars",
    ] {
        assert!(printed.contains(needle), "rerun rrd print -v {} lacks '{needle}'", path.display());
    }
    printed
}

#[test]
fn training_and_evaluation_logs_open_in_the_official_readers() {
    let dir = scratch("pf");
    let d = dir.to_str().unwrap();
    // Three path-following episodes with every trajectory logged.
    ok(&[
        "train",
        "path-following",
        "--algo",
        "ddpg",
        "--seed",
        "3",
        "--episodes",
        "3",
        "--out",
        d,
        "--set",
        "train.learning_starts=200",
        "--set",
        "log.trajectory_every=1",
        "--quiet",
    ]);
    for f in ["log.mcap", "log.rrd", "metrics.csv", "plots/learning.png"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let (w, h, bytes) = png_size(&dir.join("plots/learning.png"));
    assert!(w >= 800 && h >= 400 && bytes > 20_000, "learning.png is {w}x{h}, {bytes} bytes");

    ok(&["eval", d, "--episodes", "2", "--scenario", "curve"]);
    let eval = dir.join("eval").join("curve");
    for f in ["log.mcap", "log.rrd", "summary.json", "trajectory.png", "errors.png"] {
        assert!(eval.join(f).is_file(), "eval/curve/{f} missing");
    }
    for f in ["trajectory.png", "errors.png"] {
        let (w, h, bytes) = png_size(&eval.join(f));
        assert!(w >= 800 && h >= 300 && bytes > 20_000, "{f} is {w}x{h}, {bytes} bytes");
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(eval.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["episodes"], 2);

    let Some(python) = readers() else { return };
    let train = check_mcap(&python, &dir.join("log.mcap"), "uav");
    // One /train/episodes message per episode, and every logged episode's scene.
    assert_eq!(train["topics"]["/train/episodes"]["count"], 3);
    assert_eq!(train["topics"]["/scene"]["count"], 3);
    let evaluation = check_mcap(&python, &eval.join("log.mcap"), "uav");
    // Two episodes of the policy, then the same two of the vector-field baseline.
    assert_eq!(evaluation["topics"]["/scene"]["count"], 4);
    check_rrd(&python, &dir.join("log.rrd"));
    let printed = check_rrd(&python, &eval.join("log.rrd"));
    assert!(printed.contains("/metrics/episodes/return"), "no per-episode scalars in the evaluation's recording");
}

#[test]
fn logs_can_be_turned_off_and_training_does_not_depend_on_them() {
    let on = scratch("on");
    let off = scratch("off");
    let args = |d: &Path, extra: &[&str]| {
        let mut a: Vec<String> =
            ["train", "formation", "--seed", "1", "--episodes", "2", "--set", "train.learning_starts=100", "--quiet"]
                .iter()
                .map(|s| s.to_string())
                .collect();
        a.extend(["--out".to_string(), d.display().to_string()]);
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let a_on = args(&on, &["--set", "log.trajectory_every=1"]);
    let a_off = args(&off, &["--set", "log.mcap=false", "--set", "log.rerun=false", "--set", "log.plots=false"]);
    ok(&a_on.iter().map(String::as_str).collect::<Vec<_>>());
    ok(&a_off.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(on.join("log.mcap").is_file() && on.join("log.rrd").is_file());
    assert!(!off.join("log.mcap").exists() && !off.join("log.rrd").exists() && !off.join("plots").exists());
    // Logging reads the environment, never changes it: the same policy bytes either way.
    assert_eq!(
        std::fs::read(on.join("policy.safetensors")).unwrap(),
        std::fs::read(off.join("policy.safetensors")).unwrap()
    );
}

#[test]
fn an_unwritable_log_directory_fails_before_training() {
    let dir = scratch("blocked");
    // A file where the run directory should be: nothing can be created inside it.
    let blocker = dir.join("run");
    std::fs::write(&blocker, b"not a directory").unwrap();
    let out = uav(&["train", "pendulum", "--out", blocker.join("inner").to_str().unwrap(), "--quiet"]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot create run directory"));
    // An evaluation directory that cannot be created is named too.
    let run_dir = scratch("tiny");
    ok(&[
        "train",
        "pendulum",
        "--steps",
        "300",
        "--set",
        "train.learning_starts=100",
        "--out",
        run_dir.to_str().unwrap(),
        "--quiet",
    ]);
    fails_with(
        &["eval", run_dir.to_str().unwrap(), "--episodes", "1", "--out", blocker.join("eval").to_str().unwrap()],
        &["cannot create the evaluation directory"],
    );
}

#[test]
fn view_and_plot_name_what_is_wrong() {
    let run_dir = scratch("view");
    let d = run_dir.to_str().unwrap();
    ok(&["train", "pendulum", "--steps", "400", "--set", "train.learning_starts=100", "--out", d, "--quiet"]);
    let printed = ok(&["view", d, "--print"]);
    assert!(printed.trim().ends_with("log.rrd"), "{printed}");
    fails_with(&["view", run_dir.join("nope").to_str().unwrap()], &["does not exist"]);
    fails_with(&["view", run_dir.join("metrics.csv").to_str().unwrap()], &["not a Rerun recording"]);
    // With no viewer installed, the message says which one to install.
    let out = Command::new(env!("CARGO_BIN_EXE_uav"))
        .args(["view", d])
        .env("UAV_RERUN", run_dir.join("no-such-viewer"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("pip install 'rerun-sdk==0.36.*'"));

    let png = run_dir.join("overlay.png");
    ok(&["plot", d, d, "--out", png.to_str().unwrap(), "--window", "1"]);
    let (w, h, _) = png_size(&png);
    assert_eq!((w, h), (1200, 700));
    fails_with(&["plot", d, "--column", "nope", "--out", png.to_str().unwrap()], &["no column nope"]);
    fails_with(&["plot", d, "--window", "0"], &["--window"]);
}
