//! End to end: the fault-tolerant controllers of chapter 5 through `uav train ftc`,
//! `uav eval RUN_DIR --fault ...` and `uav reproduce fig-5.3`, run as processes at a tiny
//! budget (episodes of 15 s, two of them per agent).

use crate::common;

use std::path::{Path, PathBuf};

use common::{fails_with, ok};

fn scratch(name: &str) -> PathBuf {
    common::scratch("ftc_cli", name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const TINY: [&str; 12] = [
    "--episodes",
    "2",
    "--set",
    "ftc.episode_steps=300",
    "--set",
    "ftc.faults.healthy_episodes=1",
    "--set",
    "train.learning_starts=100",
    "--set",
    "train.eval_every=0",
    "--set",
    "train.eval_episodes=1",
];

fn train(dir: &Path, seed: &str, extra: &[&str]) {
    let mut args = vec!["train", "ftc", "--algo", "sac", "--seed", seed, "--quiet", "--out", s(dir)];
    args.extend_from_slice(&TINY);
    args.extend_from_slice(extra);
    let stdout = ok(&args);
    assert!(stdout.contains(s(dir)), "{stdout}");
}

fn bytes(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn same_seed_same_policy_bytes_for_both_agents() {
    let (a, b, c) = (scratch("det_a"), scratch("det_b"), scratch("det_c"));
    train(&a, "3", &[]);
    train(&b, "3", &[]);
    train(&c, "4", &[]);
    for axis in ["lon", "lat"] {
        let pa = bytes(a.join(axis).join("policy.safetensors"));
        assert_eq!(pa, bytes(b.join(axis).join("policy.safetensors")), "{axis}");
        assert_ne!(pa, bytes(c.join(axis).join("policy.safetensors")), "{axis}");
        assert!(std::fs::read_to_string(a.join(axis).join("status.json")).unwrap().contains("complete"));
    }
    let kind: serde_json::Value = serde_json::from_slice(&bytes(a.join("run.json"))).unwrap();
    assert_eq!(kind["kind"], "group");
    assert_eq!(kind["members"], serde_json::json!([["lon", "ftc-lon"], ["lat", "ftc-lat"]]));
    let config = std::fs::read_to_string(a.join("lat").join("config.toml")).unwrap();
    assert!(config.contains("robust_terms = true"), "{config}");
}

#[test]
fn eval_prints_every_channel_for_sac_and_pid() {
    let dir = scratch("eval");
    train(&dir, "0", &[]);
    for fault in ["none", "loe", "rudder-stuck", "aileron:loe=0.5+rudder:stuck=2"] {
        let out = ok(&["eval", s(&dir), "--fault", fault, "--json"]);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        let members = v["members"].as_array().unwrap();
        assert_eq!(members.len(), 2, "{out}");
        for (m, (name, channels)) in members.iter().zip([("lon", &["h_m"][..]), ("lat", &["psi_deg", "phi_deg"][..])]) {
            assert_eq!(m[0], name);
            let e = &m[1];
            assert_eq!(e["scenario"], fault);
            assert_eq!(e["baselines"][0]["controller"], "pid", "{e}");
            for who in [e, &e["baselines"][0]] {
                for c in channels {
                    for key in ["rmse", "max_error", "rmse_late", "recovery_time", "max_transient"] {
                        let unit = if key == "recovery_time" { "s" } else { c.rsplit('_').next().unwrap() };
                        let name = format!("{key}_{}_{unit}", c.split('_').next().unwrap());
                        let x = who["metrics"].as_array().unwrap().iter().find(|x| x["name"] == name.as_str());
                        let x = x.unwrap_or_else(|| panic!("{name} in {who}"))["mean"].as_f64().unwrap();
                        assert!(x.is_finite() && x >= 0.0, "{name} {x}");
                    }
                }
            }
        }
    }
    let text = ok(&["eval", s(&dir), "--fault", "loe"]);
    assert!(text.contains("recovery_time_psi_s") && text.contains("== lat") && text.contains("pid"), "{text}");
    // Drawn references: 20 episodes by default, each its own references (so its own return),
    // the same ones for the policy and the PID, and the same again for the same seed.
    let drawn = |seed: &str| {
        let out = ok(&["eval", s(&dir.join("lat")), "--fault", "loe", "--references", "random", "--seed", seed, "--json"]);
        serde_json::from_str::<serde_json::Value>(&out).unwrap()
    };
    let v = drawn("1000000");
    assert_eq!((&v["scenario"], &v["seed"]), (&serde_json::json!("loe@random"), &serde_json::json!(1000000)));
    // However it is spelt, a drawn scenario flies 20 episodes from seed 1000000 by default.
    let lat = dir.join("lat");
    for spelt in [&["--fault", "loe", "--references", "random"][..], &["--scenario", "loe@random"][..]] {
        let mut args = vec!["eval", s(&lat), "--json", "--no-log"];
        args.extend_from_slice(spelt);
        let d: serde_json::Value = serde_json::from_str(&ok(&args)).unwrap();
        assert_eq!(d["returns"], v["returns"], "{spelt:?}");
        assert_eq!(d["seed"], 1000000, "{spelt:?}");
    }
    let returns = v["returns"].as_array().unwrap();
    assert_eq!(returns.len(), 20);
    assert!(returns.iter().any(|r| *r != returns[0]), "{returns:?}");
    assert_eq!(v["baselines"][0]["returns"].as_array().unwrap().len(), 20);
    assert_eq!(drawn("1000000")["returns"], v["returns"]);
    assert_ne!(drawn("2000000")["returns"], v["returns"]);
    // A sub-run is an ordinary run; its scenario is a fault.
    let text = ok(&["eval", s(&dir.join("lat")), "--scenario", "rudder-stuck", "--episodes", "1"]);
    assert!(text.contains("rmse_psi_deg"), "{text}");
}

#[test]
fn the_ablation_leaves_the_robust_terms_out() {
    let dir = scratch("ablation");
    train(&dir, "0", &["--robust-terms", "false"]);
    // lon: 5.18 without η_e, θ, h' and the altitude reference's rate.
    for (axis, dim) in [("lon", 7), ("lat", 9)] {
        let meta: serde_json::Value = serde_json::from_slice(&bytes(dir.join(axis).join("policy.json"))).unwrap();
        assert_eq!(meta["obs_dim"], dim, "{axis}");
    }
    let out = ok(&["eval", s(&dir), "--json"]);
    assert!(out.contains("\"controller\":\"sac-no-robust\""), "{out}");
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let dir = scratch("bad");
    train(&dir, "0", &[]);
    fails_with(&["eval", s(&dir), "--fault", "engine-fire"], &["unknown fault", "rudder-stuck"]);
    fails_with(&["eval", s(&dir), "--fault", "flap:stuck=5"], &["\"flap\"", "no such actuator", "aileron"]);
    fails_with(&["eval", s(&dir), "--fault", "rudder:loe=2"], &["bad value", "[0, 1]"]);
    fails_with(&["eval", s(&dir), "--fault", "loe", "--references", "wild"], &["--references", "\"wild\"", "evaluation", "random"]);
    fails_with(&["eval", s(&dir), "--scenario", "loe@random", "--references", "evaluation"], &["'--references'", "loe@random"]);
    let pendulum = scratch("bad_refs_pendulum");
    ok(&["train", "pendulum", "--steps", "300", "--out", s(&pendulum), "--set", "train.learning_starts=100"]);
    fails_with(&["eval", s(&pendulum), "--references", "random"], &["--references", "pendulum", "ftc-lat"]);
    fails_with(&["eval", s(&pendulum), "--references", "evaluation"], &["--references", "no references to choose"]);
    fails_with(&["train", "pendulum", "--robust-terms", "false"], &["--robust-terms", "ftc-lon", "pendulum"]);
    fails_with(
        &["train", "ftc", "--set", "ftc.faults.custom=[{actuator = \"flap\", kind = \"stuck\", value = 1.0}]"],
        &["ftc.faults.custom[0].actuator", "elevator, throttle, aileron, rudder"],
    );
    // One agent of the controller is evaluated alone, beside the PID's longitudinal loop.
    let one = ok(&["eval", s(&dir.join("lon")), "--fault", "loe", "--no-log"]);
    assert!(one.starts_with("policy:") && one.contains("pid:") && !one.contains("== lat"), "{one}");
    fails_with(&["reproduce", "fig-5.3", "--episodes", "0", "--out", s(&scratch("bad_repro"))], &["--episodes"]);
}

#[test]
fn reproduce_writes_the_figures_and_quotes_the_thesis() {
    let out_dir = scratch("repro");
    let mut args = vec!["reproduce", "fig-5.3", "--seeds", "0", "--episodes", "2", "--jobs", "2", "--out", s(&out_dir)];
    for set in ["ftc.episode_steps=300", "train.learning_starts=100", "train.eval_every=0", "train.eval_episodes=1"] {
        args.extend_from_slice(&["--set", set]);
    }
    let text = ok(&args);
    assert!(text.contains("thesis: Fig. 5.4") && text.contains("after it (RMSE late) better"), "{text}");
    // The peer is opt-in; the report says how to add it.
    assert!(text.contains("sb3-sac: not run (pass --peer sb3"), "{text}");
    assert!(text.contains("== rudder:stuck=2.03 =="), "{text}");
    // The held-out check: drawn references, each figure a mean over 20 episodes.
    assert!(text.contains("== loe@random ==") && text.contains("the mean over 20 episodes"), "{text}");
    for f in [
        "fig-5.3.png",
        "fig-5.4.png",
        "fig-5.5.png",
        "fig-5.5-trim.png",
        "fig-5.6.png",
        "fig-5.3-summary.csv",
        "summary.json",
    ] {
        assert!(out_dir.join(f).is_file(), "{f}");
    }
    let csv = std::fs::read_to_string(out_dir.join("fig-5.3-summary.csv")).unwrap();
    // (4 scenarios + 2 held-out) x (3 variants + PID) x 3 channels.
    assert_eq!(csv.lines().count(), 1 + 72, "{csv}");
    assert_eq!(csv.lines().filter(|l| l.starts_with("none@random,pid,,psi,deg,20,")).count(), 1, "{csv}");
    // The thesis-literal variant trained from its own preset.
    let thesis = std::fs::read_to_string(out_dir.join("runs/sac-thesis__0/lat/config.toml")).unwrap();
    assert!(thesis.contains("preset = \"thesis\"") && thesis.contains("action_repeat = 1"), "{thesis}");
    let tuned = std::fs::read_to_string(out_dir.join("runs/sac__0/lat/config.toml")).unwrap();
    assert!(tuned.contains("preset = \"tuned\"") && tuned.contains("action_repeat = 4"), "{tuned}");
    fails_with(&["reproduce", "fig-5.3", "--peer", "cleanrl", "--out", s(&scratch("bad_peer"))], &["--peer", "sb3"]);
    // A second run reuses every complete run.
    let again = ok(&args);
    assert!(again.contains("every run was reused"), "{again}");
}
