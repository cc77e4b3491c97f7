//! The files and the text of `uav reproduce fig-5.3`: the summary CSV, the tracking traces
//! and figures of Figs. 5.3-5.6, the report beside the thesis's findings.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::fig_5_3::{CONTROLLERS, ChannelRow, Flight, Report, ScenarioRow, TrainedRun};
use crate::error::Result;
use crate::plot::{self, Panel, Series};
use crate::stats::mean_sd;

const FIGS: [(&str, &str); 4] = [
    ("fig-5.3", "Fig. 5.3 no fault"),
    ("fig-5.4", "Fig. 5.4 LOE at 10 s"),
    ("fig-5.5", "Fig. 5.5 rudder stuck 5 deg"),
    ("fig-5.5-trim", "rudder stuck at the largest trimmable angle"),
];

fn series(label: &str, t: &[f64], v: impl Iterator<Item = f64>) -> Series {
    Series { label: label.into(), points: t.iter().copied().zip(v).collect(), band: None }
}

fn tracking_panels(flights: &[Flight], with: &[&str], actuators: bool) -> Vec<Panel> {
    let chan = [("psi (deg)", true, 0), ("phi (deg)", true, 1), ("h (m)", false, 0)];
    let mut panels = Vec::new();
    // The reference comes last so that each controller has the same colour in every panel.
    for (name, lat, i) in chan {
        let mut p = Panel { title: name.into(), x_label: "t (s)".into(), y_label: name.into(), ..Default::default() };
        for f in flights.iter().filter(|f| with.contains(&f.controller.as_str())) {
            let a = if lat { &f.lat } else { &f.lon };
            p.series.push(series(&f.controller, &a.t, a.meas.iter().map(|m| m[i])));
        }
        if let Some(f) = flights.first() {
            let a = if lat { &f.lat } else { &f.lon };
            p.series.push(series("reference", &a.t, a.refs.iter().map(|r| r[i])));
        }
        panels.push(p);
    }
    if actuators {
        for (name, lat, i) in [("elevator (deg)", false, 0), ("aileron (deg)", true, 0), ("rudder (deg)", true, 1)] {
            let mut p = Panel {
                title: format!("{name} applied"),
                x_label: "t (s)".into(),
                y_label: name.into(),
                ..Default::default()
            };
            for f in flights.iter().filter(|f| with.contains(&f.controller.as_str())) {
                let a = if lat { &f.lat } else { &f.lon };
                p.series.push(series(&f.controller, &a.t, a.surfaces.iter().map(|s| s[i])));
            }
            panels.push(p);
        }
    }
    panels
}

/// The trace of every shown controller, one row per step of the one that steps most often
/// (the PID and the thesis-literal SAC at 20 Hz beside the tuned SAC at 5 Hz): a controller
/// that steps less often shows its latest step at or before the row's time (nothing before
/// its first), so that a row holds every controller at the same time.
fn trace_csv(shown: &[Flight]) -> String {
    let mut t = String::from("t_s,psi_ref_deg,phi_ref_deg,h_ref_m");
    for f in shown {
        for c in ["psi_deg", "phi_deg", "h_m", "elevator_deg", "aileron_deg", "rudder_deg"] {
            let _ = write!(t, ",{}_{c}", f.controller);
        }
    }
    t.push('\n');
    let steps = |f: &Flight| f.lat.t.len().min(f.lon.t.len());
    let Some(base) = shown.iter().max_by_key(|f| steps(f)) else {
        return t;
    };
    let mut latest: Vec<Option<usize>> = vec![None; shown.len()];
    for k in 0..steps(base) {
        let time = base.lat.t[k];
        let _ = write!(t, "{},{},{},{}", time, base.lat.refs[k][0], base.lat.refs[k][1], base.lon.refs[k][0]);
        for (f, j) in shown.iter().zip(&mut latest) {
            // Times are multiples of the model's step, so "at or before" allows for rounding.
            let mut next = j.map_or(0, |j| j + 1);
            while next < steps(f) && f.lat.t[next] <= time + 1e-9 {
                *j = Some(next);
                next += 1;
            }
            match *j {
                Some(j) => {
                    let _ = write!(
                        t,
                        ",{},{},{},{},{},{}",
                        f.lat.meas[j][0],
                        f.lat.meas[j][1],
                        f.lon.meas[j][0],
                        f.lon.surfaces[j][0],
                        f.lat.surfaces[j][0],
                        f.lat.surfaces[j][1]
                    );
                }
                None => t.push_str(",,,,,,"),
            }
        }
        t.push('\n');
    }
    t
}

pub(super) fn write_files(
    out: &Path,
    rows: &[ScenarioRow],
    flights: &[(String, Vec<Flight>)],
    runs: &[TrainedRun],
) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let mut csv = String::from(
        "scenario,controller,seed,channel,unit,episodes,rmse,max_error,max_after_fault,rmse_late,recovery_s,recovered,recovered_share,band\n",
    );
    for r in rows {
        let x = &r.row;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.scenario,
            x.controller,
            r.seed.map(|s| s.to_string()).unwrap_or_default(),
            x.channel,
            x.unit,
            x.episodes,
            x.rmse,
            x.max_error,
            x.max_after_fault,
            x.rmse_late,
            x.recovery_s,
            u8::from(x.recovered),
            x.recovered_share,
            x.band
        );
    }
    let path = out.join("fig-5.3-summary.csv");
    uav_rl::policy::write_atomic(&path, csv.as_bytes())?;
    files.push(path);
    for ((scenario, shown), (stem, title)) in flights.iter().zip(FIGS) {
        let t = trace_csv(shown);
        let path = out.join(format!("trace-{}.csv", stem.trim_start_matches("fig-")));
        uav_rl::policy::write_atomic(&path, t.as_bytes())?;
        files.push(path);
        let mut panels = tracking_panels(shown, &["sac", "sac-no-robust", "sac-thesis", "pid"], true);
        for p in &mut panels {
            p.title = format!("{title}: {}", p.title);
        }
        let path = out.join(format!("{stem}.png"));
        plot::write_png(&path, &panels, 3, 1800, 1000)?;
        files.push(path);
        if scenario == "loe" {
            let mut panels = tracking_panels(shown, &["sac", "pid"], false);
            for p in &mut panels {
                p.title = format!("Fig. 5.6 SAC vs PID, LOE: {}", p.title);
            }
            let path = out.join("fig-5.6.png");
            plot::write_png(&path, &panels, 3, 1800, 520)?;
            files.push(path);
        }
    }
    let summary = serde_json::json!({ "runs": runs, "rows": rows });
    let path = out.join("summary.json");
    uav_rl::policy::write_atomic(&path, serde_json::to_string_pretty(&summary)?.as_bytes())?;
    files.push(path);
    Ok(files)
}

/// The thesis's findings per figure (chapter 5 gives no tables or numbers).
pub const THESIS_FINDINGS: [(&str, &str); 7] = [
    ("none", "Fig. 5.3: \"the SAC controller is trying to minimize the overall errors and tracks the reference well\""),
    (
        "loe",
        "Fig. 5.4: aileron -75 %, elevator -80 %, rudder -70 % at 10 s: \"Initially, the aircraft's altitude drops a bit. The situation is even worse in phi and psi. But soon, the aircraft keeps up with reference ... within acceptable limits\"",
    ),
    (
        "rudder-stuck",
        "Fig. 5.5: rudder stuck at 5 deg from 10 s: \"the system remains stable and robust. The errors in yaw and roll motion are inevitably turned to be big but they recover to normal eventually\"",
    ),
    (
        "rudder-stuck-trim",
        "(not in the thesis) the rudder stuck at the largest angle this model can trim with the aileron within its limit",
    ),
    (
        "none@random",
        "(not in the thesis) no fault, references drawn per episode as in training from seeds no training drew: the check on references none of the settings was tuned on",
    ),
    (
        "loe@random",
        "(not in the thesis) Fig. 5.4's loss of effectiveness at 10 s on references drawn per episode as in training from seeds no training drew",
    ),
    (
        "pid",
        "Fig. 5.6 (LOE): \"When fault occurs, the performance of PID controller degrades a lot while the performance of proposed SAC controller is less fluctuating. But after a while, the performance of PID controller is obviously better than the SAC controller\"",
    ),
];

fn mean_row<'a>(rows: impl Iterator<Item = &'a ScenarioRow>) -> Option<ChannelRow> {
    let v: Vec<&ChannelRow> = rows.map(|r| &r.row).collect();
    let first = (*v.first()?).clone();
    let m = |f: &dyn Fn(&ChannelRow) -> f64| v.iter().map(|r| f(r)).sum::<f64>() / v.len() as f64;
    Some(ChannelRow {
        rmse: m(&|r| r.rmse),
        max_error: m(&|r| r.max_error),
        max_after_fault: m(&|r| r.max_after_fault),
        rmse_late: m(&|r| r.rmse_late),
        recovery_s: m(&|r| r.recovery_s),
        recovered: v.iter().all(|r| r.recovered),
        recovered_share: m(&|r| r.recovered_share),
        ..first
    })
}

/// The report as text: per scenario the thesis's finding, then our figures (mean ± sd over
/// seeds) and which controller is better in the transient and after it.
pub fn format_report(r: &Report) -> String {
    let mut s = String::new();
    let seeds = r.runs.iter().filter(|x| x.variant == "sac" && x.axis == "lon").count();
    let mut scenarios: Vec<&str> = Vec::new();
    for x in &r.rows {
        if !scenarios.contains(&x.scenario.as_str()) {
            scenarios.push(&x.scenario);
        }
    }
    for scenario in scenarios {
        let key = if scenario.starts_with("rudder:stuck=") { "rudder-stuck-trim" } else { scenario };
        let finding = THESIS_FINDINGS.iter().find(|(k, _)| *k == key).map(|(_, v)| *v).unwrap_or("");
        let _ = writeln!(s, "\n== {scenario} ==\nthesis: {finding}");
        let episodes = r.rows.iter().find(|x| x.scenario == scenario).map_or(1, |x| x.row.episodes);
        if episodes > 1 {
            let _ = writeln!(
                s,
                "ours (each figure the mean over {episodes} episodes, then mean ± sd over {seeds} seed(s); recovered: the share of episodes):"
            );
        } else {
            let _ = writeln!(s, "ours (mean ± sd over {seeds} seed(s); the PID is deterministic):");
        }
        let _ = writeln!(
            s,
            "{:>7} {:>14} {:>17} {:>17} {:>17} {:>10}",
            "channel", "controller", "RMSE", "max 10 s after", "RMSE late", "recovered"
        );
        let mut table = Vec::new();
        for c in ["psi", "phi", "h"] {
            for ctl in CONTROLLERS {
                let sel: Vec<&ScenarioRow> = r
                    .rows
                    .iter()
                    .filter(|x| x.scenario == scenario && x.row.channel == c && x.row.controller == ctl)
                    .collect();
                let Some(m) = mean_row(sel.iter().copied()) else { continue };
                let col = |f: &dyn Fn(&ChannelRow) -> f64| {
                    let (m, sd) = mean_sd(&sel.iter().map(|x| f(&x.row)).collect::<Vec<_>>());
                    format!("{m:6.2} ± {sd:5.2} {:<3}", sel[0].row.unit)
                };
                let rec = if episodes > 1 {
                    format!("{:>9.0} %", 100.0 * m.recovered_share)
                } else {
                    format!("{:>6}/{}", sel.iter().filter(|x| x.row.recovered).count(), sel.len())
                };
                let _ = writeln!(
                    s,
                    "{:>7} {:>14} {} {} {} {rec}",
                    c,
                    ctl,
                    col(&|x| x.rmse),
                    col(&|x| x.max_after_fault),
                    col(&|x| x.rmse_late),
                );
                table.push(m);
            }
        }
        for c in ["psi", "phi", "h"] {
            let get = |ctl: &str| table.iter().find(|x| x.channel == c && x.controller == ctl);
            if let (Some(sac), Some(pid)) = (get("sac"), get("pid")) {
                let better = |a: f64, b: f64| if a <= b { "SAC" } else { "PID" };
                let _ = writeln!(
                    s,
                    "  {c}: transient (max error 10 s after the fault) better: {} ({:.2} vs PID {:.2}); after it (RMSE late) better: {} ({:.2} vs PID {:.2})",
                    better(sac.max_after_fault, pid.max_after_fault),
                    sac.max_after_fault,
                    pid.max_after_fault,
                    better(sac.rmse_late, pid.rmse_late),
                    sac.rmse_late,
                    pid.rmse_late
                );
            }
        }
    }
    if let Some((_, pid)) = THESIS_FINDINGS.iter().find(|(k, _)| *k == "pid") {
        let _ = writeln!(s, "\nthesis: {pid}");
    }
    if let Some(note) = &r.peer_note {
        let _ = writeln!(s, "sb3-sac: {note}");
    }
    let trained: Vec<&TrainedRun> = r.runs.iter().filter(|x| x.wall_s > 0.0).collect();
    for t in &trained {
        let _ =
            writeln!(s, "training {} seed {} {}: {} steps in {:.1} s", t.variant, t.seed, t.axis, t.steps, t.wall_s);
    }
    if trained.is_empty() {
        let _ = writeln!(s, "every run was reused (complete with the same config)");
    }
    for (seed, axis, w) in &r.peer_wall_s {
        let _ = writeln!(s, "sb3-sac seed {seed} {axis}: trained in {w:.1} s");
    }
    for f in &r.files {
        let _ = writeln!(s, "wrote {}", f.display());
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::fig_5_3::AxisFlight;

    /// A flight stepping every `dt` s for 1 s whose every value is its time.
    fn flight(name: &str, dt: f64) -> Flight {
        let t: Vec<f64> = (1..=(1.0 / dt).round() as usize).map(|k| k as f64 * dt).collect();
        let same = t.iter().map(|&x| [x, x]).collect::<Vec<_>>();
        let axis =
            AxisFlight { t: t.clone(), refs: same.clone(), meas: same.clone(), surfaces: same, figures: Vec::new() };
        Flight { controller: name.into(), lon: axis.clone(), lat: axis }
    }

    #[test]
    fn the_trace_holds_every_controller_at_the_same_time() {
        let csv = trace_csv(&[flight("slow", 0.2), flight("fast", 0.05)]);
        let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
        // One row per step of the faster controller, over the whole second.
        assert_eq!(rows.len(), 20);
        for r in &rows {
            let time: f64 = r[0].parse().unwrap();
            let fast: f64 = r[4 + 6].parse().unwrap();
            assert!((fast - time).abs() < 1e-12, "{r:?}");
            // The slower one shows its latest step at or before the row's time.
            if time < 0.2 - 1e-9 {
                assert_eq!(r[4], "", "{r:?}");
            } else {
                let slow: f64 = r[4].parse().unwrap();
                assert!(slow <= time + 1e-9 && time - slow < 0.2 - 1e-9, "{r:?}");
            }
        }
    }
}
