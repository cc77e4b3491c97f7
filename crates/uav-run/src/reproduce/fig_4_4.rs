//! `uav reproduce fig-4.4`: section 4.1's comparison of DQN, DDPG and DERB-DDPG on path
//! following, over several seeds, beside the thesis's figures.
//!
//! Every (algorithm, seed) pair is an ordinary `uav train path-following` run in
//! `OUT/runs/<algo>__<seed>/`, trained in parallel, one per core. A run already complete with
//! the same config is reused, so an interrupted reproduction resumes where it stopped.
//! From the runs' `metrics.csv` it draws the curves of Figs. 4.4-4.6 (success rate,
//! accumulated reward, mean cross-track error, each over a moving window of 10 episodes,
//! mean and spread across seeds), and it flies every trained policy on the two evaluation
//! paths (like Figs. 4.7 and 4.8).
//!
//! Fig. 4.4 is drawn two ways. The thesis counts effective episodes among the training
//! episodes, flown with exploration noise; beside it, the same definition on the
//! deterministic evaluations every run makes every [`EVAL_EVERY_EPISODES`] episodes, on fixed
//! seeds disjoint from training (`train.eval_every_episodes`, `train.eval_fixed_seeds`). The
//! vector-field guidance law (`uav eval`'s `vector-field` baseline) flies the two evaluation
//! paths beside the policies, so a cross-track error has a classical figure to be read
//! against.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{Figure, Options};
use crate::config::Overrides;
use crate::error::{Result, RunError};
use crate::eval::{Baselines, EvalOptions};
use crate::grid::{self, Job};
use crate::plot::{self, Panel, Series};
use crate::rundir;

/// `uav reproduce fig-4.4`.
pub const FIGURE: Figure = Figure {
    name: "fig-4.4",
    summary: "DQN vs DDPG vs DERB-DDPG path following (Figs. 4.4-4.8), over seeds",
    options: &["seeds", "episodes"],
    run: |o| Ok(Box::new(reproduce(o)?)),
};

/// The algorithms compared, in the thesis's order.
pub const ALGOS: [&str; 3] = ["dqn", "ddpg", "derb-ddpg"];

/// The thesis's episode at which each algorithm first reaches 80% success (Fig. 4.4);
/// `None`: never within 2,000 episodes.
pub const THESIS_EPISODE_80: [Option<u64>; 3] = [None, Some(2_000), Some(1_500)];

/// The window over which "holds 80%" is judged: the first episode whose trailing
/// `HOLD_WINDOW` episodes succeeded at least 80% of the time. A window of 10 (the figure's
/// smoothing) crosses 80% on a lucky streak long before the rate holds.
pub const HOLD_WINDOW: usize = 100;

/// Training episodes between the runs' deterministic evaluations (the path-following
/// preset's `train.eval_every_episodes`).
pub const EVAL_EVERY_EPISODES: u64 = 50;

/// The trailing episodes whose evaluations are averaged for "holds 80 %" and for the
/// milestones (five evaluations, 50 episodes flown).
pub const EVAL_HOLD_EPISODES: u64 = 250;

/// The episode by which the target asks DERB-DDPG to hold 80 % on deterministic
/// evaluations.
pub const EVAL_TARGET_EPISODE: u64 = 1_500;

/// The guidance baseline flown beside the policies.
pub const BASELINE: &str = "vector-field";

/// One training run's figures.
#[derive(Debug, Clone, Serialize)]
pub struct RunFigures {
    /// Algorithm.
    pub algo: String,
    /// Seed.
    pub seed: u64,
    /// Its run directory.
    pub run_dir: PathBuf,
    /// Per-episode success (0/1), return and mean |cross-track error| (m).
    #[serde(skip)]
    pub episodes: Vec<(f64, f64, f64)>,
    /// First episode (1-based) at which the trailing [`HOLD_WINDOW`] success rate is >= 80%.
    pub episode_80: Option<u64>,
    /// First episode at which the moving-window-10 success rate reaches 80%.
    pub episode_80_w10: Option<u64>,
    /// Deterministic evaluations: (training episodes done, success rate).
    pub evals: Vec<(f64, f64)>,
    /// First training episode after which a deterministic evaluation succeeds >= 80 % (one
    /// evaluation of 10 episodes: the analogue of the window-10 curve).
    pub eval_episode_80: Option<u64>,
    /// First training episode at which the evaluations of the trailing 250 episodes (five,
    /// 50 episodes flown) succeed >= 80 % on average: the rate holds, not one lucky draw.
    pub eval_episode_80_hold: Option<u64>,
    /// Success rate of the last 200 episodes.
    pub recent_success: f64,
    /// Mean |cross-track error| of the last 200 episodes (m).
    pub recent_cross_track_m: f64,
    /// Wall time of the training (s; 0 when an earlier run was reused).
    pub wall_s: f64,
    /// Environment steps.
    pub steps: u64,
    /// Evaluation on the curve path: mean and max |cross-track error| (m), success rate.
    pub curve: (f64, f64, f64),
    /// Evaluation on the figure-eight path.
    pub complex: (f64, f64, f64),
}

/// The guidance baseline's figures on the evaluation paths: mean and max |cross-track
/// error| (m), success rate.
#[derive(Debug, Clone, Serialize)]
pub struct BaselineFigures {
    /// Its name.
    pub name: String,
    /// On the curve path.
    pub curve: (f64, f64, f64),
    /// On the figure-eight path.
    pub complex: (f64, f64, f64),
}

/// The whole comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Training episodes per run.
    pub episodes: u64,
    /// Every run.
    pub runs: Vec<RunFigures>,
    /// The guidance law on the same evaluation episodes.
    pub baseline: Option<BaselineFigures>,
    /// Files written.
    pub files: Vec<PathBuf>,
}

impl super::Report for Report {
    fn text(&self) -> String {
        super::fig_4_4_report::format_report(self, self.episodes)
    }

    fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

fn read_metrics(dir: &Path) -> Result<Vec<(f64, f64, f64)>> {
    let c = rundir::read_metric_columns(dir, &["success", "return", "mean_cross_track_error_m"])?;
    Ok((0..c[0].len()).map(|i| (c[0][i], c[1][i], c[2][i])).collect())
}

/// `(episode, success_rate)` of every deterministic evaluation of the run in `dir` that
/// reports one.
fn read_evals(dir: &Path) -> Result<Vec<(f64, f64)>> {
    let c = rundir::read_csv_columns(&dir.join("evaluations.csv"), &["episode", "success_rate"])?;
    Ok(c[0].iter().zip(&c[1]).filter(|(e, s)| e.is_finite() && s.is_finite()).map(|(&e, &s)| (e, s)).collect())
}

/// The first evaluation whose success rate is >= 80 %.
fn first_eval_reaching(evals: &[(f64, f64)]) -> Option<u64> {
    evals.iter().find(|(_, s)| *s >= 0.8 - 1e-12).map(|(e, _)| *e as u64)
}

/// The first evaluation at which the mean of the evaluations in the trailing
/// `EVAL_HOLD_EPISODES` episodes (a full window of them) is >= 80 %.
fn first_eval_holding(evals: &[(f64, f64)]) -> Option<u64> {
    let full = (EVAL_HOLD_EPISODES / EVAL_EVERY_EPISODES) as usize;
    (0..evals.len()).find_map(|i| {
        let e = evals[i].0;
        let window: Vec<f64> =
            evals[..=i].iter().filter(|(x, _)| *x > e - EVAL_HOLD_EPISODES as f64).map(|(_, s)| *s).collect();
        let mean = window.iter().sum::<f64>() / window.len() as f64;
        (window.len() >= full && mean >= 0.8 - 1e-12).then_some(e as u64)
    })
}

pub(crate) fn first_reaching(success: &[f64], window: usize) -> Option<u64> {
    let ma = plot::moving_average(success, window);
    ma.iter().enumerate().find(|(i, v)| *i + 1 >= window && **v >= 0.8 - 1e-12).map(|(i, _)| i as u64 + 1)
}

/// Trains (or reuses) every run, evaluates the policies and writes the report files.
pub fn reproduce(o: &Options) -> Result<Report> {
    let seeds = super::seeds(o, 0..5)?;
    let episodes = o.episodes.unwrap_or(2_000);
    let eval_episodes = 10;
    if episodes == 0 {
        return Err(RunError::usage("invalid value '0' for '--episodes' (accepted: an integer >= 1)"));
    }
    crate::error::create_dir_all(&o.out.join("runs")).map_err(RunError::as_usage)?;
    let pairs: Vec<(&str, u64)> = ALGOS.iter().flat_map(|a| seeds.iter().map(move |s| (*a, *s))).collect();
    let jobs: Vec<Job> = pairs
        .iter()
        .map(|&(algo, seed)| Job {
            label: format!("{algo} seed {seed}"),
            dir: o.out.join("runs").join(format!("{algo}__{seed}")),
            name: "path-following".into(),
            overrides: Overrides {
                algo: Some(algo.into()),
                seed: Some(seed),
                episodes: Some(episodes),
                ..Overrides::default()
            },
        })
        .collect();
    let done = grid::run_complete(&jobs, o.jobs, &o.control)?;
    let mut runs = Vec::new();
    for (&(algo, seed), d) in pairs.iter().zip(done) {
        let dir = d.dir.clone();
        let episodes_rows = read_metrics(&dir)?;
        let success: Vec<f64> = episodes_rows.iter().map(|e| e.0).collect();
        let tail = &episodes_rows[episodes_rows.len().saturating_sub(200)..];
        let eval = |scenario: &str| -> Result<(f64, f64, f64)> {
            let s = crate::eval::evaluate_run(&dir, &eval_options(&dir, scenario, eval_episodes, Baselines::None))?;
            Ok(figures(&s.policy))
        };
        let evals = read_evals(&dir)?;
        runs.push(RunFigures {
            algo: algo.to_string(),
            seed,
            eval_episode_80: first_eval_reaching(&evals),
            eval_episode_80_hold: first_eval_holding(&evals),
            evals,
            episode_80: first_reaching(&success, HOLD_WINDOW),
            episode_80_w10: first_reaching(&success, 10),
            recent_success: tail.iter().map(|e| e.0).sum::<f64>() / tail.len().max(1) as f64,
            recent_cross_track_m: tail.iter().map(|e| e.2).sum::<f64>() / tail.len().max(1) as f64,
            wall_s: d.wall_s(),
            steps: d.steps(),
            curve: eval("curve")?,
            complex: eval("complex")?,
            episodes: episodes_rows,
            run_dir: dir,
        });
    }
    // The guidance law flies the same evaluation episodes (it needs no training; any run
    // directory gives the task's config).
    let baseline = match runs.first() {
        Some(r) => {
            let fly = |scenario: &str| -> Result<(f64, f64, f64)> {
                let opts = eval_options(&r.run_dir, scenario, eval_episodes, Baselines::Named(vec![BASELINE.into()]));
                let s = crate::eval::evaluate_run(&r.run_dir, &EvalOptions { trace: None, ..opts })?;
                Ok(figures(s.baseline(BASELINE)?))
            };
            Some(BaselineFigures { name: BASELINE.into(), curve: fly("curve")?, complex: fly("complex")? })
        }
        None => None,
    };
    let files = write_files(&o.out, &runs)?;
    Ok(Report { episodes, runs, baseline, files })
}

/// The evaluation of Figs. 4.7/4.8: `episodes` episodes of `scenario` from seed
/// 2,000,000,000 (disjoint from training and from the runs' own evaluations).
fn eval_options(dir: &Path, scenario: &str, episodes: u32, baselines: Baselines) -> EvalOptions {
    EvalOptions {
        episodes: Some(episodes),
        seed: 2_000_000_000,
        scenario: Some(scenario.into()),
        baselines,
        trace: Some(dir.join(format!("trace-{scenario}.csv"))),
        ..EvalOptions::default()
    }
}

/// Mean and max |cross-track error| (m) and success rate of a batch of episodes.
fn figures(s: &uav_rl::eval::Summary) -> (f64, f64, f64) {
    let mean = s.metric("mean_cross_track_error_m").map(|m| m.mean).unwrap_or(f64::NAN);
    let max = s.metric("max_cross_track_error_m").map(|m| m.worst).unwrap_or(f64::NAN);
    (mean, max, s.success_rate.unwrap_or(f64::NAN))
}

/// Mean, min and max across seeds of a per-episode quantity after a moving window of 10.
fn curve(runs: &[&RunFigures], pick: impl Fn(&(f64, f64, f64)) -> f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let smoothed: Vec<Vec<f64>> =
        runs.iter().map(|r| plot::moving_average(&r.episodes.iter().map(&pick).collect::<Vec<_>>(), 10)).collect();
    let n = smoothed.iter().map(Vec::len).min().unwrap_or(0);
    let (mut mean, mut lo, mut hi) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..n {
        let col: Vec<f64> = smoothed.iter().map(|s| s[i]).collect();
        mean.push(col.iter().sum::<f64>() / col.len() as f64);
        lo.push(col.iter().copied().fold(f64::INFINITY, f64::min));
        hi.push(col.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    }
    (mean, lo, hi)
}

/// Mean, min and max across seeds of the deterministic success rate at every evaluation
/// episode all seeds have: `(episode, mean, min, max)`.
fn eval_curve(runs: &[&RunFigures]) -> Vec<(u64, f64, f64, f64)> {
    let Some(first) = runs.first() else { return Vec::new() };
    first
        .evals
        .iter()
        .filter_map(|&(episode, _)| {
            let col: Vec<f64> = runs
                .iter()
                .map(|r| r.evals.iter().find(|(e, _)| *e == episode).map(|(_, s)| *s))
                .collect::<Option<_>>()?;
            let mean = col.iter().sum::<f64>() / col.len() as f64;
            let lo = col.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            Some((episode as u64, mean, lo, hi))
        })
        .collect()
}

fn write_files(out: &Path, runs: &[RunFigures]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let mut csv = String::from(
        "algo,episode,success_w10_mean,success_w10_min,success_w10_max,return_w10_mean,return_w10_min,return_w10_max,cross_track_w10_mean_m,cross_track_w10_min_m,cross_track_w10_max_m,eval_success_mean,eval_success_min,eval_success_max\n",
    );
    let mut panels = vec![
        Panel {
            title: "Fig. 4.4: success rate (window 10)".into(),
            x_label: "episode".into(),
            y_label: "success rate".into(),
            ..Default::default()
        },
        Panel {
            title: "Fig. 4.5: accumulated reward (window 10)".into(),
            x_label: "episode".into(),
            y_label: "return".into(),
            ..Default::default()
        },
        Panel {
            title: "Fig. 4.6: mean cross-track error (window 10)".into(),
            x_label: "episode".into(),
            y_label: "m".into(),
            ..Default::default()
        },
        Panel {
            title: format!("Fig. 4.4 on deterministic evaluations (every {EVAL_EVERY_EPISODES} episodes, fixed seeds)"),
            x_label: "episode".into(),
            y_label: "success rate".into(),
            ..Default::default()
        },
    ];
    for algo in ALGOS {
        let mine: Vec<&RunFigures> = runs.iter().filter(|r| r.algo == algo).collect();
        if mine.is_empty() {
            continue;
        }
        let curves = [curve(&mine, |e| e.0), curve(&mine, |e| e.1), curve(&mine, |e| e.2)];
        let evals = eval_curve(&mine);
        for i in 0..curves[0].0.len() {
            let _ = write!(csv, "{algo},{}", i + 1);
            for c in &curves {
                let _ = write!(csv, ",{},{},{}", c.0[i], c.1[i], c.2[i]);
            }
            match evals.iter().find(|e| e.0 == i as u64 + 1) {
                Some(e) => {
                    let _ = write!(csv, ",{},{},{}", e.1, e.2, e.3);
                }
                None => csv.push_str(",,,"),
            }
            csv.push('\n');
        }
        if !evals.is_empty() {
            panels[3].series.push(Series {
                label: format!("{algo} ({} seeds)", mine.len()),
                points: evals.iter().map(|e| (e.0 as f64, e.1)).collect(),
                band: Some((evals.iter().map(|e| e.2).collect(), evals.iter().map(|e| e.3).collect())),
            });
        }
        for (panel, (mean, lo, hi)) in panels.iter_mut().zip(curves) {
            panel.series.push(Series {
                label: format!("{algo} ({} seeds)", mine.len()),
                points: mean.iter().enumerate().map(|(i, v)| (i as f64 + 1.0, *v)).collect(),
                band: Some((lo, hi)),
            });
        }
    }
    let path = out.join("fig-4.4.csv");
    uav_rl::policy::write_atomic(&path, csv.as_bytes())?;
    files.push(path);
    let path = out.join("fig-4.4-4.6.png");
    plot::write_png(&path, &panels, 2, 1400, 1000)?;
    files.push(path);

    // Figs. 4.7/4.8: the first seed of every algorithm on both evaluation paths.
    let mut traj = Vec::new();
    for scenario in ["curve", "complex"] {
        let mut panel = Panel {
            title: format!(
                "{} path (first seed of each algorithm)",
                if scenario == "curve" { "Fig. 4.7: curve" } else { "Fig. 4.8: figure-eight" }
            ),
            x_label: "east (m)".into(),
            y_label: "north (m)".into(),
            equal_axes: true,
            ..Default::default()
        };
        let mut reference = None;
        for algo in ALGOS {
            let Some(r) = runs.iter().find(|r| r.algo == algo) else { continue };
            let trace = r.run_dir.join(format!("trace-{scenario}.csv"));
            let (points, path_pts) = read_trace(&trace)?;
            reference.get_or_insert(path_pts);
            panel.series.push(Series { label: algo.into(), points, band: None });
        }
        if let Some(path_pts) = reference {
            panel.series.push(Series { label: "reference".into(), points: path_pts, band: None });
        }
        traj.push(panel);
    }
    let path = out.join("fig-4.7-4.8.png");
    plot::write_png(&path, &traj, 2, 1400, 700)?;
    files.push(path);
    let summary = serde_json::to_string_pretty(runs)?;
    let path = out.join("summary.json");
    uav_rl::policy::write_atomic(&path, summary.as_bytes())?;
    files.push(path);
    Ok(files)
}

/// The flown track `(east, north)` of a trace, and the reference path rebuilt from the
/// trace's cross-track error (the point on the path beside the aircraft).
/// Points `(x, y)` of a plotted line.
type Line = Vec<(f64, f64)>;

fn read_trace(path: &Path) -> Result<(Line, Line)> {
    let c = rundir::read_csv_columns(path, &["north_m", "east_m", "cross_track_m", "path_heading_rad"])?;
    let (n, e, ct, hd) = (&c[0], &c[1], &c[2], &c[3]);
    let flown = e.iter().copied().zip(n.iter().copied()).collect();
    // The aircraft sits `ct` to the left of the path, whose left normal is (sin h, -cos h) in
    // north-east.
    let reference = (0..n.len())
        .map(|i| {
            let (s, co) = hd[i].sin_cos();
            (e[i] + ct[i] * co, n[i] - ct[i] * s)
        })
        .collect();
    Ok((flown, reference))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evaluations_reach_and_hold_eighty_percent() {
        assert_eq!(first_eval_reaching(&[(50.0, 0.5), (100.0, 0.8), (150.0, 0.6)]), Some(100));
        assert_eq!(first_eval_reaching(&[(50.0, 0.7)]), None);
        let e: Vec<(f64, f64)> = [0.9, 0.9, 0.9, 0.9, 0.3, 0.9, 0.9, 0.9, 0.9, 0.9]
            .iter()
            .enumerate()
            .map(|(i, &s)| (50.0 * (i + 1) as f64, s))
            .collect();
        // Episodes 50-200 average 0.9 but are only four evaluations; every full window that
        // holds the 0.3 at 250 averages 0.78; the first without it ends at 500.
        assert_eq!(first_eval_holding(&e), Some(500));
    }

    #[test]
    fn holding_eighty_percent_needs_the_whole_window() {
        let mut s = vec![0.0; 50];
        s.extend(vec![1.0; 200]);
        assert_eq!(first_reaching(&s, 10), Some(58));
        assert_eq!(first_reaching(&s, 100), Some(130));
        assert_eq!(first_reaching(&[1.0; 50], 100), None);
    }
}
