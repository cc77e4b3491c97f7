//! End-to-end checks of the planners with small training budgets.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uav_planner::actions::N_ACTIONS;
use uav_planner::flight::in_bounds_mask;
use uav_planner::*;

/// Uniformly random moves inside the bounds, the floor a learned planner must beat.
struct RandomPlanner(ChaCha8Rng);

impl Planner for RandomPlanner {
    fn name(&self) -> &str {
        "random"
    }

    fn decide(&mut self, s: &Scenario, w: &World, pos: Vec3) -> usize {
        let mask = in_bounds_mask(w, pos, s.step_length());
        loop {
            let a = self.0.random_range(0..N_ACTIONS);
            if mask[a] {
                return a;
            }
        }
    }
}

fn small(reward: RewardKind, episodes: u64) -> TrainConfig {
    TrainConfig::for_reward(reward).with_episodes(episodes)
}

#[test]
fn a_short_trained_planner_beats_a_random_policy() {
    let trained = train_with(&small(RewardKind::Pedestrian, 3000), 3, &mut |_| {});
    let scenarios = random_scenarios(40, 500, &RandomScenarioConfig::default());
    let mut planners: Vec<Box<dyn Planner>> =
        vec![Box::new(trained.planner()), Box::new(RandomPlanner(ChaCha8Rng::seed_from_u64(1)))];
    let e = evaluate(&mut planners, &scenarios);
    let (learned, random) = (&e.summaries[0], &e.summaries[1]);
    assert!(learned.success_rate >= 0.6, "{learned:?}");
    assert!(random.success_rate <= 0.05, "{random:?}");
    // Training got better: the last 1000 mixed episodes miss less than the first 1000 fixed.
    let w = trained.curves.windows(1000);
    assert!(w.last().unwrap().miss_rate() < w[0].miss_rate(), "{w:?}");
    assert_eq!(trained.curves.records.len(), 9000);
}

#[test]
fn training_is_deterministic_and_the_table_round_trips_through_a_file() {
    let cfg = small(RewardKind::Basic, 300);
    let a = train_with(&cfg, 11, &mut |_| {});
    let b = train_with(&cfg, 11, &mut |_| {});
    let c = train_with(&cfg, 12, &mut |_| {});
    assert_eq!(a.to_bytes(), b.to_bytes());
    assert_ne!(a.to_bytes(), c.to_bytes());
    let dir = std::env::temp_dir().join(format!("uav-planner-test-{}", std::process::id()));
    let saved = a.save(&dir).unwrap();
    assert_eq!(saved.table_bytes, std::fs::metadata(&saved.table_path).unwrap().len());
    let loaded = TrainedPlanner::load(&dir).unwrap();
    assert_eq!(loaded.reward, RewardKind::Basic);
    assert_eq!(loaded.config, cfg);
    assert_eq!(*loaded.table, *a.table);
    let s = builtin(1).unwrap();
    let (x, y) = (fly(&s, &mut a.planner()), fly(&s, &mut loaded.planner()));
    assert_eq!((x.path, x.success), (y.path, y.success));
    let csv = std::fs::read_to_string(&saved.curves_path).unwrap();
    assert!(csv.starts_with("phase,episodes_end,"));
    assert_eq!(csv.lines().count(), 1 + 3);
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(TrainedPlanner::from_bytes(b"not a table", "x").unwrap_err().is_input_error());
}

#[test]
fn the_command_line_helpers_build_scenarios_and_planners() {
    let cfg = RandomScenarioConfig::default();
    assert_eq!(scenario_from_spec("builtin:2", &cfg).unwrap(), builtin(2).unwrap());
    assert_eq!(scenario_from_spec("random:9", &cfg).unwrap(), random(9, &cfg));
    assert!(scenario_from_spec("builtin:x", &cfg).unwrap_err().is_input_error());
    let e = scenario_from_spec("/nonexistent/scenario.json", &cfg).unwrap_err();
    assert!(!e.is_input_error() || e.json_path().is_none());
    assert!(make_planner(PlannerKind::Pedestrian, None).is_err());
    let basic = train_with(&small(RewardKind::Basic, 100), 1, &mut |_| {});
    assert!(make_planner(PlannerKind::Pedestrian, Some(&basic)).is_err());
    let mut p = make_planner(PlannerKind::Qlearning, Some(&basic)).unwrap();
    assert_eq!(p.name(), "qlearning");
    let r = fly(&builtin(1).unwrap(), p.as_mut());
    let j = r.to_json();
    for k in ["success", "collided", "timed_out", "path_length_m", "min_clearance_m", "steps", "mean_decision_us"] {
        assert!(j.get(k).is_some(), "{k}");
    }
    assert_eq!(r.path_csv(0.5).lines().count(), r.path.len() + 1);
    assert_eq!("astar".parse::<PlannerKind>().unwrap(), PlannerKind::Astar);
    assert!("dijkstra".parse::<PlannerKind>().is_err());
}

#[test]
fn baselines_reach_the_goal_on_the_builtin_scenarios() {
    for n in 1..=N_BUILTIN {
        let s = builtin(n).unwrap();
        let a = fly(&s, &mut AStar::default());
        assert!(a.success, "A* on scenario {n}: {a:?}");
        // A* never beats the straight line, and stays within 25 % of it here.
        let straight = (s.goal - s.start).length() - s.goal_tolerance() * 3f64.sqrt();
        assert!(a.path_length_m >= straight && a.path_length_m < 1.25 * straight, "{}", a.path_length_m);
        assert!(a.min_clearance_m > 0.0);
    }
}

#[test]
fn the_guided_planner_and_the_robust_decision_arrive_where_the_printed_decision_loops() {
    // A short training, then unseen city worlds: the decision as printed loops in front of
    // tall obstacles; the loop penalty, tie-break and shield, and the guided planner's
    // route, get through. The figures of the full training are in the README.
    let trained = train_with(&small(RewardKind::Pedestrian, 3000), 3, &mut |_| {});
    let scenarios = evaluate::family_scenarios(Family::City, 24, 900);
    let mut planners: Vec<Box<dyn Planner>> =
        [PlannerKind::PedestrianThesis, PlannerKind::Pedestrian, PlannerKind::Guided]
            .into_iter()
            .map(|k| make_planner(k, Some(&trained)).unwrap())
            .collect();
    let e = evaluate(&mut planners, &scenarios);
    let [thesis, robust, guided] = &e.summaries[..] else { unreachable!() };
    assert_eq!(thesis.planner, "pedestrian-thesis");
    assert!(thesis.timeouts_looping >= 3, "{thesis:?}");
    assert!(robust.success_rate > thesis.success_rate + 0.1, "{robust:?} vs {thesis:?}");
    assert_eq!(robust.collisions_fixed, 0, "{robust:?}");
    assert_eq!(guided.successes, 24, "{guided:?}");
    assert_eq!(guided.collisions_fixed + guided.collisions_moving, 0);
    // One route per flight at least, each timed.
    assert!(guided.routes >= 24 && guided.p99_route_ms.is_finite(), "{guided:?}");
    assert!(robust.routes == 0 && robust.p99_route_ms.is_nan());
    assert!(guided.p99_decision_us >= guided.mean_decision_us * 0.5);
}

#[test]
fn a_parallel_evaluation_flies_the_same_flights_as_a_sequential_one() {
    let trained = train_with(&small(RewardKind::Pedestrian, 300), 5, &mut |_| {});
    let scenarios = evaluate::family_scenarios(Family::Dense, 7, 40);
    let kinds = [PlannerKind::Pedestrian, PlannerKind::Guided, PlannerKind::Apf];
    let mut planners: Vec<Box<dyn Planner>> = kinds.iter().map(|&k| make_planner(k, Some(&trained)).unwrap()).collect();
    let one = evaluate(&mut planners, &scenarios);
    let makers: Vec<Box<dyn Fn() -> Box<dyn Planner> + Sync>> = kinds
        .iter()
        .map(|&k| {
            let t = &trained;
            Box::new(move || make_planner(k, Some(t)).unwrap()) as Box<dyn Fn() -> Box<dyn Planner> + Sync>
        })
        .collect();
    let factories: Vec<evaluate::PlannerFactory<'_>> = makers.iter().map(|m| m.as_ref()).collect();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let two = evaluate::evaluate_parallel(&factories, &scenarios, 3, &|_| {
        done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    });
    assert_eq!(done.into_inner(), 21);
    for (a, b) in one.results.iter().flatten().zip(two.results.iter().flatten()) {
        assert_eq!(
            (a.success, a.collision, a.steps, a.revisits, a.path_length_m),
            (b.success, b.collision, b.steps, b.revisits, b.path_length_m)
        );
    }
    // The failure classes add up.
    for s in &two.summaries {
        assert_eq!(s.successes + s.collisions_fixed + s.collisions_moving + s.collisions_bounds + s.timeouts, 7);
    }
}

#[test]
fn family_specs_name_worlds_and_bad_ones_say_what_is_accepted() {
    let cfg = RandomScenarioConfig::default();
    assert_eq!(scenario_from_spec("random:city:4", &cfg).unwrap(), family_scenario(Family::City, 4));
    assert_eq!(scenario_from_spec("random:legacy:4", &cfg).unwrap(), random(4, &cfg));
    let e = scenario_from_spec("random:town:4", &cfg).unwrap_err();
    assert!(e.is_input_error() && e.to_string().contains("sparse, dense, city"), "{e}");
    assert!(scenario_from_spec("random:city:x", &cfg).unwrap_err().is_input_error());
    // The guided planner needs a table for its local layer.
    assert!(make_planner(PlannerKind::Guided, None).is_err());
}
