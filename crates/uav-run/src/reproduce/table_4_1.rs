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
    pub(super) success: Vec<f64>,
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
        super::table_4_1_report::format_report(self)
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
    fn variants_parse_and_reject() {
        assert_eq!(parse_variants("td3:per,ddpg:uniform").unwrap().len(), 2);
        let e = parse_variants("td3:derb").unwrap_err().to_string();
        assert!(e.contains("td3:per-dcrb"), "{e}");
    }
}
