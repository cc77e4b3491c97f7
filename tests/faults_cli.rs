//! The fault-injection suite, end to end: a disk that fills up, signals at chosen steps
//! (SIGKILL, SIGTERM, SIGINT, SIGHUP) then a resume, corrupt and truncated files of every
//! kind the program reads, non-finite and oversized settings. What each must give is the
//! README's "What happens when" table: a clear error with the right exit code, a status
//! that says what happened, nothing half-written under a final name, and a resume that
//! ends with the bytes of an uninterrupted run.
//!
//! The disk-full and read-only cases mount a small tmpfs; where this process may not mount
//! (not root, no `mount`), they say so and are skipped.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{fails_with, ok, s, status};

fn scratch(name: &str) -> PathBuf {
    common::scratch("faults_cli", name)
}

/// A short run with several checkpoints and evaluations (a few seconds).
fn run_args(dir: &Path, steps: &str, checkpoint_every: &str) -> Vec<String> {
    let mut a: Vec<String> = ["train", "pendulum", "--preset", "thesis", "--seed", "3", "--steps", steps]
        .iter()
        .map(|x| x.to_string())
        .collect();
    for kv in ["train.learning_starts=100", &format!("train.checkpoint_every={checkpoint_every}"), "train.eval_every=2000"]
    {
        a.push("--set".into());
        a.push(kv.to_string());
    }
    a.extend(["--quiet".to_string(), "--out".to_string(), s(dir).to_string()]);
    a
}

/// Runs `uav` and fails the test if it has not ended within `limit`: nothing may hang.
fn bounded(args: &[String], limit: Duration) -> Output {
    let mut child = common::spawn(args);
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            child.kill().ok();
            let out = child.wait_with_output().unwrap();
            panic!("uav {args:?} hung for {limit:?}: {}", String::from_utf8_lossy(&out.stderr));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// The files of a run that a resume must reproduce byte for byte.
fn assert_same_run(a: &Path, b: &Path) {
    for f in ["metrics.csv", "evaluations.csv", "policy.safetensors", "policy.json"] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{f} of {} differs from the uninterrupted run's",
            b.display()
        );
    }
}

/// Every file under `dir`, recursively.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() { out.extend(files_under(&p)) } else { out.push(p) }
    }
    out
}

/// A tmpfs mounted on a fresh directory, unmounted when dropped.
struct Tmpfs {
    dir: PathBuf,
}

impl Tmpfs {
    /// Mounts one of `size` (`mount`'s syntax: `512k`), or says why it cannot.
    fn mount(name: &str, size: &str) -> Option<Self> {
        // One left mounted by a run of the tests that was killed goes first.
        let stale = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("faults_cli").join(name);
        let _ = Command::new("umount").args(["-l", s(&stale)]).stderr(Stdio::null()).status();
        let dir = scratch(name);
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs", s(&dir)])
            .stderr(Stdio::piped())
            .output();
        match out {
            Ok(o) if o.status.success() => Some(Self { dir }),
            Ok(o) => {
                eprintln!("skipped: cannot mount a tmpfs here ({})", String::from_utf8_lossy(&o.stderr).trim());
                None
            }
            Err(e) => {
                eprintln!("skipped: no `mount` command ({e})");
                None
            }
        }
    }

    fn remount(&self, options: &str) {
        let st = Command::new("mount").args(["-o", &format!("remount,{options}"), s(&self.dir)]).status().unwrap();
        assert!(st.success(), "remount {options}");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").args(["-l", s(&self.dir)]).status();
    }
}

#[test]
fn a_full_disk_ends_the_run_with_exit_1_and_a_resume_after_freeing_space_is_byte_identical() {
    let reference = scratch("disk-full-reference");
    ok(&run_args(&reference, "6000", "1000").iter().map(String::as_str).collect::<Vec<_>>());
    // Room for the first checkpoints and logs, not for the run.
    let Some(fs) = Tmpfs::mount("disk-full", "512k") else { return };
    let dir = fs.dir.join("run");
    let out = bounded(&run_args(&dir, "6000", "1000"), Duration::from_secs(120));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("No space left on device"), "{stderr}");
    let st = status(&dir);
    assert_eq!(st["status"], "failed", "{st}");
    assert!(st["reason"].as_str().unwrap().contains("No space left on device"), "{st}");
    let files = files_under(&dir);
    assert!(!files.iter().any(|p| p.to_str().unwrap().ends_with(".partial")), "{files:?}");
    assert!(!dir.join(".uav-lock").exists());
    // An evaluation onto the full disk fails the same way, and does not hang in a log's
    // final flush.
    let eval_out = fs.dir.join("eval");
    let args: Vec<String> =
        ["eval", s(&reference), "--episodes", "2", "--out", s(&eval_out)].iter().map(|x| x.to_string()).collect();
    let out = bounded(&args, Duration::from_secs(120));
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    // Space freed, the run resumes from its last good checkpoint and ends as if nothing
    // had happened.
    fs.remount("size=64m");
    let out = bounded(&["train".to_string(), "--resume".to_string(), s(&dir).to_string()], Duration::from_secs(120));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(status(&dir)["status"], "complete");
    assert_same_run(&reference, &dir);
}

#[test]
fn a_resume_into_a_read_only_directory_is_refused_with_exit_2() {
    let Some(fs) = Tmpfs::mount("read-only", "8m") else { return };
    let dir = fs.dir.join("run");
    ok(&run_args(&dir, "1200", "400").iter().map(String::as_str).collect::<Vec<_>>());
    fs.remount("ro");
    fails_with(&["train", "--resume", s(&dir)], &["Read-only file system", ".uav-lock"]);
    fails_with(&["eval", s(&dir), "--episodes", "1"], &["Read-only file system"]);
}

/// Signals at chosen points of a training, each then resumed: the steps come from a small
/// fixed generator, so they differ between signals but not between runs of the test.
#[cfg(unix)]
#[test]
fn signals_at_scattered_steps_then_a_resume_end_byte_identical() {
    let reference = scratch("signal-reference");
    ok(&run_args(&reference, "30000", "2000").iter().map(String::as_str).collect::<Vec<_>>());
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    for sig in ["KILL", "TERM", "INT", "HUP"] {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let rows = 12 + (x % 60) as usize;
        let dir = scratch(&format!("signal-{sig}"));
        let mut child = common::spawn(&run_args(&dir, "30000", "2000"));
        let t0 = Instant::now();
        loop {
            let have = std::fs::read_to_string(dir.join("metrics.csv")).map(|m| m.lines().count()).unwrap_or(0);
            if (have > rows && dir.join("checkpoints/latest").is_file()) || child.try_wait().unwrap().is_some() {
                break;
            }
            assert!(t0.elapsed() < Duration::from_secs(120), "training did not get going");
            std::thread::sleep(Duration::from_millis(2));
        }
        Command::new("kill").args([&format!("-{sig}"), &child.id().to_string()]).status().unwrap();
        let out = child.wait_with_output().unwrap();
        let st = status(&dir)["status"].as_str().unwrap().to_string();
        match sig {
            // Killed outright: whatever the status said stays, the lock goes with the process.
            "KILL" => assert!(out.status.code().is_none() || st == "complete", "{st}"),
            _ if st == "complete" => assert_eq!(out.status.code(), Some(0)),
            _ => {
                assert_eq!(out.status.code(), Some(130), "SIG{sig}: {}", String::from_utf8_lossy(&out.stderr));
                assert_eq!(st, "interrupted");
            }
        }
        if st != "complete" {
            ok(&["train", "--resume", s(&dir), "--quiet"]);
        }
        assert_eq!(status(&dir)["status"], "complete", "SIG{sig}");
        assert_same_run(&reference, &dir);
    }
}

#[test]
fn corrupt_and_truncated_run_files_are_named_or_passed_over_for_an_older_checkpoint() {
    let reference = scratch("files-reference");
    ok(&run_args(&reference, "1200", "400").iter().map(String::as_str).collect::<Vec<_>>());
    let copy = |name: &str| -> PathBuf {
        let dir = scratch(name);
        for f in files_under(&reference) {
            let to = dir.join(f.strip_prefix(&reference).unwrap());
            std::fs::create_dir_all(to.parent().unwrap()).unwrap();
            std::fs::copy(&f, &to).unwrap();
        }
        dir
    };
    let resume = |dir: &Path| uav_out(&["train", "--resume", s(dir)]);

    // The latest checkpoint corrupt: the one before it is used, and says so.
    let dir = copy("corrupt-latest");
    let ck = dir.join("checkpoints/step_0000001200.ckpt");
    let mut bytes = std::fs::read(&ck).unwrap();
    let n = bytes.len();
    bytes[n / 2] ^= 0x40;
    std::fs::write(&ck, bytes).unwrap();
    let out = resume(&dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("older checkpoint step_0000000800.ckpt") && stderr.contains("digest mismatch"), "{stderr}");
    assert_same_run(&reference, &dir);

    // metrics.csv cut short of the latest checkpoint's rows: the older one still fits.
    let dir = copy("short-metrics");
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let keep: Vec<&str> = text.lines().take(5).collect();
    std::fs::write(dir.join("metrics.csv"), keep.join("\n") + "\n").unwrap();
    let out = resume(&dir);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("metrics.csv has 4 of its 6 rows"), "{stderr}");
    assert_same_run(&reference, &dir);
    // ... and cut short of every checkpoint's: refused, saying what is missing.
    let dir = copy("no-metrics-rows");
    std::fs::write(dir.join("metrics.csv"), text.lines().next().unwrap().to_string() + "\n").unwrap();
    fails_with(&["train", "--resume", s(&dir)], &["no checkpoint to resume from is usable", "metrics.csv has 0 of"]);

    // config.toml edited after the checkpoints were written: refused.
    let dir = copy("edited-config");
    let cfg = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    let edited: Vec<String> = cfg
        .lines()
        .map(|l| if l.starts_with("eval_episodes = ") { "eval_episodes = 3".to_string() } else { l.to_string() })
        .collect();
    std::fs::write(dir.join("config.toml"), edited.join("\n") + "\n").unwrap();
    assert_ne!(std::fs::read_to_string(dir.join("config.toml")).unwrap(), cfg, "the edit took");
    fails_with(&["train", "--resume", s(&dir)], &["config.toml", "changed since checkpoint"]);
    // config.toml truncated, mid-line or at a line: named.
    for cut in [cfg.len() / 2, cfg.find("[td3]").unwrap()] {
        std::fs::write(dir.join("config.toml"), &cfg[..cut]).unwrap();
        fails_with(&["train", "--resume", s(&dir)], &["config.toml"]);
        fails_with(&["eval", s(&dir), "--episodes", "1"], &["config.toml"]);
    }

    // The policy: truncated, altered (a finite weight changed), its sidecar garbage.
    let dir = copy("policy");
    let st = std::fs::read(dir.join("policy.safetensors")).unwrap();
    std::fs::write(dir.join("policy.safetensors"), &st[..st.len() - 7]).unwrap();
    fails_with(&["eval", s(&dir), "--episodes", "1"], &["policy.safetensors"]);
    let mut altered = st.clone();
    let last = altered.len() - 2;
    altered[last] ^= 0x01;
    std::fs::write(dir.join("policy.safetensors"), &altered).unwrap();
    fails_with(&["eval", s(&dir), "--episodes", "1"], &["policy.safetensors", "does not match"]);
    fails_with(
        &["export", s(&dir), "--format", "c", "--out", s(&dir.join("export"))],
        &["policy.safetensors", "does not match"],
    );
    std::fs::write(dir.join("policy.safetensors"), &st).unwrap();
    std::fs::write(dir.join("policy.json"), b"{\"format_version\": 1, \"task\": ").unwrap();
    fails_with(&["eval", s(&dir), "--episodes", "1"], &["policy.json"]);

    // Another task's policy in the run directory: refused, naming both.
    let hover = scratch("hover-run");
    ok(&["train", "hover", "--steps", "300", "--set", "train.learning_starts=100", "--quiet", "--out", s(&hover)]);
    let dir = copy("foreign-policy");
    for f in ["policy.json", "policy.safetensors"] {
        std::fs::copy(hover.join(f), dir.join(f)).unwrap();
    }
    fails_with(&["eval", s(&dir), "--episodes", "1"], &["the policy is for task hover", "pendulum"]);
    // ... only its weights, beside a sidecar of the old form (no digest): the shapes differ.
    let dir = copy("foreign-weights");
    std::fs::copy(hover.join("policy.safetensors"), dir.join("policy.safetensors")).unwrap();
    let mut meta: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("policy.json")).unwrap()).unwrap();
    meta.as_object_mut().unwrap().remove("weights_digest");
    std::fs::write(dir.join("policy.json"), meta.to_string()).unwrap();
    fails_with(&["eval", s(&dir), "--episodes", "1"], &["policy.safetensors", "layers.0.weight", "expected F32"]);

    // run.json garbage.
    let dir = copy("run-json");
    std::fs::write(dir.join("run.json"), b"[1, 2").unwrap();
    fails_with(&["eval", s(&dir), "--episodes", "1"], &["run.json", "not a run description"]);
    fails_with(&["train", "--resume", s(&dir)], &["run.json"]);

    // --force never removes a file that is not a run directory.
    let file = scratch("force-onto-a-file").join("notes.txt");
    std::fs::write(&file, b"keep me").unwrap();
    fails_with(&["train", "pendulum", "--force", "--out", s(&file)], &["is a file, not a run directory"]);
    assert_eq!(std::fs::read(&file).unwrap(), b"keep me");
}

fn uav_out(args: &[&str]) -> Output {
    let args: Vec<String> = args.iter().map(|x| x.to_string()).collect();
    bounded(&args, Duration::from_secs(300))
}

#[test]
fn planner_files_bad_scenarios_and_q_tables_exit_2_naming_the_file() {
    let base = scratch("planner-files");
    let run = base.join("planner");
    ok(&["train", "planner", "--reward", "basic", "--episodes", "30", "--seed", "1", "--quiet", "--out", s(&run)]);
    ok(&["plan", "--scenario", "builtin:1", "--planner", "qlearning", "--policy", s(&run), "--json"]);
    let table = std::fs::read(run.join("qtable.bin")).unwrap();
    let plan = |policy: &Path| -> Vec<String> {
        ["plan", "--scenario", "builtin:1", "--planner", "qlearning", "--policy", s(policy)]
            .iter()
            .map(|x| x.to_string())
            .collect()
    };
    let mut flipped = table.clone();
    let mid = flipped.len() / 2;
    flipped[mid] ^= 0x08;
    std::fs::write(run.join("qtable.bin"), &flipped).unwrap();
    fails_with(&plan(&run).iter().map(String::as_str).collect::<Vec<_>>(), &["qtable.bin", "digest mismatch"]);
    std::fs::write(run.join("qtable.bin"), &table[..table.len() / 3]).unwrap();
    fails_with(&plan(&run).iter().map(String::as_str).collect::<Vec<_>>(), &["qtable.bin"]);
    fails_with(&plan(&base.join("nothing-here")).iter().map(String::as_str).collect::<Vec<_>>(), &["nothing-here"]);

    // Scenario files: missing, a directory, truncated JSON, a lattice no machine holds.
    let sc = base.join("scenario.json");
    fails_with(&["plan", "--scenario", s(&sc), "--planner", "astar"], &["scenario.json", "No such file"]);
    fails_with(&["plan", "--scenario", s(&base), "--planner", "astar"], &["planner-files"]);
    let full = ok(&["plan", "--scenario", "builtin:1", "--planner", "astar", "--json"]);
    assert!(full.contains("success"));
    let json = r#"{"bounds": {"min": [0, 0, 0], "max": [100, 100, 50]}, "start": [5, 5, 5], "goal": [95, 95, 45], "uav_radius": 0.5, "obstacles": []"#;
    std::fs::write(&sc, &json[..json.len() - 20]).unwrap();
    fails_with(&["plan", "--scenario", s(&sc), "--planner", "astar"], &["scenario.json", "JSON"]);
    std::fs::write(&sc, format!("{json}, \"uav_speed\": 0.001, \"dt\": 0.01}}")).unwrap();
    fails_with(&["plan", "--scenario", s(&sc), "--planner", "astar"], &["scenario.json", "uav_speed", "A* lattice"]);
    std::fs::write(&sc, format!("{json}, \"max_steps\": 4000000000}}")).unwrap();
    fails_with(&["plan", "--scenario", s(&sc), "--planner", "astar"], &["scenario.json", "max_steps", "1..=1000000"]);
}

#[test]
fn non_finite_and_unbounded_settings_are_refused_or_stop_the_run() {
    let base = scratch("settings");
    let run = base.join("run");
    let o = s(&run);
    for (kv, key) in [
        ("td3.actor_lr=nan", "td3.actor_lr"),
        ("td3.critic_lr=inf", "td3.critic_lr"),
        ("td3.gamma=nan", "td3.gamma"),
        ("train.noise.sigma=nan", "train.noise.sigma"),
    ] {
        fails_with(&["train", "pendulum", "--set", kv, "--out", o], &[key]);
    }
    // Ornstein-Uhlenbeck settings that make the noise non-finite or unstable.
    for bad in ["dt = inf", "theta = 1e30", "sigma = 1e300", "theta = 300.0"] {
        let file = base.join("noise.toml");
        let mut text = format!("[train.noise]\nkind = \"ornstein_uhlenbeck\"\n{bad}\n");
        for (k, v) in [("theta", "0.15"), ("sigma", "0.2"), ("dt", "0.01")] {
            if !bad.starts_with(k) {
                text.push_str(&format!("{k} = {v}\n"));
            }
        }
        std::fs::write(&file, text).unwrap();
        fails_with(
            &["train", "pendulum", "--algo", "ddpg", "--config", s(&file), "--out", o],
            &["train.noise", "theta dt <= 2"],
        );
    }
    // Seed lists beyond what can be run.
    fails_with(
        &["sweep", "--task", "pendulum", "--seeds", "0..18446744073709551615", "--out", o],
        &["--seeds", "at most 10000"],
    );
    fails_with(&["reproduce", "fig-5.3", "--seeds", "0..18446744073709551615", "--out", o], &["--seeds"]);
}
