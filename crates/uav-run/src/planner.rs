//! `uav train planner`, `uav plan`, `uav eval planner` and `uav reproduce table-3.3`:
//! the chapter-3 planners from the command line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Context, Result};
use serde::Serialize;
use uav_planner::evaluate::{PLANNER_NAMES, PlannerFactory, evaluate_parallel, family_scenarios};
use uav_planner::{
    FAMILY_NAMES, Family, Planner, PlannerError, PlannerKind, RandomScenarioConfig, RewardKind, TrainConfig,
    TrainedPlanner, fly, make_planner, scenario_from_spec, train_with,
};
use uav_rl::layout::{Layout, Plot};

use crate::progress::{CounterSpec, Progress};

use crate::error::RunError;

/// Bad input (a scenario, a planner file, a value) becomes a usage error with exit code 2.
fn input(e: PlannerError) -> RunError {
    if e.is_input_error() { RunError::usage(e.to_string()) } else { e.into() }
}

/// For files the user named to be read (a scenario, a trained planner): one that is
/// missing, a directory or unreadable is bad input too (exit code 2), not a failure while
/// running.
fn named_input(e: PlannerError) -> RunError {
    RunError::usage(e.to_string())
}

/// Parses `--reward`.
pub fn reward_kind(name: &str) -> Result<RewardKind> {
    match name {
        "basic" => Ok(RewardKind::Basic),
        "pedestrian" => Ok(RewardKind::Pedestrian),
        _ => Err(RunError::usage(format!("invalid value '{name}' for '--reward' (accepted: basic, pedestrian)"))),
    }
}

/// What `uav train planner` wrote.
#[derive(Debug, Clone, Serialize)]
pub struct PlannerRun {
    /// The run directory.
    pub run_dir: PathBuf,
    /// The reward the table was trained with.
    pub reward: String,
    /// Training episodes over all phases.
    pub episodes: u64,
    /// The seed.
    pub seed: u64,
    /// Size of `qtable.bin` in bytes.
    pub table_bytes: u64,
    /// States with a row in the table.
    pub table_rows: usize,
    /// Wall-clock training time (s).
    pub train_seconds: f64,
    /// Miss rate (collisions and timeouts) of the last 10,000 episodes, or of all of them
    /// when there are fewer.
    pub final_miss_rate: f64,
}

/// Trains a planner and writes its run directory: `qtable.bin`, `training_curves.csv` and
/// `planner.json` (this summary).
pub fn train_planner(
    reward: &str,
    curriculum: &str,
    episodes_per_phase: Option<u64>,
    seed: u64,
    out: Option<PathBuf>,
    force: bool,
    progress: &crate::progress::Progress,
) -> Result<PlannerRun> {
    let kind = reward_kind(reward)?;
    let mut cfg = TrainConfig::for_reward(kind);
    if let Some(n) = episodes_per_phase {
        cfg = cfg.with_episodes(n);
    }
    match curriculum {
        "thesis" => {}
        "families" => {
            let n = cfg.phases.last().map_or(30_000, |p| p.episodes);
            cfg = cfg.with_family_curriculum(n);
        }
        _ => {
            return Err(RunError::usage(format!(
                "invalid value '{curriculum}' for '--curriculum' (accepted: thesis, families)"
            )));
        }
    }
    if episodes_per_phase == Some(0) {
        return Err(RunError::usage("invalid value '0' for '--episodes' (accepted: an integer >= 1)"));
    }
    let dir = out.unwrap_or_else(|| PathBuf::from("runs").join(format!("planner__{reward}__{seed}")));
    if dir.join("qtable.bin").exists() && !force {
        return Err(RunError::usage(format!(
            "run directory '{}' already holds a planner (use --force to overwrite it)",
            dir.display()
        )));
    }
    std::fs::create_dir_all(&dir)
        .map_err(|e| RunError::usage(format!("cannot create run directory '{}': {e}", dir.display())))?;
    let t0 = Instant::now();
    let mut last_line = Instant::now();
    let trained = train_with(&cfg, seed, &mut |p| {
        if last_line.elapsed().as_secs_f64() > 1.0 {
            last_line = Instant::now();
            progress.note(&format!(
                "{} phase: episode {}/{}, recent success {:.1}%, {} table rows, {:.0} episodes/s",
                p.phase.name(),
                p.episodes_done,
                p.episodes_total,
                100.0 * p.recent_success_rate,
                p.table_rows,
                p.episodes_done as f64 / t0.elapsed().as_secs_f64()
            ));
        }
    });
    let saved = trained.save(&dir).map_err(input)?;
    let records = &trained.curves.records;
    let tail = &records[records.len().saturating_sub(10_000)..];
    let misses = tail.iter().filter(|r| r.outcome != uav_planner::trained::EpisodeOutcome::Success).count();
    let run = PlannerRun {
        run_dir: dir.clone(),
        reward: reward.to_string(),
        episodes: records.len() as u64,
        seed,
        table_bytes: saved.table_bytes,
        table_rows: trained.table.n_rows(),
        train_seconds: trained.train_seconds,
        final_miss_rate: misses as f64 / tail.len().max(1) as f64,
    };
    let json = serde_json::to_string_pretty(&run)?;
    std::fs::write(dir.join("planner.json"), json).with_context(|| format!("cannot write {}", dir.display()))?;
    Ok(run)
}

fn load_policy(kind: PlannerKind, policy: Option<&Path>) -> Result<Option<TrainedPlanner>> {
    match (kind, policy) {
        (k, None) if k.needs_policy() => Err(RunError::usage(format!(
            "--planner {} needs --policy RUN_DIR (a directory written by `uav train planner`)",
            k.name()
        ))),
        (_, Some(dir)) => Ok(Some(TrainedPlanner::load(dir).map_err(named_input)?)),
        (_, None) => Ok(None),
    }
}

/// `uav plan`: flies one scenario; returns the flight's JSON and writes the path CSV into
/// `out` when given.
pub fn plan(spec: &str, planner: &str, policy: Option<&Path>, out: Option<&Path>) -> Result<serde_json::Value> {
    let kind: PlannerKind = planner.parse().map_err(|e: PlannerError| {
        RunError::usage(format!("invalid value '{planner}' for '--planner' (accepted: {PLANNER_NAMES}): {e}"))
    })?;
    let scenario = scenario_from_spec(spec, &RandomScenarioConfig::default()).map_err(named_input)?;
    let trained = load_policy(kind, policy)?;
    let mut p = make_planner(kind, trained.as_ref()).map_err(input)?;
    let result = fly(&scenario, p.as_mut());
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        result.write_csv(dir.join("path.csv"), scenario.dt).map_err(input)?;
        std::fs::write(dir.join("flight.json"), serde_json::to_string_pretty(&result.to_json())?)?;
        log_flight(dir, &scenario, &result, planner)?;
    }
    Ok(result.to_json())
}

/// The most worlds `uav eval planner --count` flies.
pub const MAX_EVAL_COUNT: usize = 100_000;

/// What `uav eval planner` flies.
#[derive(Debug, Clone)]
pub struct PlannerEvalOptions {
    /// The world family.
    pub family: Family,
    /// Worlds to fly, 1..=[`MAX_EVAL_COUNT`].
    pub count: usize,
    /// The first world's seed; world `i` is `random:FAMILY:(seed + i)`.
    pub seed: u64,
    /// The planners, in order; `None`: the run's own planner, `guided` when the run's table
    /// is a pedestrian one, `astar` and `apf`.
    pub planners: Option<Vec<PlannerKind>>,
    /// Threads to fly on (the flights are the same on any number).
    pub threads: usize,
}

/// Parses `--planners`: names joined by ','.
pub fn planner_list(text: &str) -> Result<Vec<PlannerKind>> {
    let kinds = text
        .split(',')
        .map(|name| {
            name.trim().parse::<PlannerKind>().map_err(|_| {
                RunError::usage(format!(
                    "invalid value '{text}' for '--planners' (accepted: names joined by ',' from {PLANNER_NAMES})"
                ))
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(kinds)
}

/// Parses `--family`.
pub fn family(name: &str) -> Result<Family> {
    name.parse()
        .map_err(|_| RunError::usage(format!("invalid value '{name}' for '--family' (accepted: {FAMILY_NAMES})")))
}

/// `uav eval planner`: the run's planner beside the guided planner, A* and APF over `count`
/// worlds of a family, with the failure analysis and the planning times. Returns the JSON
/// object (`family`, `count`, `seed`, `threads`, `world`, `planners`).
pub fn eval_planner(run_dir: &Path, opts: &PlannerEvalOptions, progress: &Progress) -> Result<serde_json::Value> {
    if opts.count == 0 || opts.count > MAX_EVAL_COUNT {
        return Err(RunError::usage(format!(
            "invalid value for '--count' (accepted: an integer in 1..={MAX_EVAL_COUNT}; got {})",
            if opts.count == 0 { "0 or less".to_string() } else { opts.count.to_string() }
        )));
    }
    let trained = TrainedPlanner::load(run_dir).map_err(named_input)?;
    let own = if trained.planner_name() == "qlearning" { PlannerKind::Qlearning } else { PlannerKind::Pedestrian };
    let kinds = match &opts.planners {
        Some(k) => k.clone(),
        None if own == PlannerKind::Pedestrian => {
            vec![own, PlannerKind::Guided, PlannerKind::Astar, PlannerKind::Apf]
        }
        None => vec![own, PlannerKind::Astar, PlannerKind::Apf],
    };
    // Each planner once here, so a table of the wrong kind is refused before any flight.
    for &k in &kinds {
        make_planner(k, Some(&trained)).map_err(input)?;
    }
    let scenarios = family_scenarios(opts.family, opts.count, opts.seed);
    let makers: Vec<Box<dyn Fn() -> Box<dyn Planner> + Sync>> = kinds
        .iter()
        .map(|&k| {
            let t = &trained;
            Box::new(move || make_planner(k, Some(t)).expect("checked above"))
                as Box<dyn Fn() -> Box<dyn Planner> + Sync>
        })
        .collect();
    let factories: Vec<PlannerFactory<'_>> = makers.iter().map(|m| m.as_ref()).collect();
    let total = (opts.count * kinds.len()) as u64;
    let counter = std::sync::Mutex::new(progress.counter(CounterSpec {
        label: format!("{} worlds", opts.family),
        total,
        unit: "flights",
        position: 0,
    }));
    let t0 = Instant::now();
    let eval = evaluate_parallel(&factories, &scenarios, opts.threads, &|done| {
        let mut c = counter.lock().unwrap_or_else(|p| p.into_inner());
        c.update(done as u64, &format!("{:.0} flights/s", done as f64 / t0.elapsed().as_secs_f64().max(1e-9)));
    });
    counter.lock().unwrap_or_else(|p| p.into_inner()).finish();
    let s = &scenarios[0];
    let extent = s.bounds.size();
    let nodes = s.lattice_nodes();
    Ok(serde_json::json!({
        "family": opts.family.name(),
        "count": opts.count,
        "seed": opts.seed,
        "threads": opts.threads,
        "world": {
            "bounds_m": [extent.x, extent.y, extent.z],
            "step_m": s.step_length(),
            "lattice_nodes": nodes,
        },
        "planners": eval.summaries,
    }))
}

/// The text table of [`eval_planner`]'s JSON.
pub fn eval_table(v: &serde_json::Value) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} worlds of family {} (seeds {}..{}), {} x {} x {} m, lattice of {} nodes",
        v["count"],
        v["family"].as_str().unwrap_or("?"),
        v["seed"],
        v["seed"].as_u64().unwrap_or(0).wrapping_add(v["count"].as_u64().unwrap_or(0)),
        v["world"]["bounds_m"][0],
        v["world"]["bounds_m"][1],
        v["world"]["bounds_m"][2],
        v["world"]["lattice_nodes"],
    );
    let _ = writeln!(
        out,
        "{:<18} {:>8} {:>7} {:>7} {:>7} {:>9} {:>10} {:>9} {:>9} {:>9} {:>10} {:>10}",
        "planner",
        "success",
        "fixed",
        "moving",
        "timeout",
        "(looping)",
        "length/A*",
        "median",
        "dec. us",
        "p99 us",
        "route ms",
        "p99 ms"
    );
    let f = |x: &serde_json::Value, d: usize| match x.as_f64() {
        Some(x) if x.is_finite() => format!("{x:.d$}"),
        _ => "-".into(),
    };
    for p in v["planners"].as_array().into_iter().flatten() {
        let _ = writeln!(
            out,
            "{:<18} {:>7}% {:>7} {:>7} {:>7} {:>9} {:>10} {:>9} {:>9} {:>9} {:>10} {:>10}",
            p["planner"].as_str().unwrap_or("?"),
            f(&serde_json::json!(p["success_rate"].as_f64().map(|x| 100.0 * x)), 1),
            p["collisions_fixed"],
            p["collisions_moving"],
            p["timeouts"],
            p["timeouts_looping"],
            f(&p["path_length_vs_astar"], 3),
            f(&p["median_path_ratio_vs_astar"], 3),
            f(&p["mean_decision_us"], 2),
            f(&p["p99_decision_us"], 2),
            f(&p["mean_route_ms"], 2),
            f(&p["p99_route_ms"], 2),
        );
    }
    out.push_str("fixed, moving: flights that hit a fixed obstacle or a moving sphere; (looping): time-outs with a quarter of their steps on positions visited before; length/A*: summed path lengths over A*'s on the worlds both reached\n");
    out
}

/// Replays `result`'s flight of `scenario` through the sinks: `log.mcap`, `log.rrd` and
/// `trajectory.png` in `dir`. The world is advanced exactly as [`fly`] advanced it, so the
/// moving obstacles are where the planner saw them. The planner's frame is already
/// x east, y north, z up.
fn log_flight(
    dir: &Path,
    scenario: &uav_planner::Scenario,
    result: &uav_planner::FlightResult,
    planner: &str,
) -> Result<()> {
    use uav_rl::telemetry::{Body, BodyKind, Geometry, Shape};
    let v = |p: uav_planner::Vec3| [p.x, p.y, p.z];
    let meta = crate::sinks::RunMeta {
        task: "planner".into(),
        algo: planner.into(),
        seed: 0,
        config_toml: serde_json::to_string_pretty(&result.to_json()).unwrap_or_default(),
        kind: "plan".into(),
    };
    let mut rec = crate::sinks::Recorder::open(dir, "log", &crate::sinks::LogConfig::default(), &meta, 1, true)?;
    let mut world = scenario.world();
    let mut geometry = Geometry::default();
    let (lo, hi) = (v(world.bounds.min), v(world.bounds.max));
    let center = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])];
    let half = [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]), 0.5 * (hi[2] - lo[2])];
    geometry.push("bounds", Shape::Box { center, half_extents: half }, [200, 200, 200, 40]);
    geometry.push("start", Shape::Points { points: vec![v(scenario.start)], radius: 1.0 }, [30, 144, 255, 255]);
    geometry.push("goal", Shape::Points { points: vec![v(scenario.goal)], radius: 1.0 }, [255, 215, 0, 255]);
    for (i, o) in world.obstacles.iter().enumerate().filter(|(_, o)| !o.is_moving()) {
        let c = v(o.center());
        let shape = match o.shape() {
            uav_planner::ObstacleShape::Box { half_extents } => Shape::Box { center: c, half_extents },
            uav_planner::ObstacleShape::Sphere { radius } => Shape::Sphere { center: c, radius },
            uav_planner::ObstacleShape::Cylinder { radius, half_height } => {
                Shape::Cylinder { center: c, radius, half_height }
            }
        };
        geometry.push(format!("obstacle_{i}"), shape, BodyKind::Obstacle.color());
    }
    let fill = |f: &mut uav_rl::telemetry::Frame, world: &uav_planner::World, k: usize| {
        f.sim_time = Some(k as f64 * scenario.dt);
        f.bodies.push(Body::new("uav", BodyKind::Uav, v(result.path[k]), scenario.uav_radius));
        for (i, o) in world.obstacles.iter().enumerate().filter(|(_, o)| o.is_moving()) {
            f.bodies.push(Body::new(format!("obstacle_{i}"), BodyKind::Obstacle, v(o.center()), o.bounding_radius()));
        }
        f.scalar("clearance_m", world.clearance(result.path[k]));
        f.scalar("distance_to_goal_m", (scenario.goal - result.path[k]).length());
    };
    rec.set_layout(Layout::new([
        Plot::new("clearance to the nearest obstacle", "m", ["clearance_m"]),
        Plot::new("distance to the goal", "m", ["distance_to_goal_m"]),
    ]));
    rec.begin_scene(geometry, 0, 0, |f| fill(f, &world, 0))?;
    for k in 1..result.path.len() {
        world.advance(scenario.dt);
        rec.step_with(k as u64, |f| fill(f, &world, k))?;
    }
    rec.end(0, result.path.len() as u64, &[("success".into(), f64::from(u8::from(result.success)))])?;
    rec.finish()?;
    if let Some(trace) = &rec.trace {
        crate::run_plots::evaluation_plots(dir, trace, &format!("{planner} flight"))?;
    }
    Ok(())
}
