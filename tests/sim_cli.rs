//! End to end: the `uav sim` command, run as a process, for every model.

use crate::common;

use std::path::PathBuf;

use common::{ok as run_ok, uav};

fn out_path(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sim_cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Reads a CSV written by `uav sim`: the header and the rows as numbers.
fn read_csv(path: &PathBuf) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap_or_else(|_| panic!("bad value {v}"))).collect())
        .collect();
    for r in &rows {
        assert_eq!(r.len(), header.len());
        assert!(r.iter().all(|v| v.is_finite()), "non-finite value in {path:?}");
    }
    (header, rows)
}

fn column(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    rows.iter().map(|r| r[i]).collect()
}

#[test]
fn every_model_and_scenario_writes_a_csv() {
    let cases: &[(&str, &[&str])] = &[
        ("quadrotor", &["hover", "waypoint"]),
        ("fixed-wing-lateral", &["yaw-step"]),
        ("fixed-wing-lon", &["altitude-step"]),
        ("fixed-wing-lat", &["heading-step"]),
        ("formation", &["circle", "sine", "random-2d", "random-3d", "growing-circle"]),
    ];
    for (model, scenarios) in cases {
        for scenario in *scenarios {
            let path = out_path(&format!("{model}-{scenario}.csv"));
            let p = path.to_str().unwrap();
            run_ok(&["sim", model, "--scenario", scenario, "--duration", "5", "--out", p]);
            let (header, rows) = read_csv(&path);
            assert_eq!(header[0], "t_s", "{model}/{scenario}");
            let t = column(&header, &rows, "t_s");
            assert!(t.len() > 10, "{model}/{scenario}: {} rows", t.len());
            assert!(t.windows(2).all(|w| w[1] > w[0]), "{model}/{scenario}: time not increasing");
            assert!((t.last().unwrap() - 5.0).abs() < 0.1, "{model}/{scenario}: ends at {}", t.last().unwrap());
        }
    }
}

#[test]
fn quadrotor_hover_holds_its_setpoint() {
    let path = out_path("hover-check.csv");
    run_ok(&["sim", "quadrotor", "--scenario", "hover", "--duration", "10", "--out", path.to_str().unwrap()]);
    let (header, rows) = read_csv(&path);
    let x = column(&header, &rows, "x_m");
    let y = column(&header, &rows, "y_m");
    let z = column(&header, &rows, "z_m");
    let n = x.len();
    // The last second stays within 5 cm of where it settled.
    let tail = n - n / 10;
    for i in tail..n {
        let d = ((x[i] - x[n - 1]).powi(2) + (y[i] - y[n - 1]).powi(2) + (z[i] - z[n - 1]).powi(2)).sqrt();
        assert!(d < 0.05, "drifted {d} m at row {i}");
    }
}

#[test]
fn same_seed_gives_the_same_bytes() {
    let a = out_path("det-a.csv");
    let b = out_path("det-b.csv");
    for p in [&a, &b] {
        run_ok(&[
            "sim",
            "formation",
            "--scenario",
            "random-3d",
            "--seed",
            "7",
            "--duration",
            "20",
            "--out",
            p.to_str().unwrap(),
        ]);
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let c = out_path("det-c.csv");
    run_ok(&[
        "sim",
        "formation",
        "--scenario",
        "random-3d",
        "--seed",
        "8",
        "--duration",
        "20",
        "--out",
        c.to_str().unwrap(),
    ]);
    assert_ne!(std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap());
}

#[test]
fn a_fault_changes_the_lateral_response() {
    let healthy = out_path("lat-healthy.csv");
    let faulty = out_path("lat-stuck.csv");
    run_ok(&["sim", "fixed-wing-lat", "--duration", "30", "--out", healthy.to_str().unwrap()]);
    run_ok(&[
        "sim",
        "fixed-wing-lat",
        "--duration",
        "30",
        "--fault",
        "stuck",
        "--fault-actuator",
        "rudder",
        "--fault-time",
        "10",
        "--fault-value",
        "5",
        "--out",
        faulty.to_str().unwrap(),
    ]);
    let (h, rh) = read_csv(&healthy);
    let (f, rf) = read_csv(&faulty);
    let t = column(&h, &rh, "t_s");
    let dr_h = column(&h, &rh, "delta_r_rad");
    let dr_f = column(&f, &rf, "delta_r_rad");
    for i in 0..t.len() {
        if t[i] < 10.0 - 1e-9 {
            assert_eq!(dr_h[i], dr_f[i], "before the fault both runs are identical (t = {})", t[i]);
        } else if t[i] > 10.0 + 1e-9 {
            assert!(
                (dr_f[i] - 5f64.to_radians()).abs() < 1e-12,
                "rudder stuck at 5 deg, got {} at t = {}",
                dr_f[i],
                t[i]
            );
        }
    }
}

#[test]
fn bad_options_exit_2_and_name_the_option() {
    let cases: &[(&[&str], &str)] = &[
        (&["sim", "quadrotor", "--scenario", "loop"], "--scenario"),
        (&["sim", "quadrotor", "--duration", "-1"], "--duration"),
        (&["sim", "quadrotor", "--fault", "loe"], "--fault"),
        (&["sim", "fixed-wing-lon", "--fault", "loe", "--fault-actuator", "rudder"], "--fault-actuator"),
        (&["sim", "fixed-wing-lat", "--fault", "loe", "--fault-value", "1.5"], "--fault-value"),
        (&["sim", "submarine"], "submarine"),
        (&["sim", "quadrotor", "--seed", "x"], "--seed"),
    ];
    for (args, needle) in cases {
        let out = uav(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "uav {args:?}: {stderr}");
        assert!(stderr.contains(needle), "uav {args:?}: message does not name {needle}: {stderr}");
    }
}

#[test]
fn help_explains_every_option() {
    let out = uav(&["sim", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    for opt in
        ["--scenario", "--duration", "--seed", "--out", "--fault", "--fault-actuator", "--fault-time", "--fault-value"]
    {
        assert!(text.contains(opt), "--help lacks {opt}");
    }
    for model in ["quadrotor", "fixed-wing-lateral", "fixed-wing-lon", "fixed-wing-lat", "formation"] {
        assert!(text.contains(model), "--help lacks {model}");
    }
}
