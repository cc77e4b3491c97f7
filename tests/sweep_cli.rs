//! End to end: `uav sweep` trains a grid times seeds in parallel, every run byte-identical
//! to the sequential `uav train` with the same settings, and resumes what was cut off.

use crate::common;

use std::path::{Path, PathBuf};

use common::{fails_with, ok};

fn scratch(name: &str) -> PathBuf {
    common::scratch("sweep_cli", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The settings every run shares besides 800 steps from step 200 on.
const COMMON: [&str; 6] =
    ["--set", "train.checkpoint_every=400", "--set", "train.eval_every=400", "--set", "train.eval_episodes=2"];

/// `uav sweep` of DDPG on Pendulum over `seeds` for `steps` steps, the arguments to follow.
fn ddpg_sweep<'a>(seeds: &'a str, steps: &'a str) -> Vec<&'a str> {
    vec!["sweep", "--task", "pendulum", "--algo", "ddpg", "--seeds", seeds, "--steps", steps]
}

fn sweep(out: &Path) -> std::process::Output {
    let mut args = ddpg_sweep("0..2", "800");
    args.extend_from_slice(&[
        "--set",
        "train.batch_size=16,32",
        "--set",
        "train.learning_starts=200",
        "--jobs",
        "2",
        "--out",
        s(out),
    ]);
    args.extend_from_slice(&COMMON);
    common::uav(&args)
}

fn run_dir(out: &Path, batch: u32, seed: u64) -> PathBuf {
    out.join(format!("train.batch_size={batch}__train.learning_starts=200__train.checkpoint_every=400__train.eval_every=400__train.eval_episodes=2__seed{seed}"))
}

#[test]
fn a_sweep_equals_sequential_runs_and_resumes() {
    let out = scratch("grid");
    let first = sweep(&out);
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    let report = String::from_utf8_lossy(&first.stdout).into_owned();
    assert!(report.contains("train.batch_size=16") && report.contains("train.batch_size=32"), "{report}");
    for batch in [16, 32] {
        for seed in [0u64, 1] {
            let seq = scratch(&format!("seq-{batch}-{seed}"));
            let batch_set = format!("train.batch_size={batch}");
            let seed_s = seed.to_string();
            let mut args = vec![
                "train",
                "pendulum",
                "--algo",
                "ddpg",
                "--seed",
                &seed_s,
                "--steps",
                "800",
                "--set",
                &batch_set,
                "--set",
                "train.learning_starts=200",
                "--quiet",
                "--force",
                "--out",
                s(&seq),
            ];
            args.extend_from_slice(&COMMON);
            ok(&args);
            let dir = run_dir(&out, batch, seed);
            for f in ["policy.safetensors", "metrics.csv", "evaluations.csv", "config.toml"] {
                assert_eq!(
                    std::fs::read(seq.join(f)).unwrap(),
                    std::fs::read(dir.join(f)).unwrap(),
                    "{f} of batch {batch} seed {seed}"
                );
            }
        }
    }
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 5, "{summary}");
    let png = std::fs::read(out.join("curves.png")).unwrap();
    assert!(&png[1..4] == b"PNG" && png.len() > 10_000);

    // Cut one run back to its first checkpoint, as if the sweep had been interrupted there.
    let cut = run_dir(&out, 32, 1);
    let want = std::fs::read(cut.join("policy.safetensors")).unwrap();
    std::fs::write(cut.join("checkpoints/latest"), "step_0000000400.ckpt").unwrap();
    std::fs::remove_file(cut.join("checkpoints/step_0000000800.ckpt")).unwrap();
    std::fs::write(cut.join("status.json"), r#"{"status":"interrupted","step":400}"#).unwrap();
    let again = sweep(&out);
    assert!(again.status.success());
    let log = String::from_utf8_lossy(&again.stderr);
    assert_eq!(log.matches("reused").count(), 3, "{log}");
    assert_eq!(log.matches("resumed").count(), 1, "{log}");
    assert_eq!(std::fs::read(cut.join("policy.safetensors")).unwrap(), want);
}

#[test]
fn bad_axes_exit_2() {
    let out = scratch("bad");
    fails_with(&["sweep", "--task", "pendulum", "--set", "nokey", "--out", s(&out)], &["KEY=V1,V2"]);
    fails_with(&["sweep", "--task", "pendulum", "--set", "train.batch_size=[1,2", "--out", s(&out)], &["KEY=V1,V2"]);
    fails_with(&["sweep", "--task", "pendulum", "--set", "train.batch_size=0,8", "--out", s(&out)], &["batch_size"]);
    fails_with(&["sweep", "--task", "nope", "--out", s(&out)], &["nope"]);
    fails_with(&["sweep", "--task", "pendulum", "--set", "preset=zoo,thesis", "--out", s(&out)], &["--preset"]);
    fails_with(&["sweep", "--task", "pendulum", "--seeds", "3..1", "--out", s(&out)], &["--seeds"]);
}

#[cfg(unix)]
#[test]
fn a_stopped_sweep_exits_130_and_says_what_is_unfinished() {
    use std::time::{Duration, Instant};
    let out = scratch("stopped");
    let mut args = ddpg_sweep("0", "100000000");
    args.extend_from_slice(&["--set", "train.eval_every=0", "--jobs", "1", "--quiet", "--out", s(&out)]);
    let child = common::spawn(&args);
    let status = out.join("train.eval_every=0__seed0").join("status.json");
    let t0 = Instant::now();
    while !std::fs::read_to_string(&status).is_ok_and(|s| s.contains("running")) {
        assert!(t0.elapsed() < Duration::from_secs(120), "the sweep's run did not start");
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
    std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    let done = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("1 of 1 runs unfinished") && stderr.contains("run the same command again"), "{stderr}");
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(csv.contains(",interrupted,"), "{csv}");
}
