//! Fault-tolerant control (chapter 5) on the command line: `uav train ftc`, `uav eval RUN_DIR
//! --fault ...` and `uav reproduce fig-5.3`.
//!
//! A controller is two agents, so `uav train ftc` writes one directory holding two ordinary
//! runs:
//!
//! ```text
//! runs/ftc__sac__<seed>__<UTC time>/
//!   ftc.json     what the directory is: {"kind": "ftc", "robust_terms": ..., "seed": ...}
//!   lon/         a complete `uav train ftc-lon` run (config.toml, metrics.csv, checkpoints, policy)
//!   lat/         a complete `uav train ftc-lat` run
//! ```
//!
//! Each sub-run can be resumed, evaluated (`uav eval DIR/lon --scenario loe`) and reused on
//! its own. Both train "twice" as section 5.3.1 says, inside one run: healthy for the first
//! `ftc.faults.healthy_episodes` episodes, under drawn faults afterwards.
//!
//! `uav eval DIR --fault F` flies both agents on the fixed evaluation references (steps at
//! 1 s, smooth changes later, 50 s) with fault `F` from 10 s, and beside them the tuned PID
//! baseline on the same references and fault, and prints RMSE, largest error, the largest
//! error in the 10 s after the fault time, the RMSE from 30 s on and the recovery time of
//! `ψ`, `φ` and `h`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Context, Result};
use serde::Serialize;
use uav_dynamics::control::ftc_pid::{FtcPid, FtcPidConfig};
use uav_rl::policy::Policy;
use uav_rl::tasks::ftc::faults::parse_scenario;
use uav_rl::tasks::ftc::{Axis, ChannelFigures, FtcConfig, FtcEnv, ProfileKind};
use uav_rl::{Env, ResetOptions};

use crate::config::{self, Overrides, RunConfig};
use crate::error::RunError;
use crate::plot::{self, Panel, Series};
use crate::run::{self, TrainOptions, TrainSummary};
use crate::sinks::Recorder;

/// The compared SAC variants: name and whether the robust terms are on.
pub const VARIANTS: [(&str, bool); 2] = [("sac", true), ("sac-no-robust", false)];
/// The fault scenarios of Figs. 5.3–5.5.
pub const SCENARIOS: [&str; 3] = ["none", "loe", "rudder-stuck"];

/// Section 5.3.1's settings: SAC (Algorithm 6) with lr 1e-3, gamma 0.98, tau 3e-3 (the
/// printed eq. 5.13 keeps `ρ` of the old target, which with `ρ ≪ 1` would copy the critic
/// every step; the text's "smooth parameter ρ = 3e-3" is the usual Polyak rate), three hidden
/// layers of 32, 1,000-step episodes. Not given by the thesis: 200 episodes per agent, the
/// first 100 healthy (the two trainings of 5.3.1); batch 64, 1,000 random steps, a buffer of
/// 200,000 transitions (every step of the run), an evaluation of 2 episodes every 50,000 steps.
pub fn preset(c: &mut RunConfig) {
    c.train = uav_rl::trainer::TrainConfig {
        total_steps: 100_000_000,
        max_episodes: 200,
        learning_starts: 1_000,
        batch_size: 64,
        buffer_size: 200_000,
        eval_every: 50_000,
        eval_episodes: 2,
        checkpoint_every: 50_000,
        ..uav_rl::trainer::TrainConfig::default()
    };
    c.sac = Some(uav_rl::algo::SacConfig::default());
    c.ftc = Some(FtcConfig::default());
}

/// Checks the `[ftc]` section: present and valid for the ftc tasks, absent otherwise.
pub fn check_config(c: &RunConfig, source: &dyn Fn(&str) -> String) -> Result<(), RunError> {
    let is_ftc = c.task.starts_with("ftc-");
    match (&c.ftc, is_ftc) {
        (Some(_), false) => {
            Err(RunError::usage(format!("{}: section [ftc] does not apply to task '{}'", source("ftc"), c.task)))
        }
        (None, true) => Err(RunError::usage("missing section [ftc]")),
        (Some(f), true) => f.validate().map_err(|e| RunError::usage(format!("{}: [ftc] {e}", source("ftc")))),
        (None, false) => Ok(()),
    }
}

fn axis_of(task: &str) -> Axis {
    if task == "ftc-lat" { Axis::Lat } else { Axis::Lon }
}

/// `cfg` set to fly the evaluation references under the fault scenario `spec`.
pub fn with_scenario(mut cfg: FtcConfig, spec: &str, flag: &str) -> Result<FtcConfig, RunError> {
    let (mode, custom) = parse_scenario(spec).map_err(|e| RunError::usage(format!("{flag}: {e}")))?;
    cfg.faults.mode = mode;
    cfg.faults.custom = custom;
    cfg.reference.profile = ProfileKind::Evaluation;
    cfg.validate().map_err(|e| RunError::usage(format!("{flag}: {e}")))?;
    Ok(cfg)
}

/// The environment of an ftc run; `scenario` (a fault scenario, see [`with_scenario`]) switches
/// to the evaluation references with that fault.
pub fn env_for_run(c: &RunConfig, seed: u64, scenario: Option<&str>) -> Result<FtcEnv> {
    let mut cfg = c.ftc.clone().unwrap_or_default();
    if let Some(s) = scenario {
        cfg = with_scenario(cfg, s, "--scenario")?;
    }
    FtcEnv::new(axis_of(&c.task), cfg, seed).map_err(|e| RunError::usage(format!("[ftc] {e}")))
}

/// The `--set` entry `--robust-terms` stands for; an error for tasks without robust terms.
pub fn robust_terms_set(task: Option<&str>, robust: Option<bool>) -> Result<Option<String>, RunError> {
    match (robust, task) {
        (None, _) => Ok(None),
        (Some(r), Some("ftc" | "ftc-lon" | "ftc-lat")) => Ok(Some(format!("ftc.robust_terms={r}"))),
        (Some(_), t) => Err(RunError::usage(format!(
            "--robust-terms applies only to the fault-tolerant control tasks (ftc, ftc-lon, ftc-lat), not to '{}'",
            t.unwrap_or("--resume")
        ))),
    }
}

/// What `uav train ftc` did.
#[derive(Debug, Clone, Serialize)]
pub struct TrainReport {
    /// The parent directory.
    pub run_dir: PathBuf,
    /// The longitudinal agent's run.
    pub lon: TrainSummary,
    /// The lateral agent's run.
    pub lat: TrainSummary,
}

fn write_marker(dir: &Path, robust: bool, seed: u64) -> Result<()> {
    let json = serde_json::json!({ "kind": "ftc", "robust_terms": robust, "seed": seed, "lon": "lon", "lat": "lat" });
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    uav_rl::policy::write_atomic(&dir.join("ftc.json"), json.to_string().as_bytes())?;
    Ok(())
}

/// Trains both agents into one directory (see the module notes).
pub fn train(overrides: &Overrides, opts: &TrainOptions) -> Result<TrainReport> {
    let lon_cfg = config::resolve("ftc-lon", overrides)?;
    config::resolve("ftc-lat", overrides)?;
    let robust = lon_cfg.ftc.as_ref().map(|f| f.robust_terms).unwrap_or(true);
    let dir = opts.out.clone().unwrap_or_else(|| {
        let d = run::default_run_dir(&lon_cfg);
        let name = d.file_name().map(|n| n.to_string_lossy().replacen("ftc-lon", "ftc", 1)).unwrap_or_default();
        d.with_file_name(name)
    });
    if dir.exists() && std::fs::read_dir(&dir).map(|mut d| d.next().is_some()).unwrap_or(true) {
        if !opts.force {
            return Err(RunError::usage(format!(
                "run directory '{}' already exists and is not empty (use --force to overwrite it)",
                dir.display()
            )));
        }
        std::fs::remove_dir_all(&dir).with_context(|| format!("cannot clear {}", dir.display()))?;
    }
    write_marker(&dir, robust, lon_cfg.seed)?;
    let sub = |name: &str| TrainOptions { out: Some(dir.join(name)), force: true, control: opts.control.clone() };
    let lon = run::train_new("ftc-lon", overrides, &sub("lon"))?;
    let lat = run::train_new("ftc-lat", overrides, &sub("lat"))?;
    Ok(TrainReport { run_dir: dir, lon, lat })
}

/// Whether `dir` is a directory `uav train ftc` wrote.
pub fn is_ftc_run(dir: &Path) -> bool {
    dir.join("ftc.json").is_file()
}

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
    /// Tracking errors as the environment computes them: lon `[E_h, 0]` (m), lat
    /// `[E_ψ, E_φ]` (deg, `E_ψ` wrapped).
    pub errors: Vec<[f64; 2]>,
    /// The episode's figures per channel (lon `h`; lat `ψ`, `φ`).
    pub figures: Vec<ChannelFigures>,
}

/// Who flies.
pub(crate) enum Controller<'a> {
    /// A trained policy.
    Policy(&'a mut Policy),
    /// The tuned PID baseline.
    Pid,
}

/// Flies one episode of `axis` with `cfg` (which holds the references and the fault).
pub(crate) fn fly(axis: Axis, cfg: &FtcConfig, controller: Controller<'_>) -> Result<AxisFlight> {
    fly_logged(axis, cfg, controller, &mut Recorder::none(), 0)
}

/// [`fly`], every step going to `rec`'s sinks as episode `episode`.
fn fly_logged(
    axis: Axis,
    cfg: &FtcConfig,
    controller: Controller<'_>,
    rec: &mut Recorder,
    episode: u64,
) -> Result<AxisFlight> {
    let mut env = FtcEnv::new(axis, cfg.clone(), 0).map_err(|e| RunError::usage(format!("[ftc] {e}")))?;
    let mut obs = vec![0.0f32; env.observation_space().dim()];
    let mut action = vec![0.0f32; env.action_space().dim()];
    env.reset(Some(0), &ResetOptions::default(), &mut obs)?;
    let first_step = episode * 100_000;
    let mut step = first_step;
    let mut ret = 0.0;
    rec.begin(&env, episode, step)?;
    let mut pid = FtcPid::new(FtcPidConfig::default())?;
    let mut policy = match controller {
        Controller::Policy(p) => {
            if p.meta.obs_dim != obs.len() || p.meta.action_dim != action.len() {
                return Err(RunError::usage(format!(
                    "the {} policy takes {} observations and {} actions, the task has {} and {} (trained with other robust-term settings?)",
                    axis.task(),
                    p.meta.obs_dim,
                    p.meta.action_dim,
                    obs.len(),
                    action.len()
                )));
            }
            Some(p)
        }
        Controller::Pid => None,
    };
    let mut f = AxisFlight::default();
    let get = |env: &FtcEnv, n: &str| env.info().iter().find(|(k, _)| *k == n).map(|v| v.1).unwrap_or(f64::NAN);
    let d = f64::to_degrees;
    loop {
        let out = match policy.as_mut() {
            Some(p) => {
                p.act(&obs, &mut action);
                env.step(&action, &mut obs)
            }
            None => {
                let cmd = env.pid_command(&mut pid);
                env.step_command(cmd, &mut obs)
            }
        };
        f.t.push(env.time_s());
        match axis {
            Axis::Lon => {
                f.refs.push([get(&env, "h_ref_m"), 0.0]);
                f.meas.push([get(&env, "h_m"), 0.0]);
                f.surfaces.push([d(get(&env, "elevator_rad")), get(&env, "throttle")]);
                f.errors.push([get(&env, "error_h_m"), 0.0]);
            }
            Axis::Lat => {
                f.refs.push([d(get(&env, "psi_ref_rad")), d(get(&env, "phi_ref_rad"))]);
                f.meas.push([d(get(&env, "psi_rad")), d(get(&env, "phi_rad"))]);
                f.surfaces.push([d(get(&env, "aileron_rad")), d(get(&env, "rudder_rad"))]);
                f.errors.push([d(get(&env, "error_psi_rad")), d(get(&env, "error_phi_rad"))]);
            }
        }
        step += 1;
        ret += out.reward;
        rec.step(&env, step)?;
        if out.done() {
            break;
        }
    }
    rec.end(episode, step, &[("return".into(), ret), ("length".into(), (step - first_step) as f64)])?;
    f.figures = env.figures();
    Ok(f)
}

/// One channel's figures for one controller.
#[derive(Debug, Clone, Serialize)]
pub struct ChannelRow {
    /// `psi`, `phi` or `h`.
    pub channel: String,
    /// `deg` or `m`.
    pub unit: String,
    /// `sac`, `sac-no-robust` or `pid`.
    pub controller: String,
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
    /// Whether the channel ended within its band.
    pub recovered: bool,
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
        let fault = cfg.faults.time_s;
        let transient = |a: &AxisFlight, i: usize| {
            a.t.iter()
                .zip(&a.errors)
                .filter(|(t, _)| **t >= fault - 1e-9 && **t <= fault + 10.0 + 1e-9)
                .map(|(_, e)| e[i].abs())
                .fold(0.0, f64::max)
        };
        let row = |name: &str, unit: &str, a: &AxisFlight, i: usize, band: f64| {
            let f = a.figures[i];
            ChannelRow {
                channel: name.into(),
                unit: unit.into(),
                controller: self.controller.clone(),
                rmse: f.rmse,
                max_error: f.max_error,
                max_after_fault: transient(a, i),
                rmse_late: f.rmse_late,
                recovery_s: f.recovery_s,
                recovered: f.recovered,
                band,
            }
        };
        vec![
            row("psi", "deg", &self.lat, 0, cfg.recovery_band_angle_deg),
            row("phi", "deg", &self.lat, 1, cfg.recovery_band_bank_deg),
            row("h", "m", &self.lon, 0, cfg.recovery_band_altitude_m),
        ]
    }
}

/// Flies the PID baseline on both axes.
pub fn fly_pid(cfg: &FtcConfig) -> Result<Flight> {
    Ok(Flight {
        controller: "pid".into(),
        lon: fly(Axis::Lon, cfg, Controller::Pid)?,
        lat: fly(Axis::Lat, cfg, Controller::Pid)?,
    })
}

/// The evaluation config of an ftc directory: its lon run's `[ftc]` with the scenario.
pub fn eval_config(dir: &Path, fault: &str) -> Result<FtcConfig> {
    let c = config::load_resolved(&dir.join("lon").join("config.toml"))?;
    let base = c.ftc.ok_or_else(|| RunError::usage(format!("{}: no [ftc] section", dir.join("lon").display())))?;
    with_scenario(base, fault, "--fault")
}

/// The two trained agents of the ftc directory `dir`, each with `cfg` as it flies it (its
/// own run's robust-term setting): `[(lon policy, config), (lat policy, config)]`.
fn trained_agents(dir: &Path, cfg: &FtcConfig) -> Result<[(Policy, FtcConfig); 2]> {
    let agent = |sub: &str| -> Result<(Policy, FtcConfig)> {
        let policy = Policy::load(&dir.join(sub)).map_err(|e| RunError::usage(e.to_string()))?;
        let rc = config::load_resolved(&dir.join(sub).join("config.toml"))?;
        let robust_terms = rc.ftc.map(|f| f.robust_terms).unwrap_or(true);
        Ok((policy, FtcConfig { robust_terms, ..cfg.clone() }))
    };
    Ok([agent("lon")?, agent("lat")?])
}

/// Flies both trained agents of the ftc directory `dir`, labelled `label`.
pub fn fly_run(dir: &Path, cfg: &FtcConfig, label: &str) -> Result<Flight> {
    let [(mut lon_p, lon_cfg), (mut lat_p, lat_cfg)] = trained_agents(dir, cfg)?;
    Ok(Flight {
        controller: label.into(),
        lon: fly(Axis::Lon, &lon_cfg, Controller::Policy(&mut lon_p))?,
        lat: fly(Axis::Lat, &lat_cfg, Controller::Policy(&mut lat_p))?,
    })
}

/// What `uav eval DIR --fault F` reports.
#[derive(Debug, Clone, Serialize)]
pub struct Evaluation {
    /// The fault scenario.
    pub fault: String,
    /// When the fault starts (s).
    pub fault_time_s: f64,
    /// One row per channel and controller (the run's SAC, then the PID baseline).
    pub rows: Vec<ChannelRow>,
}

/// [`evaluate`], with every step of the four flights (SAC lon and lat, PID lon and lat,
/// episodes 0 to 3 of the recording) logged (MCAP, Rerun) into `out`.
pub fn evaluate_logged(dir: &Path, fault: Option<&str>, out: &Path) -> Result<Evaluation> {
    let e = evaluate(dir, fault)?;
    std::fs::create_dir_all(out)
        .map_err(|e| RunError::usage(format!("cannot create the evaluation directory '{}': {e}", out.display())))?;
    let c = config::load_resolved(&dir.join("lon").join("config.toml"))?;
    let meta = crate::sinks::RunMeta {
        task: "ftc".into(),
        algo: c.algo.clone(),
        seed: c.seed,
        config_toml: config::to_toml(&c),
        kind: format!("eval, fault {}", e.fault),
    };
    let mut rec = Recorder::open(out, "log", &c.log, &meta, 1, false)?;
    let cfg = eval_config(dir, fault.unwrap_or("none"))?;
    let [(mut lon_p, lon_cfg), (mut lat_p, lat_cfg)] = trained_agents(dir, &cfg)?;
    fly_logged(Axis::Lon, &lon_cfg, Controller::Policy(&mut lon_p), &mut rec, 0)?;
    fly_logged(Axis::Lat, &lat_cfg, Controller::Policy(&mut lat_p), &mut rec, 1)?;
    fly_logged(Axis::Lon, &cfg, Controller::Pid, &mut rec, 2)?;
    fly_logged(Axis::Lat, &cfg, Controller::Pid, &mut rec, 3)?;
    rec.finish()?;
    uav_rl::policy::write_atomic(&out.join("summary.json"), serde_json::to_string_pretty(&e)?.as_bytes())?;
    Ok(e)
}

/// Evaluates the ftc directory `dir` (or one of its sub-runs' parents) under `fault`.
pub fn evaluate(dir: &Path, fault: Option<&str>) -> Result<Evaluation> {
    if !is_ftc_run(dir) {
        return Err(RunError::usage(format!(
            "'{}' is not a directory of `uav train ftc` (no ftc.json); --fault applies to those (a single ftc-lon or ftc-lat run takes --scenario)",
            dir.display()
        )));
    }
    let fault = fault.unwrap_or("none");
    let cfg = eval_config(dir, fault)?;
    let label = if cfg_robust(dir)? { "sac" } else { "sac-no-robust" };
    let mut rows = fly_run(dir, &cfg, label)?.rows(&cfg);
    rows.extend(fly_pid(&cfg)?.rows(&cfg));
    Ok(Evaluation { fault: fault.into(), fault_time_s: cfg.faults.time_s, rows })
}

fn cfg_robust(dir: &Path) -> Result<bool> {
    let c = config::load_resolved(&dir.join("lon").join("config.toml"))?;
    Ok(c.ftc.map(|f| f.robust_terms).unwrap_or(true))
}

/// The rows as a table.
pub fn format_rows(rows: &[ChannelRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:>7} {:>14} {:>9} {:>10} {:>14} {:>10} {:>18}",
        "channel", "controller", "RMSE", "max error", "max 10 s after", "RMSE late", "recovery (band)"
    );
    for r in rows {
        let rec = if r.recovered {
            format!("{:.2} s ({} {})", r.recovery_s, r.band, r.unit)
        } else {
            format!("not recovered ({} {})", r.band, r.unit)
        };
        let _ = writeln!(
            s,
            "{:>7} {:>14} {:>5.2} {:<3} {:>6.2} {:<3} {:>10.2} {:<3} {:>6.2} {:<3} {:>18}",
            r.channel,
            r.controller,
            r.rmse,
            r.unit,
            r.max_error,
            r.unit,
            r.max_after_fault,
            r.unit,
            r.rmse_late,
            r.unit,
            rec
        );
    }
    s
}

/// `uav eval` of an ftc directory, as text.
pub fn format_evaluation(e: &Evaluation) -> String {
    let mut s = format!(
        "fault {} from {} s, evaluation references (50 s); errors of psi and phi in deg, h in m; RMSE late: from {} s\n",
        e.fault,
        e.fault_time_s,
        e.fault_time_s + FtcConfig::default().late_after_s
    );
    s.push_str(&format_rows(&e.rows));
    s
}

/// What `uav reproduce fig-5.3` runs.
#[derive(Debug, Clone)]
pub struct ReproduceOptions {
    /// Seeds per variant.
    pub seeds: Vec<u64>,
    /// Episodes per agent (`None`: the preset's 200, half healthy).
    pub episodes: Option<u64>,
    /// Where the runs, CSVs and PNGs go.
    pub out: PathBuf,
    /// Runs trained at once.
    pub jobs: usize,
    /// Progress and stopping.
    pub control: run::Control,
    /// `--set` entries for every run.
    pub sets: Vec<String>,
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
}

fn overrides_for(seed: u64, robust: bool, opts: &ReproduceOptions) -> Overrides {
    let mut sets = opts.sets.clone();
    sets.push(format!("ftc.robust_terms={robust}"));
    if let Some(n) = opts.episodes {
        sets.push(format!("ftc.faults.healthy_episodes={}", n / 2));
    }
    Overrides { algo: Some("sac".into()), seed: Some(seed), episodes: opts.episodes, sets, ..Overrides::default() }
}

/// Trains (or reuses) every run, flies every controller under every scenario and writes the
/// CSV, PNG and JSON files.
pub fn reproduce(opts: &ReproduceOptions) -> Result<Report> {
    if opts.seeds.is_empty() {
        return Err(RunError::usage("--seeds: give at least one seed, e.g. --seeds 0..3"));
    }
    if opts.episodes == Some(0) {
        return Err(RunError::usage("invalid value '0' for '--episodes' (accepted: an integer >= 1)"));
    }
    let jobs: Vec<(&str, bool, u64, &str)> = VARIANTS
        .iter()
        .flat_map(|&(v, r)| opts.seeds.iter().flat_map(move |&s| ["lon", "lat"].map(move |a| (v, r, s, a))))
        .collect();
    for &(v, r, s, _) in &jobs {
        write_marker(&opts.out.join("runs").join(format!("{v}__{s}")), r, s)?;
    }
    let t0 = Instant::now();
    let results = crate::parallel::run(
        &jobs,
        opts.jobs,
        |_, &(variant, robust, seed, axis)| -> Result<TrainedRun> {
            let o = overrides_for(seed, robust, opts);
            let task = format!("ftc-{axis}");
            let dir = opts.out.join("runs").join(format!("{variant}__{seed}")).join(axis);
            let text = config::to_toml(&config::resolve(&task, &o)?);
            let (wall_s, steps) = if run::is_complete_with(&dir, &text) {
                (0.0, 0)
            } else {
                let s = run::train_new(
                    &task,
                    &o,
                    &TrainOptions { out: Some(dir.clone()), force: true, control: opts.control.quiet() },
                )?;
                (s.wall_s, s.steps)
            };
            Ok(TrainedRun { variant: variant.into(), seed, axis: axis.into(), run_dir: dir, wall_s, steps })
        },
        |i, r| {
            let (v, _, s, a) = jobs[i];
            let line = match r {
                Ok(t) if t.wall_s > 0.0 => format!(
                    "[{:>5.0} s] {v} seed {s} {a}: {} steps in {:.1} s",
                    t0.elapsed().as_secs_f64(),
                    t.steps,
                    t.wall_s
                ),
                Ok(_) => format!("{v} seed {s} {a}: complete run reused"),
                Err(e) => format!("{v} seed {s} {a}: failed: {e}"),
            };
            opts.control.progress.note(&line);
        },
    );
    let runs = results.into_iter().collect::<Result<Vec<_>>>()?;
    let mut rows = Vec::new();
    let mut flights = Vec::new();
    for scenario in SCENARIOS {
        let first = opts.out.join("runs").join(format!("sac__{}", opts.seeds[0]));
        let cfg = eval_config(&first, scenario)?;
        let mut shown = Vec::new();
        for (variant, _) in VARIANTS {
            for (k, &seed) in opts.seeds.iter().enumerate() {
                let dir = opts.out.join("runs").join(format!("{variant}__{seed}"));
                let f = fly_run(&dir, &cfg, variant)?;
                rows.extend(f.rows(&cfg).into_iter().map(|row| ScenarioRow {
                    scenario: scenario.into(),
                    seed: Some(seed),
                    row,
                }));
                if k == 0 {
                    shown.push(f);
                }
            }
        }
        let pid = fly_pid(&cfg)?;
        rows.extend(pid.rows(&cfg).into_iter().map(|row| ScenarioRow { scenario: scenario.into(), seed: None, row }));
        shown.push(pid);
        flights.push((scenario, shown));
    }
    let files = write_files(&opts.out, &rows, &flights, &runs)?;
    Ok(Report { runs, rows, files })
}

const FIGS: [(&str, &str); 3] =
    [("fig-5.3", "Fig. 5.3 no fault"), ("fig-5.4", "Fig. 5.4 LOE at 10 s"), ("fig-5.5", "Fig. 5.5 rudder stuck 5 deg")];

fn series(label: &str, t: &[f64], v: impl Iterator<Item = f64>) -> Series {
    Series { label: label.into(), points: t.iter().copied().zip(v).collect(), band: None }
}

fn tracking_panels(flights: &[Flight], with: &[&str], actuators: bool) -> Vec<Panel> {
    let chan = [("psi (deg)", true, 0), ("phi (deg)", true, 1), ("h (m)", false, 0)];
    let mut panels = Vec::new();
    // The reference comes last so that each controller has the same colour in every panel.
    for (name, lat, i) in chan {
        let mut p = Panel { title: name.into(), x_label: "t (s)".into(), y_label: name.into(), ..Default::default() };
        for f in flights.iter().filter(|f| with.contains(&f.controller.as_str())) {
            let a = if lat { &f.lat } else { &f.lon };
            p.series.push(series(&f.controller, &a.t, a.meas.iter().map(|m| m[i])));
        }
        if let Some(f) = flights.first() {
            let a = if lat { &f.lat } else { &f.lon };
            p.series.push(series("reference", &a.t, a.refs.iter().map(|r| r[i])));
        }
        panels.push(p);
    }
    if actuators {
        for (name, lat, i) in [("elevator (deg)", false, 0), ("aileron (deg)", true, 0), ("rudder (deg)", true, 1)] {
            let mut p = Panel {
                title: format!("{name} applied"),
                x_label: "t (s)".into(),
                y_label: name.into(),
                ..Default::default()
            };
            for f in flights.iter().filter(|f| with.contains(&f.controller.as_str())) {
                let a = if lat { &f.lat } else { &f.lon };
                p.series.push(series(&f.controller, &a.t, a.surfaces.iter().map(|s| s[i])));
            }
            panels.push(p);
        }
    }
    panels
}

fn write_files(
    out: &Path,
    rows: &[ScenarioRow],
    flights: &[(&str, Vec<Flight>)],
    runs: &[TrainedRun],
) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    let mut csv = String::from(
        "scenario,controller,seed,channel,unit,rmse,max_error,max_after_fault,rmse_late,recovery_s,recovered,band\n",
    );
    for r in rows {
        let x = &r.row;
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            r.scenario,
            x.controller,
            r.seed.map(|s| s.to_string()).unwrap_or_default(),
            x.channel,
            x.unit,
            x.rmse,
            x.max_error,
            x.max_after_fault,
            x.rmse_late,
            x.recovery_s,
            u8::from(x.recovered),
            x.band
        );
    }
    let path = out.join("fig-5.3-summary.csv");
    uav_rl::policy::write_atomic(&path, csv.as_bytes())?;
    files.push(path);
    for ((scenario, shown), (stem, title)) in flights.iter().zip(FIGS) {
        // The trace of every shown controller, one row per step.
        let mut t = String::from("t_s,psi_ref_deg,phi_ref_deg,h_ref_m");
        for f in shown {
            for c in ["psi_deg", "phi_deg", "h_m", "elevator_deg", "aileron_deg", "rudder_deg"] {
                let _ = write!(t, ",{}_{c}", f.controller);
            }
        }
        t.push('\n');
        let n = shown.iter().map(|f| f.lon.t.len().min(f.lat.t.len())).min().unwrap_or(0);
        for k in 0..n {
            let f0 = &shown[0];
            let _ = write!(t, "{},{},{},{}", f0.lat.t[k], f0.lat.refs[k][0], f0.lat.refs[k][1], f0.lon.refs[k][0]);
            for f in shown {
                let _ = write!(
                    t,
                    ",{},{},{},{},{},{}",
                    f.lat.meas[k][0],
                    f.lat.meas[k][1],
                    f.lon.meas[k][0],
                    f.lon.surfaces[k][0],
                    f.lat.surfaces[k][0],
                    f.lat.surfaces[k][1]
                );
            }
            t.push('\n');
        }
        let path = out.join(format!("trace-{scenario}.csv"));
        uav_rl::policy::write_atomic(&path, t.as_bytes())?;
        files.push(path);
        let mut panels = tracking_panels(shown, &["sac", "sac-no-robust", "pid"], true);
        for p in &mut panels {
            p.title = format!("{title}: {}", p.title);
        }
        let path = out.join(format!("{stem}.png"));
        plot::write_png(&path, &panels, 3, 1800, 1000)?;
        files.push(path);
        if *scenario == "loe" {
            let mut panels = tracking_panels(shown, &["sac", "pid"], false);
            for p in &mut panels {
                p.title = format!("Fig. 5.6 SAC vs PID, LOE: {}", p.title);
            }
            let path = out.join("fig-5.6.png");
            plot::write_png(&path, &panels, 3, 1800, 520)?;
            files.push(path);
        }
    }
    let summary = serde_json::json!({ "runs": runs, "rows": rows });
    let path = out.join("summary.json");
    uav_rl::policy::write_atomic(&path, serde_json::to_string_pretty(&summary)?.as_bytes())?;
    files.push(path);
    Ok(files)
}

/// The thesis's findings per figure (chapter 5 gives no tables or numbers).
pub const THESIS_FINDINGS: [(&str, &str); 4] = [
    ("none", "Fig. 5.3: \"the SAC controller is trying to minimize the overall errors and tracks the reference well\""),
    (
        "loe",
        "Fig. 5.4: aileron -75 %, elevator -80 %, rudder -70 % at 10 s: \"Initially, the aircraft's altitude drops a bit. The situation is even worse in phi and psi. But soon, the aircraft keeps up with reference ... within acceptable limits\"",
    ),
    (
        "rudder-stuck",
        "Fig. 5.5: rudder stuck at 5 deg from 10 s: \"the system remains stable and robust. The errors in yaw and roll motion are inevitably turned to be big but they recover to normal eventually\"",
    ),
    (
        "pid",
        "Fig. 5.6 (LOE): \"When fault occurs, the performance of PID controller degrades a lot while the performance of proposed SAC controller is less fluctuating. But after a while, the performance of PID controller is obviously better than the SAC controller\"",
    ),
];

fn mean_row<'a>(rows: impl Iterator<Item = &'a ScenarioRow>) -> Option<ChannelRow> {
    let v: Vec<&ChannelRow> = rows.map(|r| &r.row).collect();
    let first = (*v.first()?).clone();
    let m = |f: &dyn Fn(&ChannelRow) -> f64| v.iter().map(|r| f(r)).sum::<f64>() / v.len() as f64;
    Some(ChannelRow {
        rmse: m(&|r| r.rmse),
        max_error: m(&|r| r.max_error),
        max_after_fault: m(&|r| r.max_after_fault),
        rmse_late: m(&|r| r.rmse_late),
        recovery_s: m(&|r| r.recovery_s),
        recovered: v.iter().all(|r| r.recovered),
        ..first
    })
}

/// The report as text: per scenario the thesis's finding, then our figures (means over seeds)
/// and which controller is better in the transient and after it.
pub fn format_report(r: &Report) -> String {
    let mut s = String::new();
    let seeds = r.runs.iter().filter(|x| x.variant == "sac" && x.axis == "lon").count();
    for scenario in SCENARIOS {
        let finding = THESIS_FINDINGS.iter().find(|(k, _)| *k == scenario).map(|(_, v)| *v).unwrap_or("");
        let _ = writeln!(s, "\n== {scenario} ==\nthesis: {finding}");
        let _ = writeln!(s, "ours (SAC variants: mean over {seeds} seed(s)):");
        let mut table = Vec::new();
        for c in ["psi", "phi", "h"] {
            for ctl in ["sac", "sac-no-robust", "pid"] {
                if let Some(m) = mean_row(
                    r.rows.iter().filter(|x| x.scenario == scenario && x.row.channel == c && x.row.controller == ctl),
                ) {
                    table.push(m);
                }
            }
        }
        s.push_str(&format_rows(&table));
        for c in ["psi", "phi", "h"] {
            let get = |ctl: &str| table.iter().find(|x| x.channel == c && x.controller == ctl);
            if let (Some(sac), Some(pid)) = (get("sac"), get("pid")) {
                let better = |a: f64, b: f64| if a < b { "SAC" } else { "PID" };
                let _ = writeln!(
                    s,
                    "  {c}: transient (max error 10 s after the fault) better: {} ({:.2} vs PID {:.2}); after it (RMSE late) better: {} ({:.2} vs PID {:.2})",
                    better(sac.max_after_fault, pid.max_after_fault),
                    sac.max_after_fault,
                    pid.max_after_fault,
                    better(sac.rmse_late, pid.rmse_late),
                    sac.rmse_late,
                    pid.rmse_late
                );
            }
        }
    }
    let _ = writeln!(s, "\nthesis: {}", THESIS_FINDINGS[3].1);
    let trained: Vec<&TrainedRun> = r.runs.iter().filter(|x| x.wall_s > 0.0).collect();
    for t in &trained {
        let _ =
            writeln!(s, "training {} seed {} {}: {} steps in {:.1} s", t.variant, t.seed, t.axis, t.steps, t.wall_s);
    }
    if trained.is_empty() {
        let _ = writeln!(s, "every run was reused (complete with the same config)");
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
    fn robust_terms_apply_only_to_ftc_tasks() {
        assert_eq!(robust_terms_set(Some("ftc"), Some(false)).unwrap().unwrap(), "ftc.robust_terms=false");
        assert_eq!(robust_terms_set(Some("pendulum"), None).unwrap(), None);
        let e = robust_terms_set(Some("pendulum"), Some(false)).unwrap_err().to_string();
        assert!(e.contains("--robust-terms") && e.contains("ftc-lon") && e.contains("pendulum"), "{e}");
    }

    #[test]
    fn the_pid_rows_hold_every_channel() {
        let cfg = with_scenario(FtcConfig::default(), "loe", "--fault").unwrap();
        let rows = fly_pid(&cfg).unwrap().rows(&cfg);
        assert_eq!(rows.iter().map(|r| r.channel.as_str()).collect::<Vec<_>>(), ["psi", "phi", "h"]);
        assert!(rows.iter().all(|r| r.rmse > 0.0 && r.max_error >= r.max_after_fault));
        assert!(
            with_scenario(FtcConfig::default(), "flap:stuck=1", "--fault").unwrap_err().to_string().contains("flap")
        );
    }
}
