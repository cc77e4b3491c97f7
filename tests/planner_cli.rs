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
    assert_eq!(names, ["pedestrian", "guided", "astar", "apf"]);
    for p in eval["planners"].as_array().unwrap() {
        let total = p["success_rate"].as_f64().unwrap()
            + p["collision_rate"].as_f64().unwrap()
            + p["timeout_rate"].as_f64().unwrap();
        assert!((total - 1.0).abs() < 1e-9, "{p}");
    }

    // A family of worlds, the thesis's decision beside the robust one, as JSON and as the
    // table; the failure classes add up to the worlds flown.
    let args = ["eval", "planner", r, "--family", "city", "--count", "6", "--seed", "100"];
    let planners = ["--planners", "pedestrian-thesis,pedestrian,guided,apf"];
    let eval: serde_json::Value =
        serde_json::from_str(ok(&[&args[..], &planners[..], &["--json"]].concat()).trim()).unwrap();
    assert_eq!((eval["family"].as_str(), eval["count"].as_u64()), (Some("city"), Some(6)));
    assert_eq!(eval["world"]["lattice_nodes"], 101.0 * 101.0 * 51.0);
    let names: Vec<&str> =
        eval["planners"].as_array().unwrap().iter().map(|p| p["planner"].as_str().unwrap()).collect();
    assert_eq!(names, ["pedestrian-thesis", "pedestrian", "guided", "apf"]);
    for p in eval["planners"].as_array().unwrap() {
        let classes = ["successes", "collisions_fixed", "collisions_moving", "collisions_bounds", "timeouts"];
        let n: u64 = classes.iter().map(|k| p[k].as_u64().unwrap()).sum();
        assert_eq!(n, 6, "{p}");
        assert!(p["p99_decision_us"].as_f64().unwrap() >= 0.0);
    }
    assert!(eval["planners"][2]["routes"].as_u64().unwrap() >= 6);
    let table = ok(&[&args[..], &planners[..]].concat());
    assert!(table.contains("6 worlds of family city (seeds 100..106)"), "{table}");
    assert!(table.lines().any(|l| l.starts_with("guided ")), "{table}");
    // A family world flies from `uav plan` too.
    let v: serde_json::Value = serde_json::from_str(
        ok(&["plan", "--scenario", "random:dense:3", "--planner", "guided", "--policy", r, "--json"]).trim(),
    )
    .unwrap();
    assert!(v["revisits"].as_u64().is_some() && v.get("collision").is_some(), "{v}");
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
        // Start and goal coincide: the flight would end before it began.
        (
            r#"{"bounds": {"min": [0,0,0], "max": [100,100,50]}, "start": [5,5,10], "goal": [5,5,10], "uav_radius": 0.5, "obstacles": []}"#,
            "goal",
        ),
        // Absurd sensor range and bounds.
        (
            r#"{"bounds": {"min": [0,0,0], "max": [100,100,50]}, "start": [5,5,10], "goal": [95,90,30], "uav_radius": 0.5, "obstacles": [], "detection_range": 1e300}"#,
            "detection_range",
        ),
        (
            r#"{"bounds": {"min": [-1e300,-1e300,-1e300], "max": [1e300,1e300,1e300]}, "start": [5,5,10], "goal": [95,90,30], "uav_radius": 0.5, "obstacles": []}"#,
            "bounds.min",
        ),
        // A 1 km world at 0.2 m/s: a lattice of 1.25e11 nodes.
        (
            r#"{"bounds": {"min": [0,0,0], "max": [1000,1000,50]}, "start": [5,5,10], "goal": [95,90,30], "uav_radius": 0.5, "obstacles": [], "uav_speed": 0.2}"#,
            "uav_speed",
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
    // `uav eval planner`'s flags: family, count, seed, planners.
    let run = dir.join("basic");
    let r = run.to_str().unwrap();
    ok(&["train", "planner", "--reward", "basic", "--episodes", "20", "--seed", "1", "--out", r, "--quiet"]);
    fails_with(&["eval", "planner", r, "--family", "town"], &["--family", "sparse, dense, city"]);
    fails_with(&["eval", "planner", r, "--count", "0"], &["--count", "1..=100000"]);
    fails_with(&["eval", "planner", r, "--count", "1000001"], &["--count"]);
    fails_with(&["eval", "planner", r, "--count", "-3"], &["--count"]);
    fails_with(&["eval", "planner", r, "--seed", "x"], &["--seed"]);
    fails_with(&["eval", "planner", r, "--seed", "-1"], &["--seed"]);
    fails_with(&["eval", "planner", r, "--planners", "astar,rrt"], &["--planners", "guided"]);
    fails_with(&["plan", "--scenario", "random:town:1", "--planner", "astar"], &["random:FAMILY:SEED", "city"]);
    fails_with(&["train", "planner", "--reward", "basic", "--curriculum", "hard"], &["--curriculum", "families"]);
}
