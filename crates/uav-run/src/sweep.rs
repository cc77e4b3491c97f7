//! `uav sweep`: a grid of settings times a list of seeds, trained in parallel on one
//! machine, one run per core by default.
//!
//! Every run is exactly the run `uav train TASK --algo A --seed S --set K=V ...` writes (the
//! same config, the same bytes for the same seed), in `OUT/<point>__seed<S>/`. Rerunning the
//! same sweep reuses complete runs, resumes interrupted ones from their checkpoints and
//! trains the rest; Ctrl-C stops the runs in progress with checkpoints and starts no new
//! ones. At the end it writes `summary.csv` (one row per run), prints a table per grid
//! point (mean and spread across seeds) and draws the learning curves of every point.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::Result;
use serde::Serialize;

use crate::config::Overrides;
use crate::error::RunError;
use crate::grid::{self, Job, Outcome};
use crate::plot::{self, Panel, Series};
use crate::rundir;
use crate::train::{self, Control};

/// What to sweep.
#[derive(Debug, Clone)]
pub struct Options {
    /// The task.
    pub task: String,
    /// The algorithm (the task's default when `None`).
    pub algo: Option<String>,
    /// Seeds of every grid point.
    pub seeds: Vec<u64>,
    /// `KEY=V1,V2,...` axes of the grid; a value is TOML (an array's commas stay inside it).
    pub axes: Vec<String>,
    /// `--episodes` of every run.
    pub episodes: Option<u64>,
    /// `--steps` of every run.
    pub steps: Option<u64>,
    /// Where the runs go.
    pub out: PathBuf,
    /// Runs trained at once.
    pub jobs: usize,
    /// Progress (a counter per run and one of the runs) and stopping.
    pub control: Control,
}

/// One run of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct RunRow {
    /// The grid point, as `key=value` pairs joined by spaces (empty without axes).
    pub point: String,
    /// Seed.
    pub seed: u64,
    /// The run directory.
    pub run_dir: PathBuf,
    /// What happened: trained, resumed, reused, interrupted or not started.
    #[serde(serialize_with = "grid::serialize_outcome_name")]
    pub outcome: Outcome,
    /// Mean return of the run's last evaluation.
    pub final_mean_return: Option<f64>,
    /// Success rate of the last 100 training episodes, for tasks that define success.
    pub recent_success: Option<f64>,
    /// Wall time of this invocation's training (s).
    pub wall_s: f64,
}

/// Splits `KEY=V1,V2` into the key and its values, keeping commas inside brackets and
/// quotes (`td3.actor_hidden=[64,64],[32,32]` has two values).
pub fn parse_axis(axis: &str) -> Result<(String, Vec<String>), RunError> {
    let bad = || RunError::usage(format!("--set '{axis}': expected KEY=V1,V2,... e.g. train.batch_size=64,128"));
    let (key, rest) = axis.split_once('=').ok_or_else(bad)?;
    let key = key.trim();
    if key.is_empty() || rest.trim().is_empty() {
        return Err(bad());
    }
    let (mut values, mut cur, mut depth, mut quoted) = (Vec::new(), String::new(), 0i32, false);
    for c in rest.chars() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if depth == 0 && !quoted => {
                values.push(std::mem::take(&mut cur).trim().to_string());
                continue;
            }
            _ => {}
        }
        cur.push(c);
    }
    values.push(cur.trim().to_string());
    if values.iter().any(String::is_empty) || depth != 0 || quoted {
        return Err(bad());
    }
    Ok((key.to_string(), values))
}

/// Every grid point: the cartesian product of the axes, each a list of `key=value` sets.
pub fn grid(axes: &[(String, Vec<String>)]) -> Vec<Vec<String>> {
    let mut points: Vec<Vec<String>> = vec![Vec::new()];
    for (key, values) in axes {
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(format!("{key}={v}"));
                    q
                })
            })
            .collect();
    }
    points
}

/// A folder name for a grid point: its sets with characters that do not belong in paths
/// replaced.
fn point_dir(point: &[String]) -> String {
    if point.is_empty() {
        return "default".into();
    }
    point.join("__").chars().map(|c| if c.is_ascii_alphanumeric() || "=._-".contains(c) { c } else { '_' }).collect()
}

fn last_eval(dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(dir.join("evaluations.csv")).ok()?;
    text.lines().last()?.split(',').nth(1)?.parse().ok()
}

fn recent_success(dir: &Path) -> Option<f64> {
    let s = rundir::read_metric_columns(dir, &["success"]).ok()?.remove(0);
    let tail: Vec<f64> = s.iter().rev().take(100).copied().filter(|v| !v.is_nan()).collect();
    (!tail.is_empty()).then(|| tail.iter().sum::<f64>() / tail.len() as f64)
}

/// Trains the sweep; returns one row per run, in grid-then-seed order.
pub fn sweep(opts: &Options) -> Result<(Vec<RunRow>, Vec<PathBuf>)> {
    if opts.seeds.is_empty() {
        return Err(RunError::usage("--seeds: give at least one seed, e.g. --seeds 0..10"));
    }
    train::Trainable::find(&opts.task)?;
    let axes = opts.axes.iter().map(|a| parse_axis(a)).collect::<Result<Vec<_>, _>>()?;
    let points = grid(&axes);
    let pairs: Vec<(usize, u64)> = (0..points.len()).flat_map(|p| opts.seeds.iter().map(move |s| (p, *s))).collect();
    let label = |p: usize, seed: u64| {
        let point = if points[p].is_empty() { "default".to_string() } else { points[p].join(" ") };
        format!("{point} seed {seed}")
    };
    let jobs: Vec<Job> = pairs
        .iter()
        .map(|&(p, seed)| Job {
            label: label(p, seed),
            dir: opts.out.join(format!("{}__seed{seed}", point_dir(&points[p]))),
            name: opts.task.clone(),
            overrides: Overrides {
                algo: opts.algo.clone(),
                seed: Some(seed),
                steps: opts.steps,
                episodes: opts.episodes,
                sets: points[p].clone(),
                ..Overrides::default()
            },
        })
        .collect();
    // The grid resolves every config before any run starts, so a bad value fails at once;
    // this does it before the output folder is made, too.
    for j in &jobs {
        train::resolve_all(&j.name, &j.overrides)?;
    }
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| RunError::usage(format!("cannot create '{}': {e}", opts.out.display())))?;
    let done = grid::run(&jobs, opts.jobs, &opts.control)?;
    let mut rows = Vec::new();
    for (&(p, seed), d) in pairs.iter().zip(done) {
        rows.push(RunRow {
            point: points[p].join(" "),
            seed,
            final_mean_return: last_eval(&d.dir),
            recent_success: recent_success(&d.dir),
            outcome: d.outcome,
            wall_s: d.wall_s(),
            run_dir: d.dir,
        });
    }
    let files = write_files(&opts.out, &rows)?;
    Ok((rows, files))
}

fn write_files(out: &Path, rows: &[RunRow]) -> Result<Vec<PathBuf>> {
    let mut csv = String::from("point,seed,outcome,final_mean_return,recent_success,wall_s,run_dir\n");
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for r in rows {
        let _ = writeln!(
            csv,
            "\"{}\",{},{},{},{},{},{}",
            r.point,
            r.seed,
            r.outcome.name(),
            opt(r.final_mean_return),
            opt(r.recent_success),
            r.wall_s,
            r.run_dir.display()
        );
    }
    let path = out.join("summary.csv");
    uav_rl::policy::write_atomic(&path, csv.as_bytes())?;
    let mut files = vec![path];
    let mut panel = Panel {
        title: "episode return (window 10), mean and spread across seeds".into(),
        x_label: "episode".into(),
        y_label: "return".into(),
        ..Default::default()
    };
    let mut points: Vec<&str> = Vec::new();
    for r in rows {
        if !points.contains(&r.point.as_str()) {
            points.push(&r.point);
        }
    }
    for point in points {
        let curves: Vec<Vec<f64>> = rows
            .iter()
            .filter(|r| r.point == point)
            .filter_map(|r| rundir::read_metric_columns(&r.run_dir, &["return"]).ok())
            .map(|c| plot::moving_average(&c[0], 10))
            .collect();
        let n = curves.iter().map(Vec::len).min().unwrap_or(0);
        if n == 0 {
            continue;
        }
        let col = |i: usize| curves.iter().map(|c| c[i]).collect::<Vec<_>>();
        panel.series.push(Series {
            label: if point.is_empty() { "default".into() } else { point.to_string() },
            points: (0..n).map(|i| (i as f64 + 1.0, col(i).iter().sum::<f64>() / curves.len() as f64)).collect(),
            band: Some((
                (0..n).map(|i| col(i).into_iter().fold(f64::INFINITY, f64::min)).collect(),
                (0..n).map(|i| col(i).into_iter().fold(f64::NEG_INFINITY, f64::max)).collect(),
            )),
        });
    }
    let path = out.join("curves.png");
    plot::write_png(&path, &[panel], 1, 1200, 500)?;
    files.push(path);
    Ok(files)
}

/// The table: per grid point, the final evaluation return and recent success across seeds.
pub fn format_report(rows: &[RunRow], files: &[PathBuf]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{:<40} {:>5} {:>24} {:>22}", "point", "seeds", "final eval return", "recent success");
    let mut points: Vec<&str> = Vec::new();
    for r in rows {
        if !points.contains(&r.point.as_str()) {
            points.push(&r.point);
        }
    }
    for point in points {
        let mine: Vec<&RunRow> = rows.iter().filter(|r| r.point == point).collect();
        let stat = |v: Vec<f64>, pct: bool| {
            if v.is_empty() {
                return "-".to_string();
            }
            let k = if pct { 100.0 } else { 1.0 };
            let m = v.iter().sum::<f64>() / v.len() as f64;
            let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
            format!("{:.1} ± {:.1}{}", k * m, k * sd, if pct { " %" } else { "" })
        };
        let _ = writeln!(
            s,
            "{:<40} {:>5} {:>24} {:>22}",
            if point.is_empty() { "default" } else { point },
            mine.len(),
            stat(mine.iter().filter_map(|r| r.final_mean_return).collect(), false),
            stat(mine.iter().filter_map(|r| r.recent_success).collect(), true)
        );
    }
    for r in rows {
        let _ = writeln!(
            s,
            "  {} seed {}: {} ({})",
            if r.point.is_empty() { "default" } else { &r.point },
            r.seed,
            r.run_dir.display(),
            r.outcome.name()
        );
    }
    for f in files {
        let _ = writeln!(s, "wrote {}", f.display());
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_split_on_top_level_commas_only() {
        assert_eq!(
            parse_axis("train.batch_size=64,128").unwrap(),
            ("train.batch_size".into(), vec!["64".into(), "128".into()])
        );
        let (_, v) = parse_axis("td3.actor_hidden=[64, 64],[32,32,32]").unwrap();
        assert_eq!(v, vec!["[64, 64]", "[32,32,32]"]);
        assert!(parse_axis("nokey").is_err());
        assert!(parse_axis("a=1,,2").is_err());
        assert!(parse_axis("a=[1,2").is_err());
    }

    #[test]
    fn the_grid_is_the_cartesian_product() {
        let g =
            grid(&[("a".into(), vec!["1".into(), "2".into()]), ("b".into(), vec!["x".into(), "y".into(), "z".into()])]);
        assert_eq!(g.len(), 6);
        assert_eq!(g[0], vec!["a=1", "b=x"]);
        assert_eq!(g[5], vec!["a=2", "b=z"]);
        assert_eq!(grid(&[]), vec![Vec::<String>::new()]);
        assert_eq!(point_dir(&["td3.actor_hidden=[64, 64]".into()]), "td3.actor_hidden=_64__64_");
    }
}
