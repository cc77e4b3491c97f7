//! `uav reproduce fig-5.3`: chapter 5's fault-tolerant controllers. SAC in the tuned setting
//! with and without the robust terms (eqs. 5.19-5.23) and SAC in the thesis-literal setting,
//! trained over several seeds (each a `uav train ftc` group: `lon/` and `lat/`), then flown
//! with the tuned PID on the evaluation references under no fault, loss of effectiveness, a
//! stuck rudder at the thesis's 5° and at the largest angle the model can trim (Figs.
//! 5.3-5.6), the tracking figures of every channel beside each other; then, as the check on
//! references none of the settings was tuned on, every controller without a fault and under
//! loss of effectiveness over [`HELD_OUT_EPISODES`] episodes of drawn references
//! ([`HELD_OUT`]); with `--peer sb3`, Stable-Baselines3's SAC in the thesis-literal setting
//! beside them on the evaluation references ([`super::fig_5_3_peer`]).

use std::path::PathBuf;

use serde::Serialize;
use uav_dynamics::models::stuck_rudder_trim::max_stuck_rudder_deg;
use uav_rl::tasks::ftc::{ChannelFigures, FtcConfig};

use super::fig_5_3_peer::{self, PeerOutcome};
use super::{Figure, Options};
use crate::config::{self, Overrides};
use crate::error::{Result, RunError};
use crate::eval::{Baselines, EvalOptions, Flown};
use crate::grid::{self, Job};

/// `uav reproduce fig-5.3`.
pub const FIGURE: Figure = Figure {
    name: "fig-5.3",
    summary: "fault-tolerant control: SAC (tuned, without robust terms, thesis-literal), optionally SB3's SAC, and PID under no fault, LOE, rudder stuck (Figs. 5.3-5.6)",
    options: &["seeds", "episodes", "set", "peer"],
    run: |o| Ok(Box::new(reproduce(o)?)),
};

/// The compared SAC variants: name, whether the robust terms are on, preset.
pub const VARIANTS: [(&str, bool, &str); 3] =
    [("sac", true, "tuned"), ("sac-no-robust", false, "tuned"), ("sac-thesis", true, "thesis")];
/// Every controller of the report, in its order.
pub const CONTROLLERS: [&str; 5] = ["sac", "sac-no-robust", "sac-thesis", fig_5_3_peer::CONTROLLER, "pid"];

/// The fault scenarios: Figs. 5.3-5.5's, then the rudder stuck at the largest angle at
/// which the model has a trim within the aileron's limit (rounded down to 0.01°).
pub fn scenarios(config: &FtcConfig) -> Vec<String> {
    let max = (max_stuck_rudder_deg(config.lat.aileron_limit_deg) * 100.0).floor() / 100.0;
    vec!["none".into(), "loe".into(), "rudder-stuck".into(), format!("rudder:stuck={max:.2}")]
}

/// The held-out scenarios: references drawn per episode (as in training, from seeds no
/// training draws from), no fault and loss of effectiveness.
pub const HELD_OUT: [&str; 2] = ["none@random", "loe@random"];
/// Episodes per controller of each held-out scenario (`uav eval`'s default for them).
pub const HELD_OUT_EPISODES: u32 = crate::eval::DRAWN_EPISODES;
/// The seed of the first held-out episode (`uav eval`'s default for them): far from the
/// training seeds (0, 1, ...) and the trainer's evaluation seed (1e9).
pub const HELD_OUT_SEED: u64 = crate::eval::DRAWN_SEED;

/// One axis flown over an episode: time, references, measurements and applied surfaces per
/// step, and its figures.
#[derive(Debug, Clone, Default)]
pub struct AxisFlight {
    /// Time after each step (s).
    pub t: Vec<f64>,
    /// References: lon `[h^d, 0]` (m), lat `[ψ^d, φ^d]` (deg).
    pub refs: Vec<[f64; 2]>,
    /// Measurements in the same layout.
    pub meas: Vec<[f64; 2]>,
    /// Applied surfaces (deg): lon `[δe, throttle]`, lat `[δa, δr]`.
    pub surfaces: Vec<[f64; 2]>,
    /// The episode's figures per channel (lon `h`; lat `ψ`, `φ`), as the environment's
    /// episode metrics give them (six per channel).
    pub figures: Vec<ChannelFigures>,
}

impl AxisFlight {
    /// The flight of one axis from the steps an evaluation kept and its episode figures
    /// (six per channel, in the order of the task's metrics).
    fn of(lat: bool, flown: &Flown) -> Result<Self> {
        let steps = flown.steps.as_ref().ok_or_else(|| RunError::failed("internal: the flight kept no steps"))?;
        let c = |n: &str| steps.column(n);
        let d = |n: &str| c(n).into_iter().map(f64::to_degrees).collect::<Vec<_>>();
        let pairs = |a: Vec<f64>, b: Vec<f64>| a.into_iter().zip(b).map(|(x, y)| [x, y]).collect::<Vec<_>>();
        let zeros = |n: usize| vec![0.0; n];
        let t = c("time_s");
        let n = t.len();
        let (refs, meas, surfaces) = if lat {
            (
                pairs(d("psi_ref_rad"), d("phi_ref_rad")),
                pairs(d("psi_rad"), d("phi_rad")),
                pairs(d("aileron_rad"), d("rudder_rad")),
            )
        } else {
            (pairs(c("h_ref_m"), zeros(n)), pairs(c("h_m"), zeros(n)), pairs(d("elevator_rad"), c("throttle")))
        };
        let first = flown.episodes.first().ok_or_else(|| RunError::failed("internal: no episode"))?;
        let figures = figures(&first.info.metrics);
        Ok(AxisFlight { t, refs, meas, surfaces, figures })
    }
}

/// The figures per channel of an episode's metrics (six per channel, in the task's order).
fn figures(metrics: &[f64]) -> Vec<ChannelFigures> {
    metrics
        .chunks_exact(6)
        .map(|f| ChannelFigures {
            rmse: f[0],
            max_error: f[1],
            rmse_late: f[2],
            recovery_s: f[3],
            recovered: f[4] != 0.0,
            max_transient: f[5],
        })
        .collect()
}

/// One channel's figures for one controller.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelRow {
    /// `psi`, `phi` or `h`.
    pub channel: String,
    /// `deg` or `m`.
    pub unit: String,
    /// One of [`CONTROLLERS`].
    pub controller: String,
    /// Episodes the figures are the mean of (1 on the evaluation references).
    pub episodes: u32,
    /// RMSE over the episode.
    pub rmse: f64,
    /// Largest error over the episode.
    pub max_error: f64,
    /// Largest error from the fault time to 10 s after it (the transient).
    pub max_after_fault: f64,
    /// RMSE from `late_after_s` after the fault time on (after the transient).
    pub rmse_late: f64,
    /// Recovery time (s) after the fault time, back within the band for good.
    pub recovery_s: f64,
    /// Whether the channel ended within its band (in every episode).
    pub recovered: bool,
    /// The share of episodes in which it did.
    pub recovered_share: f64,
    /// The band (same unit).
    pub band: f64,
}

/// Both axes of one controller under one scenario.
#[derive(Debug, Clone)]
pub struct Flight {
    /// Who flew.
    pub controller: String,
    /// Longitudinal.
    pub lon: AxisFlight,
    /// Lateral.
    pub lat: AxisFlight,
}

impl Flight {
    /// The rows of `ψ`, `φ`, `h`.
    pub fn rows(&self, cfg: &FtcConfig) -> Vec<ChannelRow> {
        let figures = [self.lat.figures[0], self.lat.figures[1], self.lon.figures[0]];
        channels(cfg).iter().zip(figures).map(|(c, f)| ChannelRow::mean_of(&self.controller, c, &[f])).collect()
    }
}

/// The report's channels in their order, `ψ`, `φ`, `h` (the lateral agent's two, then the
/// longitudinal one's): name, unit, recovery band.
fn channels(cfg: &FtcConfig) -> [(&'static str, &'static str, f64); 3] {
    [
        ("psi", "deg", cfg.recovery_band_angle_deg),
        ("phi", "deg", cfg.recovery_band_bank_deg),
        ("h", "m", cfg.recovery_band_altitude_m),
    ]
}

impl ChannelRow {
    /// The row of `controller` on `channel` (name, unit, band) from the figures of one or
    /// more episodes, each figure their mean.
    fn mean_of(controller: &str, &(channel, unit, band): &(&str, &str, f64), episodes: &[ChannelFigures]) -> Self {
        let m = |f: &dyn Fn(&ChannelFigures) -> f64| crate::stats::mean(episodes.iter().map(f));
        ChannelRow {
            channel: channel.into(),
            unit: unit.into(),
            controller: controller.into(),
            episodes: episodes.len() as u32,
            rmse: m(&|f| f.rmse),
            max_error: m(&|f| f.max_error),
            max_after_fault: m(&|f| f.max_transient),
            rmse_late: m(&|f| f.rmse_late),
            recovery_s: m(&|f| f.recovery_s),
            recovered: episodes.iter().all(|f| f.recovered),
            recovered_share: m(&|f| f64::from(u8::from(f.recovered))),
            band,
        }
    }
}

/// One trained sub-run.
#[derive(Debug, Clone, Serialize)]
pub struct TrainedRun {
    /// Variant.
    pub variant: String,
    /// Seed.
    pub seed: u64,
    /// `lon` or `lat`.
    pub axis: String,
    /// Its directory.
    pub run_dir: PathBuf,
    /// Wall time of its training (s; 0 when a complete run was reused).
    pub wall_s: f64,
    /// Environment steps.
    pub steps: u64,
}

/// One evaluation row.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioRow {
    /// The fault scenario.
    pub scenario: String,
    /// The seed of the trained controller (none for the PID).
    pub seed: Option<u64>,
    /// The figures.
    #[serde(flatten)]
    pub row: ChannelRow,
}

/// The whole reproduction.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Every trained sub-run.
    pub runs: Vec<TrainedRun>,
    /// Every controller, scenario and channel.
    pub rows: Vec<ScenarioRow>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Why the peer has no rows, when it has none.
    pub peer_note: Option<String>,
    /// The peer's training wall time per seed and axis (s).
    pub peer_wall_s: Vec<(u64, String, f64)>,
}

impl super::Report for Report {
    fn text(&self) -> String {
        super::fig_5_3_plots::format_report(self)
    }

    fn json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or_default()
    }
}

/// Flies both agents of the ftc group `dir` on fault scenario `scenario` from `seed` on, and,
/// when `with_pid`, the PID on the same references; per controller (`label` for the
/// agents), its longitudinal and lateral flights.
fn fly_agents(
    dir: &std::path::Path,
    scenario: &str,
    label: &str,
    with_pid: bool,
    opts: EvalOptions,
) -> Result<Vec<(String, Flown, Flown)>> {
    let opts = EvalOptions {
        scenario: Some(scenario.into()),
        baselines: if with_pid { Baselines::Named(vec!["pid".into()]) } else { Baselines::None },
        no_log: true,
        ..opts
    };
    let lon = crate::eval::fly_run(&dir.join("lon"), &opts)?.controllers;
    let lat = crate::eval::fly_run(&dir.join("lat"), &opts)?.controllers;
    Ok(lon
        .into_iter()
        .zip(lat)
        .map(|(o, a)| {
            let controller = if o.controller == "policy" { label.to_string() } else { o.controller.clone() };
            (controller, o, a)
        })
        .collect())
}

/// One episode of the evaluation references under `fault`, every step kept (see
/// [`fly_agents`]).
fn fly(dir: &std::path::Path, fault: &str, label: &str, with_pid: bool) -> Result<Vec<Flight>> {
    let opts = EvalOptions { episodes: Some(1), seed: 0, keep_steps: true, ..EvalOptions::default() };
    fly_agents(dir, fault, label, with_pid, opts)?
        .into_iter()
        .map(|(controller, o, a)| {
            Ok(Flight { controller, lon: AxisFlight::of(false, &o)?, lat: AxisFlight::of(true, &a)? })
        })
        .collect()
}

/// The `[ftc]` settings of an ftc group's longitudinal run with fault scenario `fault`.
fn eval_config(dir: &std::path::Path, fault: &str) -> Result<FtcConfig> {
    let c = config::load_resolved(&dir.join("lon").join("config.toml"))?;
    let setup = c.setup::<uav_rl::tasks::FtcLonTask>()?;
    Ok(uav_rl::tasks::ftc::task::with_fault(&setup.task, fault)?)
}

/// Flies both agents of the ftc group `dir` (and, when `with_pid`, the PID) over
/// [`HELD_OUT_EPISODES`] episodes of the held-out scenario `scenario`; per controller, the
/// rows of `ψ`, `φ`, `h` with each figure the mean over the episodes.
fn fly_held_out(
    dir: &std::path::Path,
    scenario: &str,
    label: &str,
    with_pid: bool,
    cfg: &FtcConfig,
) -> Result<Vec<Vec<ChannelRow>>> {
    let opts = EvalOptions { episodes: Some(HELD_OUT_EPISODES), seed: HELD_OUT_SEED, ..EvalOptions::default() };
    let channels = channels(cfg);
    fly_agents(dir, scenario, label, with_pid, opts)?
        .into_iter()
        .map(|(controller, o, a)| {
            // Per episode: ψ, φ from the lateral flight, h from the longitudinal one.
            let per_episode: Vec<Vec<ChannelFigures>> = o
                .episodes
                .iter()
                .zip(&a.episodes)
                .map(|(lon, lat)| figures(&lat.info.metrics).into_iter().chain(figures(&lon.info.metrics)).collect())
                .collect();
            if per_episode.is_empty() || per_episode.iter().any(|f| f.len() != channels.len()) {
                return Err(RunError::failed("internal: a held-out flight without its figures"));
            }
            Ok(channels
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    let of_channel: Vec<ChannelFigures> = per_episode.iter().map(|e| e[i]).collect();
                    ChannelRow::mean_of(&controller, c, &of_channel)
                })
                .collect())
        })
        .collect()
}

/// Trains (or reuses) every run, flies every controller under every scenario and writes the
/// CSV, PNG and JSON files.
pub fn reproduce(o: &Options) -> Result<Report> {
    let seeds = super::seeds(o, 0..3)?;
    if o.episodes == Some(0) {
        return Err(RunError::usage("invalid value '0' for '--episodes' (accepted: an integer >= 1)"));
    }
    if let Some(p) = o.peer.as_deref().filter(|p| *p != "sb3") {
        return Err(RunError::usage(format!("invalid value '{p}' for '--peer' (accepted: sb3)")));
    }
    let mut jobs = Vec::new();
    for &(variant, robust, preset) in &VARIANTS {
        for &seed in &seeds {
            let mut sets = o.sets.clone();
            sets.push(format!("ftc.robust_terms={robust}"));
            if let Some(n) = o.episodes {
                sets.push(format!("ftc.faults.healthy_episodes={}", n / 2));
            }
            jobs.push(Job {
                label: format!("{variant} seed {seed}"),
                dir: o.out.join("runs").join(format!("{variant}__{seed}")),
                name: "ftc".into(),
                overrides: Overrides {
                    algo: Some("sac".into()),
                    preset: Some(preset.into()),
                    seed: Some(seed),
                    episodes: o.episodes,
                    sets,
                    ..Overrides::default()
                },
            });
        }
    }
    let done = grid::run_complete(&jobs, o.jobs, &o.control)?;
    let mut runs = Vec::new();
    for (j, d) in jobs.iter().zip(&done) {
        let (variant, seed) = (j.label.split(' ').next().unwrap_or_default(), j.overrides.seed.unwrap_or(0));
        for axis in ["lon", "lat"] {
            let part = d.summary.as_ref().and_then(|s| s.parts.iter().find(|(n, _)| n == axis)).map(|(_, s)| s);
            runs.push(TrainedRun {
                variant: variant.into(),
                seed,
                axis: axis.into(),
                run_dir: d.dir.join(axis),
                wall_s: part.map(|s| s.wall_s).unwrap_or(0.0),
                steps: part.map(|s| s.steps).unwrap_or(0),
            });
        }
    }
    let first = o.out.join("runs").join(format!("sac__{}", seeds[0]));
    let healthy = eval_config(&first, "none")?;
    let all_scenarios = scenarios(&healthy);
    let mut rows = Vec::new();
    let mut flights = Vec::new();
    for scenario in &all_scenarios {
        let cfg = eval_config(&first, scenario)?;
        let mut shown = Vec::new();
        let mut pid = None;
        for (variant, _, _) in VARIANTS {
            for (k, &seed) in seeds.iter().enumerate() {
                let dir = o.out.join("runs").join(format!("{variant}__{seed}"));
                let with_pid = pid.is_none();
                let mut f = fly(&dir, scenario, variant, with_pid)?;
                if with_pid {
                    pid = f.pop();
                }
                let f = f.remove(0);
                rows.extend(f.rows(&cfg).into_iter().map(|row| ScenarioRow {
                    scenario: scenario.clone(),
                    seed: Some(seed),
                    row,
                }));
                if k == 0 {
                    shown.push(f);
                }
            }
        }
        let pid = pid.ok_or_else(|| RunError::failed("internal: no PID flight"))?;
        rows.extend(pid.rows(&cfg).into_iter().map(|row| ScenarioRow { scenario: scenario.clone(), seed: None, row }));
        shown.push(pid);
        flights.push((scenario.clone(), shown));
    }
    for scenario in HELD_OUT {
        let cfg = eval_config(&first, scenario)?;
        let mut pid = None;
        for (variant, _, _) in VARIANTS {
            for &seed in &seeds {
                let dir = o.out.join("runs").join(format!("{variant}__{seed}"));
                let with_pid = pid.is_none();
                let mut f = fly_held_out(&dir, scenario, variant, with_pid, &cfg)?;
                if with_pid {
                    pid = f.pop();
                }
                rows.extend(f.remove(0).into_iter().map(|row| ScenarioRow {
                    scenario: scenario.to_string(),
                    seed: Some(seed),
                    row,
                }));
            }
        }
        let pid = pid.ok_or_else(|| RunError::failed("internal: no PID flight"))?;
        rows.extend(pid.into_iter().map(|row| ScenarioRow { scenario: scenario.to_string(), seed: None, row }));
    }
    let (peer_note, peer_wall_s) = match o.peer.as_deref() {
        None => (Some("not run (pass --peer sb3: about half an hour per agent on 2 cores)".to_string()), Vec::new()),
        Some(_) => {
            let thesis = o.out.join("runs").join(format!("sac-thesis__{}", seeds[0]));
            let c = config::load_resolved(&thesis.join("lon").join("config.toml"))?;
            let setup = c.setup::<uav_rl::tasks::FtcLonTask>()?;
            let episodes = setup.train.max_episodes;
            let cfg = serde_json::to_value(&setup.task)?;
            let bands = [
                ("psi", healthy.recovery_band_angle_deg),
                ("phi", healthy.recovery_band_bank_deg),
                ("h", healthy.recovery_band_altitude_m),
            ];
            let steps = u64::from(setup.task.episode_steps.div_ceil(setup.task.action_repeat));
            match fig_5_3_peer::sb3_rows(&o.out, &seeds, episodes, steps, &cfg, &all_scenarios, &bands)? {
                PeerOutcome::NotRun(why) => (Some(why), Vec::new()),
                PeerOutcome::Rows { rows: peer, wall_s } => {
                    rows.extend(peer.into_iter().map(|(scenario, seed, row)| ScenarioRow {
                        scenario,
                        seed: Some(seed),
                        row,
                    }));
                    (None, wall_s)
                }
            }
        }
    };
    let files = super::fig_5_3_plots::write_files(&o.out, &rows, &flights, &runs)?;
    Ok(Report { runs, rows, files, peer_note, peer_wall_s })
}
