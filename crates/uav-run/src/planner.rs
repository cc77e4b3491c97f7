//! `uav train planner`, `uav plan`, `uav eval planner` and `uav reproduce table-3.3`:
//! the chapter-3 planners from the command line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Context, Result};
use serde::Serialize;
use uav_planner::{
    PlannerError, PlannerKind, RandomScenarioConfig, RewardKind, TrainedPlanner, evaluate_with_baselines, fly,
    make_planner, random_scenarios, scenario_from_spec, train,
};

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
    episodes_per_phase: Option<u64>,
    seed: u64,
    out: Option<PathBuf>,
    force: bool,
    progress: &crate::progress::Progress,
) -> Result<PlannerRun> {
    let kind = reward_kind(reward)?;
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
    let trained = train(kind, episodes_per_phase, seed, &mut |p| {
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
        (PlannerKind::Qlearning | PlannerKind::Pedestrian, None) => Err(RunError::usage(format!(
            "--planner {} needs --policy RUN_DIR (a directory written by `uav train planner`)",
            if kind == PlannerKind::Qlearning { "qlearning" } else { "pedestrian" }
        ))),
        (_, Some(dir)) => Ok(Some(TrainedPlanner::load(dir).map_err(named_input)?)),
        (_, None) => Ok(None),
    }
}

/// `uav plan`: flies one scenario; returns the flight's JSON and writes the path CSV into
/// `out` when given.
pub fn plan(spec: &str, planner: &str, policy: Option<&Path>, out: Option<&Path>) -> Result<serde_json::Value> {
    let kind: PlannerKind = planner.parse().map_err(|e: PlannerError| {
        RunError::usage(format!(
            "invalid value '{planner}' for '--planner' (accepted: qlearning, pedestrian, astar, apf): {e}"
        ))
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

/// `uav eval planner`: the run's planner beside A* and APF over `count` random scenarios.
pub fn eval_planner(run_dir: &Path, count: usize, seed: u64) -> Result<serde_json::Value> {
    if count == 0 {
        return Err(RunError::usage("invalid value '0' for '--count' (accepted: an integer >= 1)"));
    }
    let trained = TrainedPlanner::load(run_dir).map_err(named_input)?;
    let scenarios = random_scenarios(count, seed, &RandomScenarioConfig::default());
    Ok(evaluate_with_baselines(&[&trained], &scenarios).to_json())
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
