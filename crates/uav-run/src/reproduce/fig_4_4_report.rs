//! The text of `uav reproduce fig-4.4`: the thesis's episode to 80 % beside ours, counted on
//! training episodes and on the deterministic evaluations, the success at the milestones
//! with 95 % intervals and Welch's intervals of the differences, and the evaluation paths
//! flown by every algorithm and by the guidance law.

use std::fmt::Write as _;

use super::fig_4_4::{
    ALGOS, EVAL_EVERY_EPISODES, EVAL_HOLD_EPISODES, EVAL_TARGET_EPISODE, HOLD_WINDOW, Report, RunFigures,
    THESIS_EPISODE_80,
};

/// The report as text: the thesis's figure beside ours for every algorithm.
pub fn format_report(r: &Report, episodes: u64) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Fig. 4.4: first episode holding >= 80 % success (trailing {HOLD_WINDOW} episodes), {} seeds x {episodes} episodes",
        r.runs.iter().filter(|x| x.algo == ALGOS[0]).count()
    );
    let _ = writeln!(
        s,
        "{:>10} {:>8} {:>22} {:>14} {:>12} {:>13} {:>16} {:>16}",
        "algo",
        "thesis",
        "ours (per seed)",
        "w10 >= 80 %",
        "last-200 ok",
        "last-200 ct",
        "curve ct mean/max",
        "fig-8 ct mean/max"
    );
    for (algo, thesis) in ALGOS.iter().zip(THESIS_EPISODE_80) {
        let mine: Vec<&RunFigures> = r.runs.iter().filter(|x| x.algo == *algo).collect();
        if mine.is_empty() {
            continue;
        }
        let show = |v: Option<u64>| v.map(|e| e.to_string()).unwrap_or_else(|| "never".into());
        let per_seed: Vec<String> = mine.iter().map(|x| show(x.episode_80)).collect();
        let w10: Vec<String> = mine.iter().map(|x| show(x.episode_80_w10)).collect();
        let mean = |f: &dyn Fn(&RunFigures) -> f64| mine.iter().map(|x| f(x)).sum::<f64>() / mine.len() as f64;
        let _ = writeln!(
            s,
            "{:>10} {:>8} {:>22} {:>14} {:>11.1}% {:>11.2} m {:>8.2}/{:<7.2} {:>8.2}/{:<7.2}",
            algo,
            show(thesis),
            per_seed.join(" "),
            w10.join(" "),
            100.0 * mean(&|x| x.recent_success),
            mean(&|x| x.recent_cross_track_m),
            mean(&|x| x.curve.0),
            mine.iter().map(|x| x.curve.1).fold(0.0, f64::max),
            mean(&|x| x.complex.0),
            mine.iter().map(|x| x.complex.1).fold(0.0, f64::max),
        );
    }
    let _ = writeln!(
        s,
        "deterministic evaluations (the same definition on fixed unseen episodes every {EVAL_EVERY_EPISODES}): first episode with >= 80 % success"
    );
    for (what, pick) in [
        ("one evaluation (10 episodes)", (|x: &RunFigures| x.eval_episode_80) as fn(&RunFigures) -> Option<u64>),
        ("holds: the evaluations of the trailing 250 episodes", |x: &RunFigures| x.eval_episode_80_hold),
    ] {
        let _ = writeln!(s, "  {what}:");
        for algo in ALGOS {
            let mine: Vec<&RunFigures> = r.runs.iter().filter(|x| x.algo == algo).collect();
            if mine.is_empty() {
                continue;
            }
            let per_seed: Vec<String> =
                mine.iter().map(|x| pick(x).map(|e| e.to_string()).unwrap_or_else(|| "never".into())).collect();
            let by = mine.iter().filter(|x| pick(x).is_some_and(|e| e <= EVAL_TARGET_EPISODE)).count();
            let median = median_episode(&mine.iter().map(|x| pick(x)).collect::<Vec<_>>());
            let _ = writeln!(
                s,
                "{:>10}  per seed {:<30} by episode {EVAL_TARGET_EPISODE}: {by}/{}  median {}",
                algo,
                per_seed.join(" "),
                mine.len(),
                median.map(|m| m.to_string()).unwrap_or_else(|| "never".into()),
            );
        }
    }
    let _ = writeln!(s, "  last evaluation per seed:");
    for algo in ALGOS {
        let mine: Vec<&RunFigures> = r.runs.iter().filter(|x| x.algo == algo).collect();
        let last: Vec<String> =
            mine.iter().map(|x| x.evals.last().map(|e| format!("{:.0}%", 100.0 * e.1)).unwrap_or_default()).collect();
        if !mine.is_empty() {
            let _ = writeln!(s, "{:>10}  {}", algo, last.join(" "));
        }
    }
    if let Some(b) = &r.baseline {
        let _ = writeln!(
            s,
            "guidance baseline {}: curve ct mean/max {:.2}/{:.2} m, fig-8 {:.2}/{:.2} m (success {:.0} %, {:.0} %)",
            b.name,
            b.curve.0,
            b.curve.1,
            b.complex.0,
            b.complex.1,
            100.0 * b.curve.2,
            100.0 * b.complex.2
        );
        for algo in ALGOS {
            let mine: Vec<&RunFigures> = r.runs.iter().filter(|x| x.algo == algo).collect();
            if mine.is_empty() {
                continue;
            }
            let mean = |f: &dyn Fn(&RunFigures) -> f64| mine.iter().map(|x| f(x)).sum::<f64>() / mine.len() as f64;
            let _ = writeln!(
                s,
                "{:>10}  mean |cross-track| / the guidance law's: curve {:.2}x, fig-8 {:.2}x",
                algo,
                mean(&|x| x.curve.0) / b.curve.0,
                mean(&|x| x.complex.0) / b.complex.0
            );
        }
    }
    s.push_str(&milestones(r, episodes));
    let trained: Vec<&RunFigures> = r.runs.iter().filter(|x| x.wall_s > 0.0).collect();
    if !trained.is_empty() {
        let wall: f64 = trained.iter().map(|x| x.wall_s).sum::<f64>() / trained.len() as f64;
        let rate: f64 = trained.iter().map(|x| x.steps as f64 / x.wall_s).sum::<f64>() / trained.len() as f64;
        let _ =
            writeln!(s, "mean training wall time {wall:.1} s per run, {rate:.0} env steps/s per run (with updates)");
    }
    for f in &r.files {
        let _ = writeln!(s, "wrote {}", f.display());
    }
    s
}

/// Episodes at which the algorithms are compared.
pub const MILESTONES: [u64; 4] = [500, 1_000, 1_500, 2_000];

/// Deterministic success at episode `m`: the mean of the evaluations in the 250 episodes
/// up to it (five evaluations, 50 episodes flown), steadier than one evaluation of ten.
fn eval_success_at(r: &RunFigures, m: u64) -> Option<f64> {
    let v: Vec<f64> = r
        .evals
        .iter()
        .filter(|(e, _)| *e <= m as f64 && *e > (m as f64 - EVAL_HOLD_EPISODES as f64))
        .map(|e| e.1)
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Training success at episode `m` (the thesis's count): the 100 episodes up to it.
fn train_success_at(r: &RunFigures, m: u64) -> Option<f64> {
    let m = m as usize;
    (r.episodes.len() >= m && m >= 100).then(|| r.episodes[m - 100..m].iter().map(|e| e.0).sum::<f64>() / 100.0)
}

/// Success at each milestone, mean ± 95 % CI over seeds, and the differences between
/// neighbouring algorithms with Welch's interval (significant when it excludes zero).
fn milestones(r: &Report, episodes: u64) -> String {
    use crate::stats::{diff_ci95, mean_ci95};
    let mut s = String::new();
    let at = |algo: &str, m: u64, f: fn(&RunFigures, u64) -> Option<f64>| -> Vec<f64> {
        r.runs.iter().filter(|x| x.algo == algo).filter_map(|x| f(x, m)).collect()
    };
    let marks: Vec<u64> = MILESTONES.iter().copied().filter(|&m| m <= episodes).collect();
    if marks.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "success at milestones, mean ± 95 % CI over seeds (det.: evaluations in the 250 episodes up to it; train: the 100 training episodes up to it)"
    );
    for (name, f) in [("det.", eval_success_at as fn(&RunFigures, u64) -> Option<f64>), ("train", train_success_at)] {
        for algo in ALGOS {
            let mut line = format!("{:>6} {:>10}", name, algo);
            for &m in &marks {
                let v = at(algo, m, f);
                if v.is_empty() {
                    continue;
                }
                let (mean, h) = mean_ci95(&v);
                let _ = write!(line, "  ep {m}: {:>5.1} ± {:<5.1}%", 100.0 * mean, 100.0 * h);
            }
            let _ = writeln!(s, "{line}");
        }
    }
    for (a, b) in [("derb-ddpg", "ddpg"), ("ddpg", "dqn")] {
        for (name, f) in [("det.", eval_success_at as fn(&RunFigures, u64) -> Option<f64>), ("train", train_success_at)]
        {
            let mut line = format!("{:>6} {a} - {b}:", name);
            for &m in &marks {
                let (va, vb) = (at(a, m, f), at(b, m, f));
                if va.len() < 2 || vb.len() < 2 {
                    continue;
                }
                let (d, h) = diff_ci95(&va, &vb);
                let sig = if (d - h) * (d + h) > 0.0 { "significant" } else { "not significant" };
                let _ = write!(line, "  ep {m}: {:+.1} ± {:.1} ({sig})", 100.0 * d, 100.0 * h);
            }
            let _ = writeln!(s, "{line}");
        }
    }
    s
}

/// The median of per-seed episodes, a seed that never reached counting as later than every
/// one that did; `None` when the median seed never reached.
fn median_episode(v: &[Option<u64>]) -> Option<u64> {
    let mut sorted: Vec<u64> = v.iter().map(|e| e.unwrap_or(u64::MAX)).collect();
    sorted.sort_unstable();
    let m = *sorted.get((sorted.len().max(1) - 1) / 2)?;
    (m != u64::MAX).then_some(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_count_never_as_latest() {
        assert_eq!(median_episode(&[Some(300), None, Some(100)]), Some(300));
        assert_eq!(median_episode(&[None, None, Some(100)]), None);
        assert_eq!(median_episode(&[Some(50), Some(100), Some(150), None]), Some(100));
        assert_eq!(median_episode(&[]), None);
    }
}
