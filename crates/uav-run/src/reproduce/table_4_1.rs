//! `uav reproduce table-4.1`: section 4.2's formation control, trained through the curriculum
//! of three cases, with the buffer ablation (uniform, prioritized, prioritized with dynamic
//! capacity) and DDPG beside TD3, over several seeds; then scenarios 1 and 2 (Tables 4.2
//! and 4.3) flown by every trained policy.
//!
//! Runs live in `OUT/runs/<algo>-<buffer>__<seed>/` and are ordinary `uav train formation`
//! runs, trained in parallel and reused when already complete with the same config.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{Figure, Options};
use crate::config::{self, Overrides};
use crate::error::{Result, RunError};
use crate::eval::{Baselines, EvalOptions};
use crate::grid::{self, Job};
use crate::plot::{self, Panel, Series};
use crate::rundir;
use crate::stats;

/// `uav reproduce table-4.1`.
pub const FIGURE: Figure = Figure {
    name: "table-4.1",
    summary: "formation: the curriculum, the buffer ablation, scenarios 1 and 2 (Tables 4.1-4.3)",
    options: &["seeds", "episodes", "cases", "variants", "set"],
    run: |o| Ok(Box::new(reproduce(o)?)),
};

/// The variants compared: (algorithm, buffer). The first is the thesis's method.
pub const VARIANTS: [(&str, &str); 4] = [("td3", "per-dcrb"), ("td3", "per"), ("td3", "uniform"), ("ddpg", "uniform")];

/// Table 4.1's recent (last 200 episodes) success rates (%) at every 200 episodes of each
/// case.
pub const THESIS_RECENT: [[f64; 10]; 3] = [
    [32.0, 42.5, 61.0, 78.0, 71.0, 98.0, 97.0, 92.0, 96.5, 97.5],
    [71.0, 76.5, 89.5, 96.5, 94.0, 97.0, 100.0, 98.0, 98.5, 98.0],
    [79.5, 86.5, 90.5, 95.0, 94.5, 98.0, 98.0, 96.0, 96.5, 97.5],
];
/// Table 4.1's total success rates (%) over each case so far.
pub const THESIS_TOTAL: [[f64; 10]; 3] = [
    [32.0, 37.3, 45.2, 53.4, 56.9, 63.8, 68.5, 71.4, 74.2, 76.6],
    [71.0, 73.8, 79.0, 83.4, 85.5, 87.4, 89.2, 90.3, 91.2, 91.6],
    [79.5, 83.0, 85.5, 87.9, 89.2, 90.5, 91.6, 92.1, 92.6, 93.1],
];

/// One scenario flown by one policy.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioFigures {
    /// Seconds until every follower was within 2 m of its slot (NaN: never).
    pub time_to_formation_s: f64,
    /// Mean distance to the slot over the last quarter, per follower (m).
    pub steady_error_m: [f64; 4],
    /// Mean |a| per follower and step (m/s²).
    pub mean_accel_mps2: f64,
    /// Mean |Δa| / dt per follower and step (m/s³).
    pub mean_accel_rate_mps3: f64,
    /// Whether no follower strayed and each kept its steady error within bounds.
    pub success: bool,
}

/// One run's figures.
#[derive(Debug, Clone, Serialize)]
pub struct RunFigures {
    /// Algorithm.
    pub algo: String,
    /// Buffer.
    pub buffer: String,
    /// Seed.
    pub seed: u64,
    /// The run directory.
    pub run_dir: PathBuf,
    /// Per case, per 200 episodes: (total, recent) success rate in [0, 1].
    pub table: Vec<Vec<(f64, f64)>>,
    /// Wall time (s; 0 when reused) and environment steps.
    pub wall_s: f64,
    /// Environment steps.
    pub steps: u64,
    /// Scenario 1 (Table 4.2, sine leader).
    pub scenario_1: ScenarioFigures,
    /// Scenario 2 (Table 4.3, growing circle).
    pub scenario_2: ScenarioFigures,
    #[serde(skip)]
    success: Vec<f64>,
}

/// The whole comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Every run.
    pub runs: Vec<RunFigures>,
    /// The PD law on scenarios 1 and 2.
    pub baseline: Option<[ScenarioFigures; 2]>,
    /// Episodes per case.
    pub episodes_per_case: u64,
    /// Cases trained.
    pub cases: u64,
    /// Files written.
    pub files: Vec<PathBuf>,
}

impl super::Report for Report {
    fn text(&self) -> String {
        format_report(self)
    }

    fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

/// Parses `algo:buffer` pairs, accepting only [`VARIANTS`].
pub fn parse_variants(text: &str) -> Result<Vec<(String, String)>, RunError> {
    text.split(',')
        .map(|v| {
            let v = v.trim();
            VARIANTS
                .iter()
                .find(|(a, b)| format!("{a}:{b}") == v)
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .ok_or_else(|| {
                    RunError::usage(format!(
                        "invalid variant '{v}' for '--variants' (accepted: {})",
                        VARIANTS.iter().map(|(a, b)| format!("{a}:{b}")).collect::<Vec<_>>().join(", ")
                    ))
                })
        })
        .collect()
}

/// The table of one case: per 200 episodes, the total and recent success rates.
fn case_table(success: &[f64], per_case: u64, case: usize) -> Vec<(f64, f64)> {
    let start = case * per_case as usize;
    let end = (start + per_case as usize).min(success.len());
    if start >= end {
        return Vec::new();
    }
    let s = &success[start..end];
    (200..=s.len())
        .step_by(200)
        .map(|n| {
            let total = s[..n].iter().sum::<f64>() / n as f64;
            let recent = s[n - 200..n].iter().sum::<f64>() / 200.0;
            (total, recent)
        })
        .collect()
}

/// The classical controller flown beside the policies on both scenarios.
pub const BASELINE: &str = "pd";

/// Scenario `name`'s episode (seed 0), the policy's trace kept in the run directory.
fn scenario_options(dir: &Path, name: &str, baselines: Baselines) -> EvalOptions {
    EvalOptions {
        episodes: Some(1),
        seed: 0,
        scenario: Some(name.into()),
        baselines,
        trace: Some(dir.join(format!("trace-{name}.csv"))),
        ..EvalOptions::default()
    }
}

fn scenario(dir: &Path, name: &str) -> Result<ScenarioFigures> {
    let s = crate::eval::evaluate_run(dir, &scenario_options(dir, name, Baselines::None))?;
    Ok(figures(&s.policy))
}

/// The PD law on the same scenario episode (any run directory gives the task's config).
fn baseline_scenario(dir: &Path, name: &str) -> Result<ScenarioFigures> {
    let opts = scenario_options(dir, name, Baselines::Named(vec![BASELINE.into()]));
    let s = crate::eval::evaluate_run(dir, &EvalOptions { trace: None, ..opts })?;
    Ok(figures(s.baseline(BASELINE)?))
}

fn figures(s: &uav_rl::eval::Summary) -> ScenarioFigures {
    let m = |n: &str| s.metric(n).map(|m| m.mean).unwrap_or(f64::NAN);
    ScenarioFigures {
        time_to_formation_s: m("time_to_formation_s"),
        steady_error_m: [
            m("f1_steady_error_m"),
            m("f2_steady_error_m"),
            m("f3_steady_error_m"),
            m("f4_steady_error_m"),
        ],
        mean_accel_mps2: m("mean_accel_mps2"),
        mean_accel_rate_mps3: m("mean_accel_rate_mps3"),
        success: s.success_rate == Some(1.0),
    }
}

/// Trains (or reuses) every run, flies both scenarios and writes the report files.
pub fn reproduce(o: &Options) -> Result<Report> {
    let seeds = super::seeds(o, 0..3)?;
    let episodes_per_case = o.episodes.unwrap_or(2_000);
    let cases = o.cases.unwrap_or(3);
    let variants = parse_variants(o.variants.as_deref().unwrap_or("td3:per-dcrb,td3:per,td3:uniform,ddpg:uniform"))?;
    if episodes_per_case < 200 {
        return Err(RunError::usage(format!(
            "invalid value '{episodes_per_case}' for '--episodes' (accepted: an integer >= 200, the table's step)"
        )));
    }
    if !(1..=3).contains(&cases) {
        return Err(RunError::usage(format!("invalid value '{cases}' for '--cases' (accepted: 1, 2 or 3)")));
    }
    crate::error::create_dir_all(&o.out.join("runs")).map_err(RunError::as_usage)?;
    let triples: Vec<(&str, &str, u64)> =
        variants.iter().flat_map(|(a, b)| seeds.iter().map(move |s| (a.as_str(), b.as_str(), *s))).collect();
    let mut jobs = Vec::new();
    for &(algo, buffer, seed) in &triples {
        let mut sets = vec![config::buffer_set(buffer)?, format!("formation.episodes_per_case={episodes_per_case}")];
        sets.extend(o.sets.iter().cloned());
        jobs.push(Job {
            label: format!("{algo} + {buffer} seed {seed}"),
            dir: o.out.join("runs").join(format!("{algo}-{buffer}__{seed}")),
            name: "formation".into(),
            overrides: Overrides {
                algo: Some(algo.into()),
                seed: Some(seed),
                episodes: Some(cases * episodes_per_case),
                sets,
                ..Overrides::default()
            },
        });
    }
    let done = grid::run_complete(&jobs, o.jobs, &o.control)?;
    let mut runs = Vec::new();
    for (&(algo, buffer, seed), d) in triples.iter().zip(done) {
        let dir = d.dir.clone();
        let success = rundir::read_metric_columns(&dir, &["success"])?.remove(0);
        runs.push(RunFigures {
            algo: algo.into(),
            buffer: buffer.into(),
            seed,
            table: (0..3).map(|c| case_table(&success, episodes_per_case, c)).collect(),
            wall_s: d.wall_s(),
            steps: d.steps(),
            scenario_1: scenario(&dir, "scenario-1")?,
            scenario_2: scenario(&dir, "scenario-2")?,
            run_dir: dir,
            success,
        });
    }
    let baseline = match runs.first() {
        Some(r) => Some([baseline_scenario(&r.run_dir, "scenario-1")?, baseline_scenario(&r.run_dir, "scenario-2")?]),
        None => None,
    };
    let files = write_files(&o.out, &runs)?;
    Ok(Report { runs, baseline, episodes_per_case, cases, files })
}

fn write_files(out: &Path, runs: &[RunFigures]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let mut csv = String::from("algo,buffer,seed,case,episodes,total_success,recent_success\n");
    for r in runs {
        for (c, rows) in r.table.iter().enumerate() {
            for (k, (total, recent)) in rows.iter().enumerate() {
                let _ =
                    writeln!(csv, "{},{},{},{},{},{total},{recent}", r.algo, r.buffer, r.seed, c + 1, 200 * (k + 1));
            }
        }
    }
    let path = out.join("table-4.1.csv");
    uav_rl::policy::write_atomic(&path, csv.as_bytes())?;
    files.push(path);

    // Fig. 4.11 analogue: recent (window 200) success across the curriculum, per variant.
    let mut panel = Panel {
        title: "Fig. 4.11: recent success rate (last 200 episodes) through the cases trained".into(),
        x_label: "episode".into(),
        y_label: "success rate".into(),
        ..Default::default()
    };
    let mut variants: Vec<(String, String)> = Vec::new();
    for r in runs {
        if !variants.contains(&(r.algo.clone(), r.buffer.clone())) {
            variants.push((r.algo.clone(), r.buffer.clone()));
        }
    }
    for (algo, buffer) in &variants {
        let mine: Vec<&RunFigures> = runs.iter().filter(|r| &r.algo == algo && &r.buffer == buffer).collect();
        let curves: Vec<Vec<f64>> = mine.iter().map(|r| plot::moving_average(&r.success, 200)).collect();
        let n = curves.iter().map(Vec::len).min().unwrap_or(0);
        let col = |i: usize| curves.iter().map(|c| c[i]).collect::<Vec<_>>();
        panel.series.push(Series {
            label: format!("{algo} + {buffer} ({} seeds)", mine.len()),
            points: (0..n).map(|i| (i as f64 + 1.0, col(i).iter().sum::<f64>() / mine.len() as f64)).collect(),
            band: Some((
                (0..n).map(|i| col(i).into_iter().fold(f64::INFINITY, f64::min)).collect(),
                (0..n).map(|i| col(i).into_iter().fold(f64::NEG_INFINITY, f64::max)).collect(),
            )),
        });
    }
    let path = out.join("fig-4.11.png");
    plot::write_png(&path, &[panel], 1, 1200, 500)?;
    files.push(path);

    // Figs. 4.12/4.14 and 4.17/4.19 analogues for the first run of the thesis's variant.
    if let Some(r) = runs.first() {
        let mut panels = Vec::new();
        for (name, title) in [("scenario-1", "scenario 1 (Table 4.2)"), ("scenario-2", "scenario 2 (Table 4.3)")] {
            let trace = r.run_dir.join(format!("trace-{name}.csv"));
            let mut names = vec!["t_s".to_string(), "leader_x_m".into(), "leader_y_m".into()];
            for f in 1..=4 {
                names.extend([format!("f{f}_x_m"), format!("f{f}_y_m"), format!("f{f}_err_m")]);
            }
            let refs: Vec<&str> = names.iter().map(String::as_str).collect();
            let cols = rundir::read_csv_columns(&trace, &refs)?;
            let get = |n: &str| names.iter().position(|k| k == n).map(|i| cols[i].clone()).unwrap_or_default();
            let mut top = Panel {
                title: format!("{title}: top view, {} + {}", r.algo, r.buffer),
                x_label: "y east (m)".into(),
                y_label: "x north (m)".into(),
                equal_axes: true,
                ..Default::default()
            };
            let leader: Vec<(f64, f64)> = get("leader_y_m").into_iter().zip(get("leader_x_m")).collect();
            top.series.push(Series { label: "leader".into(), points: leader, band: None });
            let mut err = Panel {
                title: format!("{title}: distance to slot"),
                x_label: "t (s)".into(),
                y_label: "m".into(),
                ..Default::default()
            };
            let t = get("t_s");
            for f in 1..=4 {
                let xy: Vec<(f64, f64)> =
                    get(&format!("f{f}_y_m")).into_iter().zip(get(&format!("f{f}_x_m"))).collect();
                top.series.push(Series { label: format!("follower {f}"), points: xy, band: None });
                let e: Vec<(f64, f64)> = t.iter().copied().zip(get(&format!("f{f}_err_m"))).collect();
                err.series.push(Series { label: format!("follower {f}"), points: e, band: None });
            }
            panels.push(top);
            panels.push(err);
        }
        let path = out.join("scenarios.png");
        plot::write_png(&path, &panels, 2, 1400, 1200)?;
        files.push(path);
    }
    let path = out.join("summary.json");
    uav_rl::policy::write_atomic(&path, serde_json::to_string_pretty(runs)?.as_bytes())?;
    files.push(path);
    Ok(files)
}

/// Per variant, the total success at every 200 episodes of each case and the steady error of
/// each scenario as mean ± the half-width of a 95 % interval over the seeds, and the first
/// variant minus each other one with Welch's interval, marked `*` where it excludes 0.
fn significance(r: &Report, variants: &[(String, String)]) -> String {
    let mut s = String::new();
    let Some(first) = variants.first() else { return s };
    let runs = |key: &(String, String)| -> Vec<&RunFigures> {
        r.runs.iter().filter(|y| (y.algo.clone(), y.buffer.clone()) == *key).collect()
    };
    let base = runs(first);
    if base.len() < 2 {
        return s;
    }
    let _ = writeln!(
        s,
        "\nMean ± 95 % interval over the seeds; in brackets {} + {} minus the variant, with Welch's 95 % interval (* excludes 0):",
        first.0, first.1
    );
    // Success in percent to one decimal, errors in metres to two.
    let cell = |v: &[f64], scale: f64| {
        let (m, h) = stats::mean_ci95(v);
        let d = if scale > 1.0 { 1 } else { 2 };
        format!("{:.d$} ± {:.d$}", scale * m, scale * h)
    };
    let diff = |a: &[f64], b: &[f64], scale: f64| {
        let (m, h) = stats::diff_ci95(a, b);
        let mark = if m.abs() > h { "*" } else { "" };
        let d = if scale > 1.0 { 1 } else { 2 };
        format!("{:+.d$} ± {:.d$}{mark}", scale * m, scale * h)
    };
    type Get = Box<dyn Fn(&RunFigures) -> Option<f64>>;
    let mut rows: Vec<(String, Get, f64)> = Vec::new();
    for case in 0..r.cases as usize {
        let n = base.iter().map(|x| x.table.get(case).map_or(0, Vec::len)).min().unwrap_or(0);
        for k in 0..n {
            rows.push((
                format!("case {} total success at {} (%)", case + 1, 200 * (k + 1)),
                Box::new(move |x: &RunFigures| x.table.get(case).and_then(|t| t.get(k)).map(|t| t.0)),
                100.0,
            ));
        }
    }
    let steady = |f: &ScenarioFigures| {
        let v: Vec<f64> = f.steady_error_m.iter().copied().filter(|e| e.is_finite()).collect();
        (!v.is_empty()).then(|| mean(v.iter().copied()))
    };
    rows.push(("scenario 1 steady error (m)".into(), Box::new(move |x: &RunFigures| steady(&x.scenario_1)), 1.0));
    rows.push(("scenario 2 steady error (m)".into(), Box::new(move |x: &RunFigures| steady(&x.scenario_2)), 1.0));
    for (label, get, scale) in &rows {
        let a: Vec<f64> = base.iter().filter_map(|x| get(x)).collect();
        let mut line = format!("  {label:<40} {}: {}", first.1, cell(&a, *scale));
        for key in &variants[1..] {
            let b: Vec<f64> = runs(key).iter().filter_map(|x| get(x)).collect();
            if b.len() >= 2 && a.len() >= 2 {
                let _ = write!(line, "; {}: {} ({})", key.1, cell(&b, *scale), diff(&a, &b, *scale));
            }
        }
        let _ = writeln!(s, "{line}");
    }
    s
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

fn spread(v: &[f64]) -> String {
    if v.is_empty() {
        return "-".into();
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!("{:.1}% [{:.1}, {:.1}]", 100.0 * mean(v.iter().copied()), 100.0 * lo, 100.0 * hi)
}

/// The report as text: Table 4.1 beside the thesis's, the ablation and the scenarios.
pub fn format_report(r: &Report) -> String {
    let mut s = String::new();
    let first = r.runs.first().map(|x| (x.algo.clone(), x.buffer.clone())).unwrap_or_default();
    let main: Vec<&RunFigures> = r.runs.iter().filter(|x| (x.algo.clone(), x.buffer.clone()) == first).collect();
    let _ = writeln!(
        s,
        "Table 4.1: success rates during training, {} + {} ({} seeds, mean [min, max]); thesis beside",
        first.0,
        first.1,
        main.len()
    );
    let _ = writeln!(
        s,
        "{:>6} {:>8} {:>14} {:>26} {:>15} {:>26}",
        "case", "episodes", "thesis total", "ours total", "thesis recent", "ours recent"
    );
    for case in 0..r.cases as usize {
        let rows = main.iter().map(|x| x.table[case].len()).min().unwrap_or(0);
        for k in 0..rows {
            let tot: Vec<f64> = main.iter().map(|x| x.table[case][k].0).collect();
            let rec: Vec<f64> = main.iter().map(|x| x.table[case][k].1).collect();
            let thesis = |t: &[[f64; 10]; 3]| {
                if r.episodes_per_case == 2_000 { format!("{:.1}%", t[case][k]) } else { "-".into() }
            };
            let _ = writeln!(
                s,
                "{:>6} {:>8} {:>14} {:>26} {:>15} {:>26}",
                case + 1,
                200 * (k + 1),
                thesis(&THESIS_TOTAL),
                spread(&tot),
                thesis(&THESIS_RECENT),
                spread(&rec)
            );
        }
    }
    let _ =
        writeln!(s, "\nBuffer ablation: recent success at the end of each case trained, and the two test scenarios");
    let _ = writeln!(
        s,
        "{:>18} {:>6} {:>22} {:>22} {:>22} {:>34} {:>34}",
        "variant",
        "seeds",
        "case 1 recent",
        "case 2 recent",
        "case 3 recent",
        "scen. 1: formed s / steady m / |a|",
        "scen. 2: formed s / steady m / |a|"
    );
    let mut seen: Vec<(String, String)> = Vec::new();
    for x in &r.runs {
        let key = (x.algo.clone(), x.buffer.clone());
        if seen.contains(&key) {
            continue;
        }
        seen.push(key.clone());
        let mine: Vec<&RunFigures> = r.runs.iter().filter(|y| (y.algo.clone(), y.buffer.clone()) == key).collect();
        let last = |c: usize| -> Vec<f64> { mine.iter().filter_map(|y| y.table[c].last().map(|t| t.1)).collect() };
        let scen = |f: &dyn Fn(&RunFigures) -> &ScenarioFigures| {
            let formed: Vec<f64> = mine.iter().map(|y| f(y).time_to_formation_s).collect();
            let never = formed.iter().filter(|t| t.is_nan()).count();
            let formed_mean = mean(formed.iter().copied().filter(|t| !t.is_nan()));
            format!(
                "{:>6} / {:>5.2} / {:>4.2}",
                if never == formed.len() {
                    "never".to_string()
                } else if never > 0 {
                    format!("{formed_mean:.1}*")
                } else {
                    format!("{formed_mean:.1}")
                },
                mean(mine.iter().map(|y| mean(f(y).steady_error_m.iter().copied()))),
                mean(mine.iter().map(|y| f(y).mean_accel_mps2)),
            )
        };
        let _ = writeln!(
            s,
            "{:>18} {:>6} {:>22} {:>22} {:>22} {:>34} {:>34}",
            format!("{} + {}", key.0, key.1),
            mine.len(),
            spread(&last(0)),
            spread(&last(1)),
            spread(&last(2)),
            scen(&|y| &y.scenario_1),
            scen(&|y| &y.scenario_2),
        );
    }
    if let Some([s1, s2]) = &r.baseline {
        let one = |f: &ScenarioFigures| {
            let formed =
                if f.time_to_formation_s.is_nan() { "never".into() } else { format!("{:.1}", f.time_to_formation_s) };
            format!("{formed:>6} / {:>5.2} / {:>4.2}", mean(f.steady_error_m.iter().copied()), f.mean_accel_mps2)
        };
        let _ = writeln!(
            s,
            "{:>18} {:>6} {:>22} {:>22} {:>22} {:>34} {:>34}",
            format!("{BASELINE} law"),
            "-",
            "-",
            "-",
            "-",
            one(s1),
            one(s2)
        );
    }
    let _ = writeln!(s, "(* some seeds never formed: the mean is over those that did)");
    s.push_str(&significance(r, &seen));
    let _ = writeln!(
        s,
        "\nSteady-state error per follower (m) and the command's rate |da/dt| (m/s³), first seed of each variant:"
    );
    let f = |e: &ScenarioFigures| {
        let errs = e.steady_error_m.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(" ");
        format!("[{errs}] rate {:.1}", e.mean_accel_rate_mps3)
    };
    for key in &seen {
        if let Some(y) = r.runs.iter().find(|y| (y.algo.clone(), y.buffer.clone()) == *key) {
            let _ = writeln!(
                s,
                "{:>18}: scenario 1 {}, scenario 2 {}",
                format!("{} + {}", key.0, key.1),
                f(&y.scenario_1),
                f(&y.scenario_2)
            );
        }
    }
    if let Some([s1, s2]) = &r.baseline {
        let _ = writeln!(s, "{:>18}: scenario 1 {}, scenario 2 {}", format!("{BASELINE} law"), f(s1), f(s2));
    }
    let trained: Vec<&RunFigures> = r.runs.iter().filter(|x| x.wall_s > 0.0).collect();
    if !trained.is_empty() {
        let wall = mean(trained.iter().map(|x| x.wall_s));
        let rate = mean(trained.iter().map(|x| x.steps as f64 / x.wall_s));
        let _ = writeln!(
            s,
            "mean training wall time {wall:.1} s per run ({} episodes), {rate:.0} env steps/s per run",
            r.cases * r.episodes_per_case
        );
    }
    for f in &r.files {
        let _ = writeln!(s, "wrote {}", f.display());
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn case_tables_count_total_and_recent() {
        let mut s = vec![0.0; 200];
        s.extend(vec![1.0; 200]);
        s.extend(vec![1.0; 400]);
        let t = case_table(&s, 400, 0);
        assert_eq!(t, vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(case_table(&s, 400, 1), vec![(1.0, 1.0), (1.0, 1.0)]);
        assert!(case_table(&s, 400, 2).is_empty());
    }

    #[test]
    fn significance_marks_only_differences_whose_interval_excludes_zero() {
        let run = |buffer: &str, seed: u64, success: f64, steady: f64| RunFigures {
            algo: "td3".into(),
            buffer: buffer.into(),
            seed,
            run_dir: PathBuf::new(),
            table: vec![vec![(success, success)]],
            wall_s: 0.0,
            steps: 0,
            scenario_1: ScenarioFigures {
                time_to_formation_s: 1.0,
                steady_error_m: [steady; 4],
                mean_accel_mps2: 1.0,
                mean_accel_rate_mps3: 1.0,
                success: true,
            },
            scenario_2: ScenarioFigures {
                time_to_formation_s: 1.0,
                steady_error_m: [1.0; 4],
                mean_accel_mps2: 1.0,
                mean_accel_rate_mps3: 1.0,
                success: true,
            },
            success: Vec::new(),
        };
        let mut runs = Vec::new();
        for seed in 0..5 {
            let jitter = 0.01 * seed as f64;
            // Success far apart between the variants, steady error the same but for noise.
            runs.push(run("per-dcrb", seed, 0.9 + jitter, 1.0 + jitter));
            runs.push(run("uniform", seed, 0.2 + jitter, 1.0 + jitter));
        }
        let r = Report { runs, baseline: None, episodes_per_case: 200, cases: 1, files: Vec::new() };
        let variants = vec![("td3".to_string(), "per-dcrb".to_string()), ("td3".to_string(), "uniform".to_string())];
        let text = significance(&r, &variants);
        let line = |what: &str| text.lines().find(|l| l.contains(what)).unwrap_or_default().to_string();
        let success = line("case 1 total success at 200");
        assert!(success.contains("per-dcrb: 92.0 ± 2.0") && success.contains("(+70.0 ± "), "{text}");
        assert!(success.ends_with("*)"), "{text}");
        let steady = line("scenario 1 steady error");
        assert!(steady.contains("per-dcrb: 1.02 ± 0.02") && steady.contains("(+0.00 ± "), "{text}");
        assert!(!steady.contains('*'), "{text}");
        // One seed per variant: no interval to give.
        let r1 = Report { runs: r.runs[..2].to_vec(), ..r };
        assert!(significance(&r1, &variants).is_empty());
    }

    #[test]
    fn variants_parse_and_reject() {
        assert_eq!(parse_variants("td3:per,ddpg:uniform").unwrap().len(), 2);
        let e = parse_variants("td3:derb").unwrap_err().to_string();
        assert!(e.contains("td3:per-dcrb"), "{e}");
    }
}
