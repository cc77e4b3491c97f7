//! `uav reproduce fig-4.28`: TILT (Algorithm 5) and TD3 from scratch trained once per seed
//! (`--seeds`, or the one `--seed`), then the PID expert, the cloned (BC), polished (BC+TD3)
//! and transferred policies and TD3 from scratch flown on each model ("sim", "real") and
//! platform motion, counted by Fig. 4.27's classes, per seed and as mean and spread over
//! the seeds, beside the thesis's findings (its bar heights are not printed).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;
use uav_rl::eval::Episode;

use super::{Figure, Options};
use crate::config::Overrides;
use crate::error::{Result, RunError};
use crate::eval::{Baselines, EvalOptions, Flown};
use crate::grid::{self, Job};
use crate::plot::{BarGroup, BarPanel};

/// `uav reproduce fig-4.28`.
pub const FIGURE: Figure = Figure {
    name: "fig-4.28",
    summary: "TILT auto-landing: PID, BC, BC+TD3, transfer and TD3 from scratch on both models (Figs. 4.28-4.29)",
    options: &["seed", "seeds", "trials", "set"],
    run: |o| Ok(Box::new(reproduce(o)?)),
};

/// Landing counts of a batch of trials (Fig. 4.27's classes).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct LandingEval {
    /// The seed of the training runs the policy comes from (the PID's row: the same seed's
    /// evaluation).
    pub seed: u64,
    /// Who flew: pid, a run's stage, a directory.
    pub controller: String,
    /// sim or real.
    pub model: String,
    /// shuttle, circle or both.
    pub platform: String,
    /// Trials flown.
    pub trials: u32,
    /// Centre landings.
    pub centre: u32,
    /// Platform landings.
    pub platform_landings: u32,
    /// Failures.
    pub failure: u32,
    /// Mean horizontal error at touchdown over the landings on the deck (m).
    pub mean_horizontal_error_m: f64,
    /// Mean sink rate at touchdown over the landings on the deck (m/s).
    pub mean_sink_m_s: f64,
    /// Mean return.
    pub mean_return: f64,
}

impl LandingEval {
    /// Centre plus platform landings over the trials.
    pub fn success_rate(&self) -> f64 {
        f64::from(self.centre + self.platform_landings) / f64::from(self.trials.max(1))
    }
}

impl LandingEval {
    /// The counts and touchdown figures of `flown`: landings (centre or platform) give the
    /// mean error and sink rate, failures do not.
    fn of(seed: u64, controller: &str, model: &str, platform: &str, flown: &[Episode], names: &[&str]) -> Self {
        let at = |n: &str| names.iter().position(|m| *m == n);
        let (class, err, sink) =
            (at("landing_class"), at("touchdown_horizontal_error_m"), at("touchdown_sink_speed_m_s"));
        let value = |e: &Episode, i: Option<usize>| i.and_then(|i| e.info.metrics.get(i).copied()).unwrap_or(f64::NAN);
        let mut counts = [0u32; 3];
        let (mut e_sum, mut s_sum, mut landed, mut ret) = (0.0, 0.0, 0u32, 0.0);
        for e in flown {
            let c = value(e, class);
            let k = if c == 0.0 {
                0
            } else if c == 1.0 {
                1
            } else {
                2
            };
            counts[k] += 1;
            if k < 2 {
                e_sum += value(e, err);
                s_sum += value(e, sink);
                landed += 1;
            }
            ret += e.ret;
        }
        let trials = flown.len() as u32;
        LandingEval {
            seed,
            controller: controller.into(),
            model: model.into(),
            platform: platform.into(),
            trials,
            centre: counts[0],
            platform_landings: counts[1],
            failure: counts[2],
            mean_horizontal_error_m: if landed > 0 { e_sum / f64::from(landed) } else { f64::NAN },
            mean_sink_m_s: if landed > 0 { s_sum / f64::from(landed) } else { f64::NAN },
            mean_return: ret / f64::from(trials.max(1)),
        }
    }
}

/// One cell of the figure over the seeds: percentages of the trials, mean and sample
/// standard deviation over the seeds (0 for one seed).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CellStats {
    /// Who flew.
    pub controller: String,
    /// sim or real.
    pub model: String,
    /// shuttle or circle.
    pub platform: String,
    /// The seeds averaged.
    pub seeds: usize,
    /// Centre landings (%): mean, standard deviation.
    pub centre: (f64, f64),
    /// Platform landings (%).
    pub platform_landings: (f64, f64),
    /// Failures (%).
    pub failure: (f64, f64),
    /// Centre plus platform landings (%).
    pub landed: (f64, f64),
}

impl CellStats {
    fn of(rows: &[&LandingEval]) -> Option<Self> {
        let first = rows.first()?;
        let pct = |f: &dyn Fn(&LandingEval) -> u32| -> (f64, f64) {
            let v: Vec<f64> = rows.iter().map(|r| 100.0 * f64::from(f(r)) / f64::from(r.trials.max(1))).collect();
            mean_spread(&v)
        };
        Some(Self {
            controller: first.controller.clone(),
            model: first.model.clone(),
            platform: first.platform.clone(),
            seeds: rows.len(),
            centre: pct(&|r| r.centre),
            platform_landings: pct(&|r| r.platform_landings),
            failure: pct(&|r| r.failure),
            landed: pct(&|r| r.centre + r.platform_landings),
        })
    }
}

/// The whole comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The seeds trained.
    pub seeds: Vec<u64>,
    /// Every evaluation, per seed.
    pub rows: Vec<LandingEval>,
    /// Each controller, model and platform over the seeds.
    pub cells: Vec<CellStats>,
    /// Wall time of each training (s; 0 when reused), by run (`seed-S/tilt`).
    pub training_wall_s: Vec<(String, f64)>,
    /// Wall time of each TILT stage and of TD3 from scratch (s), by stage, over the seeds
    /// (mean, standard deviation), as the runs recorded them (reused runs included).
    pub stage_wall_s: Vec<(String, (f64, f64))>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// The thesis's findings, quoted.
    pub thesis: Vec<String>,
    /// Whether each finding holds in ours.
    pub findings: Vec<(String, bool)>,
}

/// The thesis's words on Figs. 4.28 and 4.29 (the figures' bar heights are not printed).
pub const THESIS_FINDINGS: [&str; 4] = [
    "Fig. 4.28 (simulation, 100 landings per stage): the PID controller, the imitating target, has a good performance",
    "Fig. 4.28: after imitation learning the trained algorithm performs very close to the PID controller",
    "Fig. 4.28: with polishing learning the algorithm has the highest landing success rate in simulation",
    "Fig. 4.29 (real flights, 10 trials): trained in simulation it performs poorly in real flights; after transfer learning the overall performance improved greatly",
];

impl super::Report for Report {
    fn text(&self) -> String {
        format_report(self)
    }

    fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

/// Flies the policy of `dir` (and the PID expert when `with_pid`) on `scenario`.
fn fly(dir: &Path, scenario: &str, trials: u32, seed: u64, with_pid: bool) -> Result<(Vec<Flown>, Vec<&'static str>)> {
    let opts = EvalOptions {
        episodes: Some(trials),
        seed,
        scenario: Some(scenario.into()),
        baselines: if with_pid { Baselines::Named(vec!["pid".into()]) } else { Baselines::None },
        no_log: true,
        ..EvalOptions::default()
    };
    let f = crate::eval::fly_run(dir, &opts)?;
    Ok((f.controllers, f.metric_names))
}

/// Trains (or reuses) both runs, flies every controller on both models and platform
/// motions, writes the CSV, the bar charts and `summary.json`.
pub fn reproduce(o: &Options) -> Result<Report> {
    let trials = o.trials.unwrap_or(100);
    if !(1..=1_000_000).contains(&trials) {
        return Err(RunError::usage(format!(
            "invalid value '{trials}' for '--trials' (accepted: an integer in 1..=1000000)"
        )));
    }
    let seeds = match (&o.seeds, o.seed) {
        (Some(_), Some(_)) => return Err(RunError::usage("--seed and --seeds: give one of them")),
        (Some(_), None) => super::seeds(o, 0..1)?,
        (None, seed) => vec![seed.unwrap_or(1)],
    };
    crate::error::create_dir_all(&o.out).map_err(RunError::as_usage)?;
    let runs = [("tilt", "bc+td3+transfer"), ("td3-scratch", "none")];
    let seed_dir = |seed: u64| o.out.join(format!("seed-{seed}"));
    let mut jobs = Vec::new();
    for &seed in &seeds {
        for (name, stages) in runs {
            let mut sets = vec![format!("tilt.stages=\"{stages}\"")];
            sets.extend(o.sets.iter().cloned());
            jobs.push(Job {
                label: format!("landing {name} seed {seed}"),
                dir: seed_dir(seed).join(name),
                name: "landing".into(),
                overrides: Overrides { seed: Some(seed), sets, ..Overrides::default() },
            });
        }
    }
    let done = grid::run_complete(&jobs, o.jobs, &o.control)?;
    let training_wall_s = jobs
        .iter()
        .zip(&done)
        .map(|(j, d)| (j.dir.strip_prefix(&o.out).unwrap_or(&j.dir).display().to_string(), d.wall_s()))
        .collect();
    let eval_seed = 2_000_000_000;
    let mut rows = Vec::new();
    let mut stage_times: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
    for &seed in &seeds {
        let tilt = seed_dir(seed).join("tilt");
        let scratch = seed_dir(seed).join("td3-scratch");
        for dir in [&tilt, &scratch] {
            for (stage, secs) in crate::train::tilt::StageTimes::read(dir).wall_s {
                stage_times.entry(stage).or_default().push(secs);
            }
        }
        for model in ["sim", "real"] {
            for motion in ["shuttle", "circle"] {
                let scenario = if model == "real" { format!("{motion}-real") } else { motion.to_string() };
                let mut first = true;
                for (label, dir) in [
                    ("bc", tilt.join("stage1-bc")),
                    ("bc+td3", tilt.join("stage2-polish")),
                    ("bc+td3+transfer", tilt.join("stage3-transfer")),
                    ("td3-scratch", scratch.join("td3-scratch")),
                ] {
                    // The PID expert flies with the first controller, on the TILT run's settings.
                    let (flown, names) = fly(&dir, &scenario, trials, eval_seed, first)?;
                    if first {
                        let pid = flown
                            .iter()
                            .find(|f| f.controller == "pid")
                            .ok_or_else(|| RunError::failed("no PID flight"))?;
                        rows.push(LandingEval::of(seed, "pid", model, motion, &pid.episodes, &names));
                        first = false;
                    }
                    rows.push(LandingEval::of(seed, label, model, motion, &flown[0].episodes, &names));
                }
            }
        }
    }
    let stage_wall_s = stage_times.into_iter().map(|(s, v)| (s, mean_spread(&v))).collect();
    let mut cells = Vec::new();
    for r in rows.iter().filter(|r| r.seed == seeds[0]) {
        let same: Vec<&LandingEval> = rows
            .iter()
            .filter(|x| x.controller == r.controller && x.model == r.model && x.platform == r.platform)
            .collect();
        cells.extend(CellStats::of(&same));
    }
    // The PID rows come first in each cell, as the thesis's figures show them.
    let mut files = Vec::new();
    let mut csv = String::from(
        "seed,controller,model,platform,trials,centre,platform_landings,failure,success_rate,mean_horizontal_error_m,mean_sink_m_s,mean_return\n",
    );
    for r in &rows {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            r.seed,
            r.controller,
            r.model,
            r.platform,
            r.trials,
            r.centre,
            r.platform_landings,
            r.failure,
            r.success_rate(),
            r.mean_horizontal_error_m,
            r.mean_sink_m_s,
            r.mean_return
        )
        .expect("writing to a string");
    }
    let csv_path = o.out.join("landing_success.csv");
    uav_rl::policy::write_atomic(&csv_path, csv.as_bytes())?;
    files.push(csv_path);
    for (fig, model, controllers) in [
        ("fig-4.28.png", "sim", vec!["pid", "bc", "bc+td3", "td3-scratch"]),
        ("fig-4.29.png", "real", vec!["pid", "bc", "bc+td3", "bc+td3+transfer", "td3-scratch"]),
    ] {
        let panels: Vec<BarPanel> = ["shuttle", "circle"]
            .iter()
            .map(|m| BarPanel {
                title: format!("{} model, {m} platform ({trials} trials, mean of {} seeds)", model, seeds.len()),
                y_label: "landings (%)".into(),
                segment_names: vec!["centre".into(), "platform".into()],
                y_max: 100.0,
                groups: controllers
                    .iter()
                    .filter_map(|c| cells.iter().find(|r| r.controller == *c && r.model == model && r.platform == *m))
                    .map(|r| BarGroup {
                        label: r.controller.clone(),
                        segments: vec![r.centre.0, r.platform_landings.0],
                    })
                    .collect(),
            })
            .collect();
        let path = o.out.join(fig);
        crate::plot::write_bars_png(&path, &panels, 1400, 520)?;
        files.push(path);
    }
    let cell = |c: &str, model: &str, m: &str| {
        cells.iter().find(|r| r.controller == c && r.model == model && r.platform == m).cloned()
    };
    let landed = |c: &str, model: &str, m: &str| cell(c, model, m).map(|r| r.landed.0).unwrap_or(f64::NAN);
    let mut findings = Vec::new();
    for m in ["shuttle", "circle"] {
        let (pid, bc, pol) = (landed("pid", "sim", m), landed("bc", "sim", m), landed("bc+td3", "sim", m));
        findings.push((format!("{m}: PID lands in simulation (success >= 90 %)"), pid >= 90.0));
        findings.push((format!("{m}: BC within 10 points of PID in simulation"), (bc - pid).abs() <= 10.0));
        findings.push((format!("{m}: BC+TD3 highest in simulation (>= PID and BC)"), pol >= pid && pol >= bc));
        let (before, after) = (landed("bc+td3", "real", m), landed("bc+td3+transfer", "real", m));
        findings.push((format!("{m}: on the real model BC+TD3 is worse than in simulation"), before < pol));
        findings.push((format!("{m}: transfer improves the real-model success"), after > before));
        // The acceptance points of the TILT work, on the means over the seeds.
        let failures = cell("bc+td3+transfer", "real", m).map(|r| r.failure.0).unwrap_or(f64::NAN);
        findings.push((
            format!("{m}: after transfer, real-model landings >= PID's and failures <= 5 %"),
            after >= landed("pid", "real", m) && failures <= 5.0,
        ));
        findings.push((
            format!("{m}: after transfer, simulated landings within 5 points of BC+TD3's"),
            (landed("bc+td3+transfer", "sim", m) - pol).abs() <= 5.0,
        ));
        let centre = |c: &str| cell(c, "sim", m).map(|r| r.centre.0).unwrap_or(f64::NAN);
        findings
            .push((format!("{m}: BC+TD3's centre landings in simulation >= BC's"), centre("bc+td3") >= centre("bc")));
    }
    let report = Report {
        seeds,
        rows,
        cells,
        training_wall_s,
        stage_wall_s,
        files: files.clone(),
        thesis: THESIS_FINDINGS.iter().map(|s| s.to_string()).collect(),
        findings,
    };
    let summary = o.out.join("summary.json");
    let mut report = report;
    report.files.push(summary.clone());
    uav_rl::policy::write_atomic(&summary, serde_json::to_vec_pretty(&report)?.as_slice())?;
    Ok(report)
}

/// The report as text: the counts, then the thesis's findings beside ours.
pub fn format_report(r: &Report) -> String {
    let mut s = String::new();
    let seeds: Vec<String> = r.seeds.iter().map(|x| x.to_string()).collect();
    writeln!(
        s,
        "Landing success (Figs. 4.28-4.29): centre / platform / failure, % of the trials, mean ± sd over seeds {}",
        seeds.join(", ")
    )
    .ok();
    writeln!(
        s,
        "{:<17} {:<5} {:<8} {:>13} {:>13} {:>13} {:>13}",
        "controller", "model", "platform", "centre", "platform", "failure", "landed"
    )
    .ok();
    let ms = |(m, sd): (f64, f64)| format!("{m:.1} ± {sd:.1}");
    for c in &r.cells {
        writeln!(
            s,
            "{:<17} {:<5} {:<8} {:>13} {:>13} {:>13} {:>13}",
            c.controller,
            c.model,
            c.platform,
            ms(c.centre),
            ms(c.platform_landings),
            ms(c.failure),
            ms(c.landed)
        )
        .ok();
    }
    if r.seeds.len() > 1 {
        writeln!(s, "\nPer seed (centre/platform/failure of the trials; touchdown sink rate, m/s):").ok();
        for e in &r.rows {
            writeln!(
                s,
                "  seed {:<4} {:<17} {:<5} {:<8} {:>4}/{:>3}/{:>3}  sink {:.2}",
                e.seed, e.controller, e.model, e.platform, e.centre, e.platform_landings, e.failure, e.mean_sink_m_s
            )
            .ok();
        }
    }
    for (name, w) in &r.training_wall_s {
        writeln!(s, "training {name}: {}", if *w == 0.0 { "reused".to_string() } else { format!("{w:.1} s") }).ok();
    }
    for (stage, (m, sd)) in &r.stage_wall_s {
        writeln!(s, "stage {stage}: {m:.1} ± {sd:.1} s of training per seed").ok();
    }
    writeln!(s, "\nThe thesis (its bar heights are not printed, only the text):").ok();
    for t in &r.thesis {
        writeln!(s, "  - {t}").ok();
    }
    writeln!(s, "Ours:").ok();
    for (f, holds) in &r.findings {
        writeln!(s, "  - {f}: {}", if *holds { "holds" } else { "does not hold" }).ok();
    }
    for f in &r.files {
        writeln!(s, "wrote {}", f.display()).ok();
    }
    s
}

/// Mean and sample standard deviation, the deviation 0 for a single value.
fn mean_spread(v: &[f64]) -> (f64, f64) {
    let (m, sd) = crate::stats::mean_sd(v);
    (m, if sd.is_finite() { sd } else { 0.0 })
}
