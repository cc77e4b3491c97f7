//! Evaluating planners over many scenarios, the Table 3.3 comparison, and the helpers the
//! command line builds its commands from.

use serde::Serialize;

use std::sync::Arc;

use crate::Scenario;
use crate::apf::Apf;
use crate::astar::AStar;
use crate::builtin::{N_BUILTIN, builtin};
use crate::error::{PlannerError, Result};
use crate::family::{FAMILY_NAMES, Family, family_scenario};
use crate::flight::CollisionKind;
use crate::flight::{FlightResult, Planner, fly};
use crate::guided::{Guided, GuidedConfig};
use crate::qplanner::{DecisionConfig, QPlanner};
use crate::random::{RandomScenarioConfig, random};
use crate::trained::TrainedPlanner;

/// The planners the command line offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlannerKind {
    /// The 3-D Q-learning planner (section 3.1), trained with eq. 3.1.
    Qlearning,
    /// The pedestrian planner (section 3.2), trained with eqs. 3.10-3.15.
    Pedestrian,
    /// The Q-learning planner with Algorithm 1's decision as printed
    /// ([`crate::qplanner::DecisionConfig::thesis`]).
    QlearningThesis,
    /// The pedestrian planner with Algorithm 2's decision as printed.
    PedestrianThesis,
    /// The A* baseline.
    Astar,
    /// The potential field baseline.
    Apf,
    /// The guided planner ([`crate::guided`]): a global route over the fixed obstacles and
    /// the pedestrian table as its local layer.
    Guided,
}

/// The planner names `--planner` accepts.
pub const PLANNER_NAMES: &str = "qlearning, pedestrian, qlearning-thesis, pedestrian-thesis, guided, astar, apf";

impl std::str::FromStr for PlannerKind {
    type Err = PlannerError;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| PlannerError::InvalidConfig {
            key: "planner".into(),
            value: s.into(),
            accepted: PLANNER_NAMES.into(),
        })
    }
}

/// A planner of `kind`; the learned ones fly `policy`, which must exist and have been
/// trained with the matching reward.
pub fn make_planner(kind: PlannerKind, policy: Option<&TrainedPlanner>) -> Result<Box<dyn Planner>> {
    let learned = |want: &str, decision: DecisionConfig| -> Result<Box<dyn Planner>> {
        let p = policy.ok_or_else(|| PlannerError::InvalidConfig {
            key: "policy".into(),
            value: "none".into(),
            accepted: format!(
                "a run directory trained with --reward {}",
                if want == "qlearning" { "basic" } else { want }
            ),
        })?;
        if p.planner_name() != want {
            return Err(PlannerError::InvalidConfig {
                key: "policy".into(),
                value: format!("a {} table", p.planner_name()),
                accepted: format!("a {want} table"),
            });
        }
        let name = if decision == DecisionConfig::thesis() { format!("{want}-thesis") } else { want.to_string() };
        Ok(Box::new(QPlanner::new(name, Arc::clone(&p.table)).with_decision(decision)))
    };
    match kind {
        PlannerKind::Qlearning => learned("qlearning", DecisionConfig::default()),
        PlannerKind::Pedestrian => learned("pedestrian", DecisionConfig::default()),
        PlannerKind::QlearningThesis => learned("qlearning", DecisionConfig::thesis()),
        PlannerKind::PedestrianThesis => learned("pedestrian", DecisionConfig::thesis()),
        PlannerKind::Astar => Ok(Box::new(AStar::default())),
        PlannerKind::Apf => Ok(Box::new(Apf::default())),
        PlannerKind::Guided => {
            let p = policy.ok_or_else(|| PlannerError::InvalidConfig {
                key: "policy".into(),
                value: "none".into(),
                accepted: "a run directory trained with --reward pedestrian (the local layer)".into(),
            })?;
            Ok(Box::new(Guided::new(Arc::clone(&p.table), GuidedConfig::default())))
        }
    }
}

impl PlannerKind {
    /// Every planner, in the order of [`PLANNER_NAMES`].
    pub const ALL: [PlannerKind; 7] = [
        Self::Qlearning,
        Self::Pedestrian,
        Self::QlearningThesis,
        Self::PedestrianThesis,
        Self::Guided,
        Self::Astar,
        Self::Apf,
    ];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Qlearning => "qlearning",
            Self::Pedestrian => "pedestrian",
            Self::Astar => "astar",
            Self::Apf => "apf",
            Self::Guided => "guided",
            Self::QlearningThesis => "qlearning-thesis",
            Self::PedestrianThesis => "pedestrian-thesis",
        }
    }

    /// Whether it flies a trained table.
    pub fn needs_policy(self) -> bool {
        !matches!(self, Self::Astar | Self::Apf)
    }
}

/// The scenario named on the command line: `builtin:N`, `random:SEED` (drawn with
/// `random_cfg`), `random:FAMILY:SEED` (a world of [`Family`]) or a JSON file's path.
pub fn scenario_from_spec(spec: &str, random_cfg: &RandomScenarioConfig) -> Result<Scenario> {
    let bad = |accepted: String| PlannerError::InvalidConfig { key: "scenario".into(), value: spec.into(), accepted };
    if let Some((family, seed)) = spec.strip_prefix("random:").and_then(|r| r.split_once(':')) {
        let family: Family =
            family.parse().map_err(|_| bad(format!("random:FAMILY:SEED with FAMILY one of {FAMILY_NAMES}")))?;
        let seed = seed.parse::<u64>().map_err(|_| bad("random:FAMILY:SEED with an unsigned integer seed".into()))?;
        return Ok(family_scenario(family, seed));
    }
    if let Some(n) = spec.strip_prefix("builtin:") {
        return builtin(n.parse::<usize>().map_err(|_| bad(format!("builtin:1..={N_BUILTIN}")))?);
    }
    if let Some(seed) = spec.strip_prefix("random:") {
        let seed = seed.parse::<u64>().map_err(|_| bad("random:SEED with an unsigned integer seed".into()))?;
        return Ok(random(seed, random_cfg));
    }
    Scenario::from_json_file(spec)
}

/// `count` random scenarios, the `i`-th drawn with seed `seed + i`.
pub fn random_scenarios(count: usize, seed: u64, cfg: &RandomScenarioConfig) -> Vec<Scenario> {
    (0..count as u64).map(|i| random(seed.wrapping_add(i), cfg)).collect()
}

/// `count` worlds of `family`, the `i`-th `random:FAMILY:(seed + i)`.
pub fn family_scenarios(family: Family, count: usize, seed: u64) -> Vec<Scenario> {
    (0..count as u64).map(|i| family_scenario(family, seed.wrapping_add(i))).collect()
}

/// One planner's aggregate over a set of scenarios.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlannerSummary {
    /// The planner.
    pub planner: String,
    /// Scenarios flown.
    pub scenarios: usize,
    /// Fraction that reached the goal.
    pub success_rate: f64,
    /// Fraction that collided.
    pub collision_rate: f64,
    /// Fraction that timed out.
    pub timeout_rate: f64,
    /// Flights that reached the goal.
    pub successes: usize,
    /// Flights that hit a fixed obstacle.
    pub collisions_fixed: usize,
    /// Flights that hit a moving sphere.
    pub collisions_moving: usize,
    /// Flights that left the bounds.
    pub collisions_bounds: usize,
    /// Flights that ran out of steps.
    pub timeouts: usize,
    /// Timed-out flights that looped: at least a quarter of their steps ended on a
    /// position visited before.
    pub timeouts_looping: usize,
    /// Mean revisits (steps ending on a position visited before) of the timed-out flights.
    pub mean_timeout_revisits: f64,
    /// Mean path length of the successful flights, m.
    pub mean_path_length_m: f64,
    /// Mean path length relative to A*'s: the sum of this planner's path lengths over the
    /// sum of A*'s, over the scenarios both reached the goal in (1 for A* itself; NaN
    /// without A* in the set).
    pub path_length_vs_astar: f64,
    /// Mean of the per-scenario ratios of path length to A*'s, same scenarios.
    pub mean_path_ratio_vs_astar: f64,
    /// Median of the per-scenario ratios, same scenarios.
    pub median_path_ratio_vs_astar: f64,
    /// Scenarios the ratio is taken over.
    pub ratio_scenarios: usize,
    /// Mean minimum clearance of the successful flights, m.
    pub mean_min_clearance_m: f64,
    /// Mean steps of the successful flights.
    pub mean_steps: f64,
    /// Mean decision time over every step of every flight, microseconds.
    pub mean_decision_us: f64,
    /// The 99th percentile of the decision times of every step of every flight,
    /// microseconds.
    pub p99_decision_us: f64,
    /// Global routes computed (planners with a global layer; 0 for the others).
    pub routes: usize,
    /// Mean wall-clock time of a global route, ms (NaN without routes).
    pub mean_route_ms: f64,
    /// The 99th percentile of the global route times, ms (NaN without routes).
    pub p99_route_ms: f64,
}

/// The flights of several planners over the same scenarios.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// One summary per planner, in the order given.
    pub summaries: Vec<PlannerSummary>,
    /// `results[p][s]`: planner `p` on scenario `s` (paths dropped to keep it small).
    #[serde(skip)]
    pub results: Vec<Vec<FlightResult>>,
}

impl Evaluation {
    /// The summaries as a JSON value (`{"planners": [...]}`).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({ "planners": self.summaries })
    }
}

/// The `q`-quantile (nearest rank) of `xs`, NaN when empty.
fn quantile(mut xs: Vec<f64>, q: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.sort_by(f64::total_cmp);
    let k = ((q * xs.len() as f64).ceil() as usize).clamp(1, xs.len()) - 1;
    xs[k]
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

/// Flies every planner on every scenario (in order; no parallelism, so results are
/// reproducible) and summarises.
pub fn evaluate(planners: &mut [Box<dyn Planner>], scenarios: &[Scenario]) -> Evaluation {
    let results: Vec<Vec<FlightResult>> = planners
        .iter_mut()
        .map(|p| {
            scenarios
                .iter()
                .map(|s| {
                    let mut r = fly(s, p.as_mut());
                    r.path = Vec::new();
                    r
                })
                .collect()
        })
        .collect();
    summarise(results)
}

/// A planner made afresh for each thread of [`evaluate_parallel`].
pub type PlannerFactory<'a> = &'a (dyn Fn() -> Box<dyn Planner> + Sync);

/// As [`evaluate`], over `threads` threads: each planner made by its factory once per
/// thread, the scenarios dealt out in contiguous blocks. Each flight depends only on its
/// scenario (every planner starts it afresh in [`Planner::begin`]), so the results are the
/// same, flight for flight, on any number of threads (only the timings differ).
/// `progress` is called with the flights done so far after each one.
pub fn evaluate_parallel(
    factories: &[PlannerFactory<'_>],
    scenarios: &[Scenario],
    threads: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Evaluation {
    let threads = threads.clamp(1, scenarios.len().max(1));
    let per = scenarios.len().div_ceil(threads);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let blocks: Vec<Vec<Vec<FlightResult>>> = std::thread::scope(|scope| {
        let handles: Vec<_> = scenarios
            .chunks(per.max(1))
            .map(|block| {
                let done = &done;
                scope.spawn(move || {
                    factories
                        .iter()
                        .map(|make| {
                            let mut p = make();
                            block
                                .iter()
                                .map(|s| {
                                    let mut r = fly(s, p.as_mut());
                                    r.path = Vec::new();
                                    progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                                    r
                                })
                                .collect()
                        })
                        .collect()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().expect("a planner thread panicked")).collect()
    });
    let mut results: Vec<Vec<FlightResult>> = vec![Vec::with_capacity(scenarios.len()); factories.len()];
    for block in blocks {
        for (p, rs) in block.into_iter().enumerate() {
            results[p].extend(rs);
        }
    }
    summarise(results)
}

/// The summaries of `results[p][s]` (planner `p`, scenario `s`).
pub fn summarise(results: Vec<Vec<FlightResult>>) -> Evaluation {
    let astar = results.iter().position(|rs| rs.first().is_some_and(|r| r.planner == "astar"));
    let summaries = results
        .iter()
        .map(|rs| {
            let n = rs.len().max(1) as f64;
            let ok = || rs.iter().filter(|r| r.success);
            let pairs: Vec<(f64, f64)> = match astar {
                Some(a) => rs
                    .iter()
                    .zip(&results[a])
                    .filter(|(r, b)| r.success && b.success && b.path_length_m > 0.0)
                    .map(|(r, b)| (r.path_length_m, b.path_length_m))
                    .collect(),
                None => Vec::new(),
            };
            let mut ratios: Vec<f64> = pairs.iter().map(|(r, b)| r / b).collect();
            ratios.sort_by(f64::total_cmp);
            let (sum, sum_astar) = pairs.iter().fold((0.0, 0.0), |(x, y), (r, b)| (x + r, y + b));
            let hits = |k: CollisionKind| rs.iter().filter(|r| r.collision == Some(k)).count();
            let timeouts = || rs.iter().filter(|r| r.timed_out);
            let routes: Vec<f64> = rs.iter().flat_map(|r| r.route_ms.iter().copied()).collect();
            PlannerSummary {
                planner: rs.first().map(|r| r.planner.clone()).unwrap_or_default(),
                scenarios: rs.len(),
                success_rate: ok().count() as f64 / n,
                collision_rate: rs.iter().filter(|r| r.collided).count() as f64 / n,
                timeout_rate: rs.iter().filter(|r| r.timed_out).count() as f64 / n,
                successes: ok().count(),
                collisions_fixed: hits(CollisionKind::Fixed),
                collisions_moving: hits(CollisionKind::Moving),
                collisions_bounds: hits(CollisionKind::Bounds),
                timeouts: timeouts().count(),
                timeouts_looping: timeouts().filter(|r| 4 * r.revisits >= r.steps).count(),
                mean_timeout_revisits: mean(timeouts().map(|r| r.revisits as f64)),
                mean_path_length_m: mean(ok().map(|r| r.path_length_m)),
                path_length_vs_astar: if pairs.is_empty() { f64::NAN } else { sum / sum_astar },
                mean_path_ratio_vs_astar: mean(ratios.iter().copied()),
                median_path_ratio_vs_astar: ratios.get(ratios.len() / 2).copied().unwrap_or(f64::NAN),
                ratio_scenarios: ratios.len(),
                mean_min_clearance_m: mean(ok().map(|r| r.min_clearance_m)),
                mean_steps: mean(ok().map(|r| r.steps as f64)),
                mean_decision_us: mean(rs.iter().flat_map(|r| r.decision_us.iter().map(|&t| f64::from(t)))),
                p99_decision_us: quantile(
                    rs.iter().flat_map(|r| r.decision_us.iter().map(|&t| f64::from(t))).collect(),
                    0.99,
                ),
                mean_route_ms: mean(routes.iter().copied()),
                routes: routes.len(),
                p99_route_ms: quantile(routes, 0.99),
            }
        })
        .collect();
    Evaluation { summaries, results }
}

/// `trained` planners plus A* and the potential field over `scenarios`.
pub fn evaluate_with_baselines(trained: &[&TrainedPlanner], scenarios: &[Scenario]) -> Evaluation {
    let mut planners: Vec<Box<dyn Planner>> =
        trained.iter().map(|t| Box::new(t.planner()) as Box<dyn Planner>).collect();
    planners.push(Box::new(AStar::default()));
    planners.push(Box::new(Apf::default()));
    evaluate(&mut planners, scenarios)
}

/// Table 3.3's path lengths, m: (Q-learning, pedestrian) per scenario.
pub const THESIS_TABLE_3_3: [(f64, f64); 3] = [(146.2, 140.7), (158.4, 148.2), (165.1, 150.8)];

/// Table 3.2's miss rates, per 10^4 episodes: fixed, moving, mixed phases.
pub const THESIS_TABLE_3_2: [[f64; 3]; 3] = [[0.154, 0.055, 0.028], [0.114, 0.058, 0.023], [0.033, 0.016, 0.005]];

/// Table 3.1's success rates at 100, 200, ..., 800 episodes.
pub const THESIS_TABLE_3_1: [f64; 8] = [0.65, 0.71, 0.77, 0.813, 0.844, 0.863, 0.88, 0.894];

/// One row of the Table 3.3 comparison.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table33Row {
    /// Built-in scenario number.
    pub scenario: usize,
    /// The thesis's Q-learning path length, m.
    pub thesis_qlearning_m: f64,
    /// The thesis's pedestrian path length, m.
    pub thesis_pedestrian_m: f64,
    /// Our Q-learning flight.
    pub qlearning: FlightResult,
    /// Our pedestrian flight.
    pub pedestrian: FlightResult,
}

impl Table33Row {
    /// Whether the row shows the thesis's finding: both reach the goal without collision
    /// and the pedestrian path is shorter.
    pub fn reproduces_finding(&self) -> bool {
        self.qlearning.success
            && self.pedestrian.success
            && self.pedestrian.path_length_m < self.qlearning.path_length_m
    }
}

/// Table 3.3 on the three built-in scenarios: both planners flown with the decision as
/// printed (Algorithms 1 and 2, [`DecisionConfig::thesis`]), next to the thesis's lengths.
pub fn table_3_3(qlearning: &TrainedPlanner, pedestrian: &TrainedPlanner) -> Result<Vec<Table33Row>> {
    (1..=N_BUILTIN)
        .map(|n| {
            let s = builtin(n)?;
            Ok(Table33Row {
                scenario: n,
                thesis_qlearning_m: THESIS_TABLE_3_3[n - 1].0,
                thesis_pedestrian_m: THESIS_TABLE_3_3[n - 1].1,
                qlearning: fly(&s, &mut qlearning.planner().with_decision(DecisionConfig::thesis())),
                pedestrian: fly(&s, &mut pedestrian.planner().with_decision(DecisionConfig::thesis())),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planner_names_parse_and_the_list_names_them_all() {
        let names: Vec<&str> = PlannerKind::ALL.iter().map(|k| k.name()).collect();
        assert_eq!(names.join(", "), PLANNER_NAMES);
        for k in PlannerKind::ALL {
            assert_eq!(k.name().parse::<PlannerKind>().unwrap(), k);
        }
        assert!("rrt".parse::<PlannerKind>().unwrap_err().to_string().contains(PLANNER_NAMES));
    }
}
