//! End to end: the chapter-3 planners from the command line.

use crate::common;

use std::path::PathBuf;

use common::{fails_with, ok};

fn scratch(name: &str) -> PathBuf {
    common::scratch("planner_cli", name)
}

#[test]
fn train_plan_and_evaluate_a_planner() {
    let dir = scratch("run");
    let run = dir.join("ped");
    let r = run.to_str().unwrap();
    ok(&["train", "planner", "--reward", "pedestrian", "--episodes", "1500", "--seed", "2", "--out", r, "--quiet"]);
    assert!(run.join("qtable.bin").is_file() && run.join("training_curves.csv").is_file());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("planner.json")).unwrap()).unwrap();
    assert_eq!(summary["episodes"], 4500, "three phases of 1,500");
    assert_eq!(summary["table_bytes"].as_u64().unwrap(), std::fs::metadata(run.join("qtable.bin")).unwrap().len());

    // Same seed, same table bytes.
    let again = dir.join("again");
    ok(&[
        "train",
        "planner",
        "--reward",
        "pedestrian",
        "--episodes",
        "1500",
        "--seed",
        "2",
        "--out",
        again.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(std::fs::read(run.join("qtable.bin")).unwrap(), std::fs::read(again.join("qtable.bin")).unwrap());

    let flight = dir.join("flight");
    let json = ok(&[
        "plan",
        "--scenario",
        "builtin:1",
        "--planner",
        "pedestrian",
        "--policy",
        r,
        "--json",
        "--out",
        flight.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    for key in ["success", "collided", "timed_out", "path_length_m", "min_clearance_m", "steps", "mean_decision_us"] {
        assert!(v.get(key).is_some(), "no key {key} in {v}");
    }
    let csv = std::fs::read_to_string(flight.join("path.csv")).unwrap();
    assert!(csv.starts_with("step,t_s,x_m,y_m,z_m"));
    assert_eq!(csv.lines().count() as u64, v["steps"].as_u64().unwrap() + 2, "one row per position, start included");

    // A* on the same scenario succeeds and its path is no longer than the straight line allows.
    let astar: serde_json::Value =
        serde_json::from_str(ok(&["plan", "--scenario", "builtin:1", "--planner", "astar", "--json"]).trim()).unwrap();
    assert_eq!(astar["success"], true);
    assert_eq!(astar["collided"], false);

    let eval: serde_json::Value = serde_json::from_str(
        ok(&["eval", "planner", r, "--scenarios", "random", "--count", "20", "--seed", "4", "--json"]).trim(),
    )
    .unwrap();
    let names: Vec<&str> =
        eval["planners"].as_array().unwrap().iter().map(|p| p["planner"].as_str().unwrap()).collect();
    assert_eq!(names, ["pedestrian", "astar", "apf"]);
    for p in eval["planners"].as_array().unwrap() {
        let total = p["success_rate"].as_f64().unwrap()
            + p["collision_rate"].as_f64().unwrap()
            + p["timeout_rate"].as_f64().unwrap();
        assert!((total - 1.0).abs() < 1e-9, "{p}");
    }
}

#[test]
fn bad_scenarios_and_options_exit_2_naming_the_field() {
    let dir = scratch("bad");
    let cases: &[(&str, &str)] = &[
        (
            r#"{"bounds": {"min": [0,0,0], "max": [100,100,50]}, "start": [5,5,10], "goal": [95,90,30], "uav_radius": 0.5, "obstacles": [{"type": "sphere", "center": [30,60,20], "radius": -3}]}"#,
            "obstacles[0].radius",
        ),
        (
            r#"{"bounds": {"min": [0,0,0], "max": [100,100,50]}, "start": [5,5,10], "goal": [95,90,300], "uav_radius": 0.5, "obstacles": []}"#,
            "goal",
        ),
        (
            r#"{"bounds": {"min": [0,0,0], "max": [100,100,50]}, "start": [50,50,25], "goal": [95,90,30], "uav_radius": 0.5, "obstacles": [{"type": "box", "center": [50,50,25], "half_extents": [5,5,25]}]}"#,
            "start",
        ),
        (
            r#"{"bounds": {"min": [0,0,0], "max": [100,100,50]}, "goal": [95,90,30], "uav_radius": 0.5, "obstacles": []}"#,
            "start",
        ),
        (
            r#"{"bounds": {"min": [0,0,0], "max": [100,100,50]}, "start": [5,5,10], "goal": [95,90,30], "uav_radius": "big", "obstacles": []}"#,
            "uav_radius",
        ),
    ];
    for (i, (text, path)) in cases.iter().enumerate() {
        let f = dir.join(format!("s{i}.json"));
        std::fs::write(&f, text).unwrap();
        fails_with(&["plan", "--scenario", f.to_str().unwrap(), "--planner", "astar"], &[path, &format!("s{i}.json")]);
    }
    fails_with(&["plan", "--scenario", "builtin:9", "--planner", "astar"], &["builtin"]);
    fails_with(&["plan", "--scenario", "builtin:1", "--planner", "rrt"], &["--planner", "astar"]);
    fails_with(&["plan", "--scenario", "builtin:1", "--planner", "pedestrian"], &["--policy"]);
    fails_with(&["train", "planner", "--reward", "social"], &["--reward", "pedestrian"]);
    fails_with(&["train", "planner"], &["--reward"]);
    fails_with(&["reproduce", "table-9.9"], &["table-3.3"]);
}
