//! How a viewer should arrange what a task logs: which per-step scalars share a plot.
//!
//! A task declares its plots with [`crate::Env::layout`], next to the telemetry it fills
//! ([`crate::telemetry`]); the sinks turn the declaration into a Rerun blueprint and a
//! Foxglove layout without knowing the task. Each plot groups scalars of one meaning and one
//! unit (the cross-track error alone, heading beside its reference), so that no trace is
//! squashed by another a hundred times larger.
//!
//! A task that declares nothing gets [`automatic`] plots: its scalars grouped by the unit
//! their names end in ([`unit_of`]). The per-episode figures (return, success, losses,
//! task metrics) are grouped the same way by [`episode_plots`], for every task alike.

use crate::telemetry::Name;

/// One plot: scalars of one unit, drawn against time.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plot {
    /// Its title (`"heading"`, `"slot error"`); the viewers add the unit.
    pub title: Name,
    /// The unit every series shares (`"m"`, `"rad"`; empty for a pure number).
    pub unit: &'static str,
    /// The scalars' names, as the task's frames carry them.
    pub series: Vec<Name>,
}

impl Plot {
    /// A plot titled `title` of `series`, all in `unit`.
    pub fn new(title: impl Into<Name>, unit: &'static str, series: impl IntoIterator<Item = impl Into<Name>>) -> Self {
        Self { title: title.into(), unit, series: series.into_iter().map(Into::into).collect() }
    }

    /// The title with its unit, as a viewer shows it: `"slot error (m)"`.
    pub fn label(&self) -> String {
        if self.unit.is_empty() { self.title.to_string() } else { format!("{} ({})", self.title, self.unit) }
    }
}

/// A task's arrangement of its per-step scalars.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Layout {
    /// Its plots, in reading order. Empty: [`automatic`] plots of whatever it logs.
    pub plots: Vec<Plot>,
}

impl Layout {
    /// A layout of these plots.
    pub fn new(plots: impl IntoIterator<Item = Plot>) -> Self {
        Self { plots: plots.into_iter().collect() }
    }

    /// The plots to show when the frames carried `logged`: the declared ones with the
    /// series that were logged (a plot none of whose series was logged is left out), or
    /// [`automatic`] plots when the task declared none.
    pub fn resolve(&self, logged: &[&str]) -> Vec<Plot> {
        if self.plots.is_empty() {
            return automatic(logged);
        }
        self.plots
            .iter()
            .filter_map(|p| {
                let series: Vec<Name> = p.series.iter().filter(|s| logged.contains(&s.as_ref())).cloned().collect();
                (!series.is_empty()).then(|| Plot { title: p.title.clone(), unit: p.unit, series })
            })
            .collect()
    }
}

/// Name endings and the units they stand for, longest first so that `_rad_s` is not taken
/// for `_s`.
const SUFFIXES: [(&str, &str); 13] = [
    ("_m_s2", "m/s²"),
    ("_mps2", "m/s²"),
    ("_rad_s", "rad/s"),
    ("_deg_s", "deg/s"),
    ("_m_s", "m/s"),
    ("_mps", "m/s"),
    ("_m2", "m²"),
    ("_rad", "rad"),
    ("_deg", "deg"),
    ("_ms", "ms"),
    ("_us", "µs"),
    ("_m", "m"),
    ("_s", "s"),
];

/// The unit a scalar's name ends in (`cross_track_m` -> `m`, `theta_dot_rad_s` -> `rad/s`);
/// empty for a name without one (a reward term, a flag, an effectiveness).
pub fn unit_of(name: &str) -> &'static str {
    SUFFIXES.iter().find(|(s, _)| name.ends_with(s) && name.len() > s.len()).map(|&(_, u)| u).unwrap_or("")
}

/// One plot per unit, in the order the units first appear in `names`, each titled
/// `"values"` (a viewer adds the unit).
pub fn automatic(names: &[&str]) -> Vec<Plot> {
    let mut plots: Vec<Plot> = Vec::new();
    for &n in names {
        let unit = unit_of(n);
        match plots.iter_mut().find(|p| p.unit == unit) {
            Some(p) => p.series.push(n.to_string().into()),
            None => {
                plots.push(Plot::new("values", unit, [n.to_string()]));
            }
        }
    }
    plots
}

/// The learning-curve plots of the per-episode figures `names`: the return alone, the
/// success and other flags and rates in [0, 1], the episode length, the losses, and the
/// task's metrics by unit.
pub fn episode_plots(names: &[&str]) -> Vec<Plot> {
    let is_rate = |n: &str| n == "success" || n.ends_with("_rate") || n.ends_with("_fraction");
    let is_loss = |n: &str| n.ends_with("_loss");
    let pick = |f: &dyn Fn(&str) -> bool| names.iter().filter(|n| f(n)).map(|n| n.to_string()).collect::<Vec<_>>();
    let mut plots = Vec::new();
    for (title, unit, series) in [
        ("return", "", pick(&|n| n == "return")),
        ("success", "", pick(&is_rate)),
        ("episode length", "steps", pick(&|n| n == "length")),
        ("losses", "", pick(&is_loss)),
    ] {
        if !series.is_empty() {
            plots.push(Plot::new(title, unit, series));
        }
    }
    let rest: Vec<&str> =
        names.iter().copied().filter(|n| !matches!(*n, "return" | "length") && !is_rate(n) && !is_loss(n)).collect();
    plots.extend(automatic(&rest).into_iter().map(|mut p| {
        p.title = "task figures".into();
        p
    }));
    plots
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_come_from_the_longest_matching_ending() {
        assert_eq!(unit_of("cross_track_m"), "m");
        assert_eq!(unit_of("theta_dot_rad_s"), "rad/s");
        assert_eq!(unit_of("f1_ax_mps2"), "m/s²");
        assert_eq!(unit_of("climb_rate_m_s"), "m/s");
        assert_eq!(unit_of("episode_time_s"), "s");
        assert_eq!(unit_of("reward"), "");
        assert_eq!(unit_of("accel_cmd_x"), "");
        // A bare suffix is a name, not a unit.
        assert_eq!(unit_of("_m"), "");
    }

    #[test]
    fn automatic_plots_never_mix_units() {
        let names = ["cross_track_m", "reward", "course_error_rad", "to_next_m", "yaw_rate_rad_s"];
        let plots = automatic(&names);
        assert_eq!(plots.len(), 4);
        for p in &plots {
            assert!(p.series.iter().all(|s| unit_of(s) == p.unit), "{p:?}");
        }
        assert_eq!(plots[0].series, vec![Name::from("cross_track_m"), Name::from("to_next_m")]);
        assert_eq!(plots.iter().map(|p| p.series.len()).sum::<usize>(), names.len());
    }

    #[test]
    fn declared_plots_keep_only_what_was_logged() {
        let layout = Layout::new([
            Plot::new("heading", "rad", ["psi_rad", "psi_ref_rad"]),
            Plot::new("never logged", "m", ["nothing_m"]),
        ]);
        let plots = layout.resolve(&["psi_rad", "phi_rad"]);
        assert_eq!(plots, vec![Plot::new("heading", "rad", ["psi_rad"])]);
        assert_eq!(plots[0].label(), "heading (rad)");
        assert_eq!(Layout::default().resolve(&["a_m", "b_m"]), automatic(&["a_m", "b_m"]));
    }

    #[test]
    fn learning_curves_are_apart_from_the_task_figures() {
        let names = ["return", "length", "success", "critic_loss", "actor_loss", "f1_steady_error_m", "case"];
        let plots = episode_plots(&names);
        let titles: Vec<_> = plots.iter().map(|p| p.title.to_string()).collect();
        assert_eq!(titles, ["return", "success", "episode length", "losses", "task figures", "task figures"]);
        assert_eq!(plots[4].label(), "task figures (m)");
        assert_eq!(plots.iter().map(|p| p.series.len()).sum::<usize>(), names.len());
    }
}
