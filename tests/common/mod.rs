//! What the end-to-end tests share: running the `uav` binary and checking its outcome.
//! Each test target uses a part of it.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

/// Runs `uav` with `args`, no standard input.
pub fn uav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_uav")).args(args).stdin(Stdio::null()).output().expect("the uav binary runs")
}

/// Runs `uav`, asserts it succeeded and returns its standard output.
pub fn ok(args: &[&str]) -> String {
    let out = uav(args);
    assert!(out.status.success(), "uav {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs `uav`, asserts it exited with code 2 (bad input) and that its message contains
/// every needle.
pub fn fails_with(args: &[&str], needles: &[&str]) {
    let out = uav(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "uav {args:?} should exit 2: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "uav {args:?}: message lacks '{n}': {stderr}");
    }
}

/// A fresh, empty directory `group/name` under the target's scratch folder.
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(group).join(name);
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A path as the `&str` argument a command line takes.
pub fn s(p: &std::path::Path) -> &str {
    p.to_str().expect("test paths are UTF-8")
}

/// The `status.json` of run directory `dir`.
pub fn status(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("status.json")).expect("status.json exists"))
        .expect("status.json is JSON")
}

/// Starts `uav` with `args` in the background: no standard input, its standard output
/// and error piped.
pub fn spawn<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_uav"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the uav binary starts")
}
