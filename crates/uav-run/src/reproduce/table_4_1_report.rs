//! The text of `uav reproduce table-4.1`: Table 4.1 beside the thesis's, the buffer
//! ablation with each variant's 95 % intervals and Welch's intervals of the differences, and
//! the scenarios flown by every variant and by the PD law.

use std::fmt::Write as _;

use super::table_4_1::{BASELINE, Report, RunFigures, ScenarioFigures, THESIS_RECENT, THESIS_TOTAL};
use crate::stats;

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
        (!v.is_empty()).then(|| stats::mean(v.iter().copied()))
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

fn spread(v: &[f64]) -> String {
    if v.is_empty() {
        return "-".into();
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    format!("{:.1}% [{:.1}, {:.1}]", 100.0 * stats::mean(v.iter().copied()), 100.0 * lo, 100.0 * hi)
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
            let formed_mean = stats::mean(formed.iter().copied().filter(|t| !t.is_nan()));
            format!(
                "{:>6} / {:>5.2} / {:>4.2}",
                if never == formed.len() {
                    "never".to_string()
                } else if never > 0 {
                    format!("{formed_mean:.1}*")
                } else {
                    format!("{formed_mean:.1}")
                },
                stats::mean(mine.iter().map(|y| stats::mean(f(y).steady_error_m.iter().copied()))),
                stats::mean(mine.iter().map(|y| f(y).mean_accel_mps2)),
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
            format!("{formed:>6} / {:>5.2} / {:>4.2}", stats::mean(f.steady_error_m.iter().copied()), f.mean_accel_mps2)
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
        let wall = stats::mean(trained.iter().map(|x| x.wall_s));
        let rate = stats::mean(trained.iter().map(|x| x.steps as f64 / x.wall_s));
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
    use std::path::PathBuf;

    use super::*;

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
}
