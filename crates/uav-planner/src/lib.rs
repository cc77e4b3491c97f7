//! 3-D real-time UAV path planning after chapter 3 of the thesis: the world (bounds, a UAV
//! sphere, fixed and moving obstacles as parry3d shapes, swept-sphere collision checks),
//! the sensor-grid state of section 3.1.2, the Q-learning planner of section 3.1 (reward
//! 3.1) and the pedestrian planner of section 3.2 (rewards 3.10-3.15, three training
//! phases), both flown as Algorithms 1 and 2 with the summed rows of eq. 3.17, and two
//! baselines: A* with full knowledge of the fixed obstacles and an artificial potential
//! field. Beyond the thesis: a guided planner ([`guided`]) that pairs a global route over
//! the fixed obstacles with the pedestrian table as its local layer, and families of seeded
//! worlds ([`family`]) to judge them all on worlds they were not tuned on.
//!
//! # Units and frame
//!
//! SI units, `f64` throughout. Forward is +x, left +y, up +z. The UAV moves on the lattice
//! of its 26 actions (Figs. 3.4-3.6): one step of `uav_speed * dt` along each non-zero
//! axis of the action.
//!
//! A flight reaches the goal when the goal lies in the UAV's own sensor cube (within a
//! sixth of the detection range on every axis, 1.67 m with the 10 m sensor): section 3.1.2
//! makes the destination cube one of the 342 cubes around the UAV's own, so the state has
//! nothing to say once the goal is inside it. Every planner, A* included, stops there.
//!
//! # Readings of the thesis
//!
//! Where the thesis is silent or its formulas are misprinted, the choices are documented
//! where they are made; in short:
//!
//! - state: an obstacle whose nearest point falls in the UAV's own cube is put in the
//!   neighbouring cube towards that point ([`sensor`]);
//! - training: each detected obstacle's state learns from that obstacle's share of the
//!   reward, matching the sum of rows of eq. 3.17 ([`training`]); a new obstacle state
//!   starts from the obstacle-free row of the same destination cube rather than from zero;
//!   discount 0.5 and learning rate 0.5 (none printed);
//! - eq. 3.1: a negative `beta2` (so the term rewards moving away from obstacles), plus a
//!   collision penalty and a goal bonus ([`reward::BasicRewardConfig`]);
//! - eqs. 3.12-3.13: the distances are clearances after the move and after one or two more
//!   moves of the same kind, clamped at 0.1 m; the activation range is the close zone
//!   ([`reward::PedestrianRewardConfig`]);
//! - eq. 3.16 misses `- Q(s, a)` and the learning-rate bracket: the standard rule is used,
//!   eq. 3.5's overwrite rule is selectable ([`training::TrainConfig::rule`]);
//! - the bounds are a geofence every planner knows: moves that would leave them are never
//!   chosen, and they are not part of the state;
//! - Algorithms 1 and 2 say "the action with the largest Q_total" and no more; flown so,
//!   the greedy policy loops in front of obstacles. The default decision breaks ties
//!   towards the goal, penalises moves back onto positions already flown, and masks moves
//!   that would touch an obstacle in sensor range ([`qplanner::DecisionConfig`]); the
//!   printed decision stays selectable (`pedestrian-thesis`, `qlearning-thesis`).
//!
//! # Scenario files
//!
//! A scenario is one JSON object:
//!
//! ```json
//! {"bounds": {"min": [0,0,0], "max": [100,100,50]}, "start": [5,5,10], "goal": [95,90,30],
//!  "uav_radius": 0.5,
//!  "obstacles": [
//!    {"type": "box", "center": [50,50,25], "half_extents": [5,5,25]},
//!    {"type": "sphere", "center": [30,60,20], "radius": 3},
//!    {"type": "cylinder", "center": [70,20,25], "radius": 2, "half_height": 25},
//!    {"type": "sphere", "center": [40,40,15], "radius": 2, "velocity": [1.5,0,0]}]}
//! ```
//!
//! | key | type | meaning |
//! |---|---|---|
//! | `bounds.min`, `bounds.max` | `[x, y, z]`, m | the box the UAV must stay in; `max > min` on every axis, coordinates within 1e6 |
//! | `start`, `goal` | `[x, y, z]`, m | the UAV sphere must fit inside the bounds at both; the start must clear every obstacle, the goal every fixed one |
//! | `uav_radius` | number > 0, m | the UAV sphere |
//! | `obstacles[i].type` | `"box"`, `"sphere"` or `"cylinder"` | |
//! | `obstacles[i].center` | `[x, y, z]`, m | the centre at time 0 |
//! | `obstacles[i].half_extents` | `[x, y, z]`, each > 0, m | boxes: axis-aligned half sizes |
//! | `obstacles[i].radius` | number > 0, m | spheres and cylinders |
//! | `obstacles[i].half_height` | number > 0, m | cylinders, whose axis is vertical |
//! | `obstacles[i].velocity` | `[x, y, z]`, m/s, optional | spheres only: a constant velocity, reflected off the bounds' faces |
//! | `dt` | number in (0, 3600], s, optional | step duration, default 0.5 |
//! | `uav_speed` | number in (0, 1000], m/s, optional | speed per axis, default 2 (1 m steps); the A* lattice of the bounds over `uav_speed * dt` may have at most 2^24 nodes |
//! | `detection_range` | number in (0, 1000], m, optional | sensor range, default 10 (the thesis's) |
//! | `max_steps` | integer >= 1, optional | steps before a timeout, default 600 |
//!
//! The goal must not be reached at the start (within `detection_range / 6` on every axis).
//! Unknown keys are rejected. Every error ([`PlannerError::Scenario`]) carries the JSON
//! path of the offending field, e.g. `obstacles[2].radius` or `goal`.
//!
//! # Entry points
//!
//! - [`Scenario::from_json_file`], [`builtin()`], [`random()`], [`family_scenario`],
//!   [`scenario_from_spec`] (`builtin:N`, `random:SEED`, `random:FAMILY:SEED` or a path);
//! - [`train()`] / [`train_with`] -> [`TrainedPlanner`], with [`TrainedPlanner::save`]
//!   (compact table and its size in bytes, training curves) and [`TrainedPlanner::load`];
//! - [`fly`] -> [`FlightResult`] (its [`FlightResult::to_json`] and CSV path);
//! - [`make_planner`], [`evaluate()`], [`evaluate::evaluate_parallel`] (the failure
//!   analysis and planning times of [`PlannerSummary`]), [`evaluate_with_baselines`],
//!   [`table_3_3`].
#![deny(missing_docs)]

pub mod actions;
pub mod apf;
pub mod astar;
pub mod builtin;
pub mod error;
pub mod evaluate;
pub mod family;
pub mod flight;
pub mod guided;
pub mod obstacle;
pub mod qplanner;
pub mod random;
pub mod reward;
pub mod scenario;
pub mod sensor;
pub mod shield;
pub mod table;
pub mod trained;
pub mod training;
pub mod visits;
pub mod world;

/// The vector type: parry3d's `f64` vector (glam's `DVec3`).
pub use parry3d_f64::math::Vector as Vec3;

pub use apf::{Apf, ApfConfig};
pub use astar::{AStar, Replan};
pub use builtin::{N_BUILTIN, builtin};
pub use error::{PlannerError, Result};
pub use evaluate::{
    Evaluation, PLANNER_NAMES, PlannerKind, PlannerSummary, Table33Row, evaluate, evaluate_parallel,
    evaluate_with_baselines, family_scenarios, make_planner, random_scenarios, scenario_from_spec, table_3_3,
};
pub use family::{FAMILY_NAMES, Family, FamilyConfig, family_draw, family_scenario};
pub use flight::{CollisionKind, FlightResult, Planner, fly};
pub use guided::{Guided, GuidedConfig};
pub use obstacle::{Obstacle, ObstacleShape};
pub use qplanner::{DecisionConfig, QPlanner};
pub use random::{RandomScenarioConfig, random};
pub use reward::{BasicRewardConfig, PedestrianRewardConfig, RewardKind};
pub use scenario::{ObstacleSpec, Scenario};
pub use sensor::SensorGrid;
pub use table::{IndexedTable, PolicyTable};
pub use trained::{SavedPolicy, TrainedPlanner, TrainingCurves};
pub use training::{Phase, PhaseKind, TrainConfig, TrainProgress, train, train_with};
pub use world::{Bounds, Sweep, World};
