//! Compares settings of the guided planner (and of the pedestrian planner's decision) on
//! worlds of the families, with path lengths relative to the shortest route around the
//! fixed obstacles. For tuning on seeds kept apart from the ones reported.
//!
//! `cargo run --release -p uav-planner --example tune_guided -- RUN_DIR COUNT SEED 'JSON' ...`
//! where each JSON is a partial [`GuidedConfig`], or `ped:JSON` a partial [`DecisionConfig`].

use std::sync::Arc;

use uav_planner::evaluate::{PlannerFactory, evaluate_parallel, family_scenarios};
use uav_planner::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let trained = TrainedPlanner::load(&args[1]).expect("a planner run directory");
    let count: usize = args[2].parse().expect("a count");
    let seed: u64 = args[3].parse().expect("a seed");
    let variants: Vec<String> = args[4..].to_vec();
    for family in [Family::Sparse, Family::Dense, Family::City] {
        let scenarios = family_scenarios(family, count, seed);
        let shortest: Vec<f64> = scenarios
            .iter()
            .map(|s| {
                let r = astar::static_route(s, 0.0).unwrap_or_default();
                let mut p = s.start;
                r.iter().map(|&q| std::mem::replace(&mut p, q).distance(q)).sum()
            })
            .collect();
        let makers: Vec<Box<dyn Fn() -> Box<dyn Planner> + Sync>> = variants
            .iter()
            .map(|v| {
                let table = Arc::clone(&trained.table);
                let v = v.clone();
                Box::new(move || -> Box<dyn Planner> {
                    if let Some(p) = v.strip_prefix("ped:") {
                        let cfg: qplanner::DecisionConfig = serde_json::from_str(p).expect("a decision config");
                        Box::new(QPlanner::new("pedestrian", Arc::clone(&table)).with_decision(cfg))
                    } else {
                        let cfg: GuidedConfig = serde_json::from_str(&v).expect("a guided config");
                        Box::new(Guided::new(Arc::clone(&table), cfg))
                    }
                }) as Box<dyn Fn() -> Box<dyn Planner> + Sync>
            })
            .collect();
        let factories: Vec<PlannerFactory<'_>> = makers.iter().map(|m| m.as_ref()).collect();
        let threads = std::env::var("THREADS").ok().and_then(|t| t.parse().ok()).unwrap_or(2);
        let e = evaluate_parallel(&factories, &scenarios, threads, &|_| {});
        for (v, (s, rs)) in variants.iter().zip(e.summaries.iter().zip(&e.results)) {
            let (a, b) = rs
                .iter()
                .zip(&shortest)
                .filter(|(r, _)| r.success)
                .fold((0.0, 0.0), |(a, b), (r, l)| (a + r.path_length_m, b + l));
            println!(
                "{:<7} {:<60} success {:>6.1}%  fixed {:>3} moving {:>3} timeout {:>3}  length/shortest {:.3}  clearance {:.2} m  dec {:.2} us p99 {:.2}  route p99 {:.2} ms",
                family.name(),
                v,
                100.0 * s.success_rate,
                s.collisions_fixed,
                s.collisions_moving,
                s.timeouts,
                a / b,
                s.mean_min_clearance_m,
                s.mean_decision_us,
                s.p99_decision_us,
                s.p99_route_ms
            );
        }
    }
}
