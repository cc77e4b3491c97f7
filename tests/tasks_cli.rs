//! End to end: the thesis's path-following and formation tasks through `uav train`,
//! `uav eval`, `uav train --resume` and `uav reproduce`, run as processes.

use crate::common;

use std::path::{Path, PathBuf};

use common::{fails_with, ok};

fn scratch(name: &str) -> PathBuf {
    common::scratch("tasks_cli", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Six path-following episodes with learning from step 300 and checkpoints every 2,000
/// steps.
fn train_path_following(dir: &Path, algo: &str, seed: &str) {
    ok(&[
        "train",
        "path-following",
        "--algo",
        algo,
        "--seed",
        seed,
        "--episodes",
        "6",
        "--set",
        "train.learning_starts=300",
        "--set",
        "train.checkpoint_every=2000",
        "--set",
        "train.eval_every=0",
        "--set",
        "train.eval_episodes=1",
        "--quiet",
        "--out",
        s(dir),
    ]);
}

/// Twelve formation episodes of 4 s.
fn train_formation(dir: &Path, algo: &str, buffer: &str, seed: &str) {
    ok(&[
        "train",
        "formation",
        "--algo",
        algo,
        "--buffer",
        buffer,
        "--seed",
        seed,
        "--episodes",
        "12",
        "--set",
        "formation.episode_s=4",
        "--set",
        "train.learning_starts=100",
        "--set",
        "train.checkpoint_every=200",
        "--set",
        "train.eval_every=0",
        "--set",
        "train.eval_episodes=1",
        "--quiet",
        "--out",
        s(dir),
    ]);
}

fn bytes(dir: &Path, f: &str) -> Vec<u8> {
    std::fs::read(dir.join(f)).unwrap()
}

#[test]
fn path_following_runs_are_deterministic_and_evaluate_on_unseen_paths() {
    for algo in ["derb-ddpg", "ddpg", "dqn"] {
        let a = scratch(&format!("pf-a-{algo}"));
        let b = scratch(&format!("pf-b-{algo}"));
        train_path_following(&a, algo, "3");
        train_path_following(&b, algo, "3");
        assert_eq!(bytes(&a, "policy.safetensors"), bytes(&b, "policy.safetensors"), "{algo}");
        assert_eq!(bytes(&a, "metrics.csv"), bytes(&b, "metrics.csv"), "{algo}");
        let metrics = String::from_utf8(bytes(&a, "metrics.csv")).unwrap();
        let header = metrics.lines().next().unwrap();
        assert!(header.ends_with("mean_cross_track_error_m,max_cross_track_error_m,missions_completed"), "{header}");
        assert_eq!(metrics.lines().count(), 7, "{metrics}");
        // Every row has a success flag; DERB rows also carry the share of its second buffer.
        for row in metrics.lines().skip(1) {
            let f: Vec<&str> = row.split(',').collect();
            assert!(f[5] == "0" || f[5] == "1", "{row}");
            assert_eq!(f[8].is_empty(), algo != "derb-ddpg", "{row}");
        }
        let trace = a.join("trace.csv");
        let json = ok(&["eval", s(&a), "--scenario", "curve", "--episodes", "2", "--trace", s(&trace), "--json"]);
        let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
        assert_eq!(v["scenario"], "curve");
        let rate = v["success_rate"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&rate));
        let names: Vec<&str> = v["metrics"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
        assert_eq!(names, ["mean_cross_track_error_m", "max_cross_track_error_m", "missions_completed"]);
        for m in v["metrics"].as_array().unwrap() {
            assert!(m["mean"].as_f64().unwrap() <= m["worst"].as_f64().unwrap() + 1e-12, "{m}");
        }
        let trace = std::fs::read_to_string(&trace).unwrap();
        assert!(trace.starts_with("step,cross_track_m,path_heading_rad"), "{}", &trace[..80.min(trace.len())]);
        assert!(trace.lines().count() > 50);
    }
}

#[test]
fn path_following_resumes_to_the_uninterrupted_policy() {
    let full = scratch("pf-resume-full");
    let cut = scratch("pf-resume-cut");
    train_path_following(&full, "derb-ddpg", "5");
    train_path_following(&cut, "derb-ddpg", "5");
    let mut ckpts: Vec<String> = std::fs::read_dir(cut.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".ckpt"))
        .collect();
    ckpts.sort();
    assert!(ckpts.len() >= 2, "{ckpts:?}");
    // Go back to the older checkpoint, as if the run had died after writing it.
    std::fs::write(cut.join("checkpoints/latest"), &ckpts[0]).unwrap();
    std::fs::remove_file(cut.join("checkpoints").join(&ckpts[1])).unwrap();
    ok(&["train", "--resume", s(&cut), "--quiet"]);
    assert_eq!(bytes(&full, "policy.safetensors"), bytes(&cut, "policy.safetensors"));
    assert_eq!(bytes(&full, "metrics.csv"), bytes(&cut, "metrics.csv"));
}

#[test]
fn formation_trains_with_every_buffer_and_flies_the_scenarios() {
    for (algo, buffer) in [("td3", "per-dcrb"), ("td3", "per"), ("td3", "uniform"), ("ddpg", "uniform")] {
        let a = scratch(&format!("fm-{algo}-{buffer}"));
        let b = scratch(&format!("fm-{algo}-{buffer}-again"));
        train_formation(&a, algo, buffer, "2");
        train_formation(&b, algo, buffer, "2");
        assert_eq!(bytes(&a, "policy.safetensors"), bytes(&b, "policy.safetensors"), "{algo} {buffer}");
        let meta: serde_json::Value = serde_json::from_slice(&bytes(&a, "policy.json")).unwrap();
        // The policy acts for one follower.
        assert_eq!((meta["obs_dim"].as_u64(), meta["action_dim"].as_u64()), (Some(12), Some(3)));
        let metrics = String::from_utf8(bytes(&a, "metrics.csv")).unwrap();
        assert_eq!(metrics.lines().count(), 13);
        assert!(metrics.lines().next().unwrap().contains("steady_error_m,f1_steady_error_m"));
    }
    let dir = scratch("fm-td3-per-dcrb");
    train_formation(&dir, "td3", "per-dcrb", "2");
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(config.contains("kind = \"per-dcrb\""), "{config}");
    for scenario in ["scenario-1", "scenario-2"] {
        let trace = dir.join(format!("{scenario}.csv"));
        let json = ok(&["eval", s(&dir), "--scenario", scenario, "--episodes", "1", "--trace", s(&trace), "--json"]);
        let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
        let names: Vec<&str> = v["metrics"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap()).collect();
        assert!(names.contains(&"time_to_formation_s") && names.contains(&"f4_steady_error_m"), "{names:?}");
        let trace = std::fs::read_to_string(&trace).unwrap();
        assert!(trace.lines().next().unwrap().contains("f1_err_m"));
    }
}

#[test]
fn bad_combinations_and_values_exit_2_naming_them() {
    let o = scratch("bad");
    let out = s(&o);
    fails_with(&["train", "path-following", "--algo", "td3", "--out", out], &["td3", "derb-ddpg, ddpg, dqn"]);
    fails_with(&["train", "path-following", "--algo", "ddpg", "--buffer", "derb", "--out", out], &["derb-ddpg"]);
    fails_with(&["train", "path-following", "--algo", "derb-ddpg", "--buffer", "per", "--out", out], &["derb"]);
    fails_with(&["train", "formation", "--buffer", "derb", "--out", out], &["--buffer", "derb", "mean_cross_track_error_m", "formation does not report"]);
    fails_with(&["train", "formation", "--buffer", "fifo", "--out", out], &["fifo", "uniform, per, derb, per-dcrb"]);
    fails_with(&["train", "formation", "--algo", "dqn", "--out", out], &["dqn", "td3, ddpg"]);
    fails_with(&["train", "pendulum", "--buffer", "derb", "--out", out], &["derb"]);
    fails_with(&["train", "pendulum", "--algo", "sac", "--buffer", "per", "--out", out], &["--buffer", "per", "sac", "no TD errors"]);
    fails_with(
        &[
            "train",
            "formation",
            "--set",
            "formation.formation.offsets_m=[[-1,1,0],[-1,-1,0],[-20,20,0],[-20,-20,0]]",
            "--out",
            out,
        ],
        &["offsets_m", "apart"],
    );
    fails_with(
        &["train", "path-following", "--algo", "dqn", "--set", "path_following.dqn_actions=0", "--out", out],
        &["dqn_actions"],
    );
    fails_with(
        &["train", "path-following", "--set", "path_following.max_cross_track_m=-1", "--out", out],
        &["max_cross_track_m"],
    );
    let run = scratch("bad-run");
    train_path_following(&run, "ddpg", "1");
    fails_with(&["eval", s(&run), "--scenario", "spiral"], &["spiral", "training, curve, complex"]);
    fails_with(&["reproduce", "fig-4.4", "--seeds", "5..2", "--out", out], &["--seeds"]);
    fails_with(&["reproduce", "table-4.1", "--variants", "td3:derb", "--out", out], &["td3:per-dcrb"]);
    fails_with(&["reproduce", "table-4.1", "--episodes", "50", "--out", out], &[">= 200"]);
}

fn png_ok(path: &Path) {
    let b = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&b[1..4], b"PNG", "{}", path.display());
    assert!(b.len() > 10_000, "{}: {} bytes", path.display(), b.len());
}

#[test]
fn reproductions_write_their_tables_and_plots() {
    let out = scratch("fig-4.4");
    let text = ok(&["reproduce", "fig-4.4", "--seeds", "0", "--episodes", "3", "--jobs", "2", "--out", s(&out)]);
    for algo in ["dqn", "ddpg", "derb-ddpg"] {
        assert!(text.contains(algo), "{text}");
        assert!(out.join("runs").join(format!("{algo}__0")).join("policy.safetensors").is_file());
    }
    assert!(text.contains("thesis") && text.contains("1500"), "{text}");
    assert!(text.contains("deterministic evaluations") && text.contains("guidance baseline vector-field"), "{text}");
    let csv = std::fs::read_to_string(out.join("fig-4.4.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 3, "{csv}");
    assert!(csv.lines().next().unwrap().ends_with(",eval_success_mean,eval_success_min,eval_success_max"), "{csv}");
    // The run's last episode is evaluated deterministically: its row carries the rate.
    for row in csv.lines().filter(|l| l.split(',').nth(1) == Some("3")) {
        let rate: f64 = row.split(',').nth(11).unwrap().parse().unwrap_or_else(|_| panic!("{row}"));
        assert!((0.0..=1.0).contains(&rate), "{row}");
    }
    let evals = std::fs::read_to_string(out.join("runs/ddpg__0/evaluations.csv")).unwrap();
    assert!(evals.starts_with("step,mean_return,std_return,returns,episode,success_rate\n"), "{evals}");
    png_ok(&out.join("fig-4.4-4.6.png"));
    png_ok(&out.join("fig-4.7-4.8.png"));
    // A second invocation reuses the complete runs.
    let again = common::uav(&["reproduce", "fig-4.4", "--seeds", "0", "--episodes", "3", "--out", s(&out)]);
    assert!(again.status.success());
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert_eq!(stderr.matches(": reused").count(), 3, "{stderr}");

    let out = scratch("table-4.1");
    let text = ok(&[
        "reproduce",
        "table-4.1",
        "--seeds",
        "0",
        "--episodes",
        "200",
        "--variants",
        "td3:per-dcrb,ddpg:uniform",
        "--set",
        "formation.episode_s=1",
        "--set",
        "train.learning_starts=100",
        "--out",
        s(&out),
    ]);
    assert!(text.contains("Table 4.1") && text.contains("td3 + per-dcrb") && text.contains("ddpg + uniform"), "{text}");
    assert!(text.contains("pd law") && text.contains("rate"), "{text}");
    let csv = std::fs::read_to_string(out.join("table-4.1.csv")).unwrap();
    // Two runs x three cases x one 200-episode row.
    assert_eq!(csv.lines().count(), 1 + 2 * 3, "{csv}");
    png_ok(&out.join("fig-4.11.png"));
    png_ok(&out.join("scenarios.png"));
}

#[test]
fn bench_tasks_trains_each_task_as_uav_train_does_and_reports_its_pace() {
    let text = ok(&["bench", "tasks", "--episodes", "2"]);
    let mut lines = text.lines();
    assert!(lines.next().is_some_and(|l| l.starts_with("machine: ") && l.contains("logical cores")), "{text}");
    for task in ["path-following", "formation"] {
        let row = lines.next().unwrap_or_default();
        assert!(row.starts_with(task), "{text}");
        assert!(row.contains(" 2 episodes") && row.contains(&format!("(uav train {task} --seed 0 --episodes 2)")), "{row}");
        let words: Vec<&str> = row.split_whitespace().collect();
        let steps: u64 = words[words.iter().position(|w| *w == "steps").unwrap() - 1].parse().unwrap();
        assert!(steps > 0, "{row}");
    }
    fails_with(&["bench", "tasks", "--tasks", "hover"], &["'--tasks'", "path-following, formation"]);
    fails_with(&["bench", "tasks", "--episodes", "0"], &["'--episodes'"]);
}
