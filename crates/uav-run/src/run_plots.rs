//! The PNG plots of a run directory and `uav plot`: learning curves of training, the
//! trajectories and error traces of an evaluation, and overlays of several runs with the
//! mean and spread across seeds.

use std::path::{Path, PathBuf};

use crate::error::{Result, RunError};

use crate::plot::{Panel, Series, moving_average, write_png};
use crate::sinks::trace::Trace;

/// Episodes averaged in the learning curves' moving averages.
pub const WINDOW: usize = 20;

/// The columns of `metrics.csv` that every run has before its task's own metrics.
const FIXED_COLUMNS: [&str; 9] =
    ["episode", "step", "return", "length", "terminated", "success", "critic_loss", "actor_loss", "buffer"];

fn header(path: &Path) -> Result<Vec<String>> {
    let text =
        std::fs::read_to_string(path).map_err(|e| RunError::failed(format!("cannot read {}: {e}", path.display())))?;
    Ok(text.lines().next().unwrap_or_default().split(',').map(String::from).collect())
}

fn points(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().zip(y).filter(|(a, b)| a.is_finite() && b.is_finite()).map(|(a, b)| (*a, *b)).collect()
}

/// Writes `plots/learning.png` of the run in `dir`: return per episode with its moving
/// average, the success rate (tasks that define success), the task's first episode metric,
/// and the periodic evaluations. Returns the file written.
pub fn learning_curves(dir: &Path) -> Result<PathBuf> {
    let metrics = dir.join("metrics.csv");
    let names = header(&metrics)?;
    let cols = crate::rundir::read_csv_columns(&metrics, &["episode", "return", "success"])?;
    let (ep, ret, success) = (&cols[0], &cols[1], &cols[2]);
    let mut panels = vec![Panel {
        title: "training return".into(),
        x_label: "episode".into(),
        y_label: "return".into(),
        series: vec![
            Series { label: "episode".into(), points: points(ep, ret), band: None },
            Series { label: format!("mean of {WINDOW}"), points: points(ep, &moving_average(ret, WINDOW)), band: None },
        ],
        equal_axes: false,
    }];
    if success.iter().any(|v| v.is_finite()) {
        let rate: Vec<f64> = moving_average(success, WINDOW).iter().map(|v| 100.0 * v).collect();
        panels.push(Panel {
            title: format!("success rate, mean of {WINDOW} episodes"),
            x_label: "episode".into(),
            y_label: "%".into(),
            series: vec![Series { label: "success".into(), points: points(ep, &rate), band: None }],
            equal_axes: false,
        });
    }
    if let Some(metric) = names.iter().find(|n| !FIXED_COLUMNS.contains(&n.as_str())) {
        let m = &crate::rundir::read_csv_columns(&metrics, &[metric])?[0];
        panels.push(Panel {
            title: metric.clone(),
            x_label: "episode".into(),
            y_label: metric.clone(),
            series: vec![
                Series { label: "episode".into(), points: points(ep, m), band: None },
                Series {
                    label: format!("mean of {WINDOW}"),
                    points: points(ep, &moving_average(m, WINDOW)),
                    band: None,
                },
            ],
            equal_axes: false,
        });
    }
    let evals = dir.join("evaluations.csv");
    if let Ok(cols) = crate::rundir::read_csv_columns(&evals, &["step", "mean_return", "std_return"])
        && !cols[0].is_empty()
    {
        let lo: Vec<f64> = cols[1].iter().zip(&cols[2]).map(|(m, s)| m - s).collect();
        let hi: Vec<f64> = cols[1].iter().zip(&cols[2]).map(|(m, s)| m + s).collect();
        panels.push(Panel {
            title: "deterministic evaluations (mean ± std)".into(),
            x_label: "step".into(),
            y_label: "return".into(),
            series: vec![Series {
                label: "evaluation".into(),
                points: points(&cols[0], &cols[1]),
                band: Some((lo, hi)),
            }],
            equal_axes: false,
        });
    }
    let out = dir.join("plots").join("learning.png");
    std::fs::create_dir_all(out.parent().expect("has a parent"))?;
    write_png(&out, &panels, 2, 1400, 450 * panels.len().div_ceil(2) as u32)?;
    Ok(out)
}

/// Writes `trajectory.png` (every body and path from above, and altitude against time)
/// and, when the task reports errors, `errors.png` into `dir`, from one evaluation
/// episode. Returns the files written.
pub fn evaluation_plots(dir: &Path, trace: &Trace, title: &str) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut written = Vec::new();
    let mut top = Vec::new();
    let mut alt = Vec::new();
    for item in &trace.geometry.items {
        if let uav_rl::telemetry::Shape::Path { points: pts, closed } = &item.shape {
            let mut p: Vec<(f64, f64)> = pts.iter().map(|p| (p[0], p[1])).collect();
            if *closed && let Some(&first) = p.first() {
                p.push(first);
            }
            top.push(Series { label: item.name.to_string(), points: p, band: None });
        }
    }
    // Targets (formation slots, goals) sit on top of the bodies that reach them; drawing
    // them too only doubles every line.
    for (name, _, samples) in trace.bodies.iter().filter(|(_, k, _)| *k != uav_rl::telemetry::BodyKind::Target) {
        top.push(Series {
            label: name.clone(),
            points: samples.iter().map(|(_, p)| (p[0], p[1])).collect(),
            band: None,
        });
        alt.push(Series { label: name.clone(), points: samples.iter().map(|(t, p)| (*t, p[2])).collect(), band: None });
    }
    if !top.is_empty() {
        let panels = [
            Panel {
                title: format!("{title}: from above"),
                x_label: "x east (m)".into(),
                y_label: "y north (m)".into(),
                series: top,
                equal_axes: true,
            },
            Panel {
                title: "altitude".into(),
                x_label: "time (s)".into(),
                y_label: "z up (m)".into(),
                series: alt,
                equal_axes: false,
            },
        ];
        let out = dir.join("trajectory.png");
        write_png(&out, &panels, 2, 1400, 600)?;
        written.push(out);
    }
    let errors = trace.error_scalars();
    if !errors.is_empty() {
        let panels: Vec<Panel> = errors
            .iter()
            .map(|(name, v)| Panel {
                title: name.clone(),
                x_label: "time (s)".into(),
                y_label: name.clone(),
                series: vec![Series {
                    label: name.clone(),
                    points: v.iter().filter(|(_, y)| y.is_finite()).copied().collect(),
                    band: None,
                }],
                equal_axes: false,
            })
            .collect();
        let out = dir.join("errors.png");
        write_png(&out, &panels, 2, 1400, 380 * panels.len().div_ceil(2) as u32)?;
        written.push(out);
    }
    Ok(written)
}

/// A run's config without its seed, so runs that differ only by seed group together.
fn group_key(dir: &Path) -> Result<(String, String)> {
    let c = crate::config::load_resolved(&dir.join("config.toml"))?;
    let label = format!(
        "{} {}{}",
        c.task,
        c.algo,
        match c.train.memory.name() {
            "uniform" => String::new(),
            other => format!(" + {other}"),
        }
    );
    let mut c = c;
    c.seed = 0;
    Ok((c.to_toml(), label))
}

/// `uav plot`: one chart of `column` (of `metrics.csv`) against the episode for every
/// group of runs that differ only by seed: the mean of the runs' moving averages with the
/// band between the lowest and the highest. Returns the file written.
pub fn overlay(dirs: &[PathBuf], column: &str, window: usize, out: &Path) -> Result<PathBuf> {
    if dirs.is_empty() {
        return Err(RunError::failed("no run directories given"));
    }
    let mut groups: Vec<(String, String, Vec<Vec<f64>>)> = Vec::new();
    for d in dirs {
        let (key, label) = group_key(d)?;
        let mut y = crate::rundir::read_csv_columns(&d.join("metrics.csv"), &[column])
            .map_err(|e| crate::error::RunError::usage(format!("{e:#} (use --column with one of its columns)")))?
            .remove(0);
        if column == "success" {
            y.iter_mut().for_each(|v| *v *= 100.0);
        }
        let smooth = moving_average(&y, window.max(1));
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.2.push(smooth),
            None => groups.push((key, label, vec![smooth])),
        }
    }
    // Two groups with one label (same task and algorithm, other settings) get numbered.
    let mut series = Vec::new();
    for (i, (_, label, runs)) in groups.iter().enumerate() {
        let same = groups.iter().filter(|g| g.1 == *label).count() > 1;
        let n = runs.iter().map(Vec::len).min().unwrap_or(0);
        let mut mean = Vec::with_capacity(n);
        let (mut lo, mut hi) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for e in 0..n {
            let vals: Vec<f64> = runs.iter().map(|r| r[e]).filter(|v| v.is_finite()).collect();
            let m = vals.iter().sum::<f64>() / vals.len().max(1) as f64;
            mean.push((e as f64, if vals.is_empty() { f64::NAN } else { m }));
            lo.push(vals.iter().copied().fold(f64::INFINITY, f64::min));
            hi.push(vals.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        }
        let label = format!(
            "{label}{} ({} run{})",
            if same { format!(" #{}", i + 1) } else { String::new() },
            runs.len(),
            if runs.len() == 1 { "" } else { "s" }
        );
        let band = (runs.len() > 1).then_some((lo, hi));
        series.push(Series { label, points: mean.into_iter().filter(|(_, y)| y.is_finite()).collect(), band });
    }
    let panel = Panel {
        title: format!("{column}, mean of {window} episodes (band: lowest to highest run)"),
        x_label: "episode".into(),
        y_label: if column == "success" { "success (%)".into() } else { column.into() },
        series,
        equal_axes: false,
    };
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)?;
    }
    write_png(out, &[panel], 1, 1200, 700)?;
    Ok(out.to_path_buf())
}
