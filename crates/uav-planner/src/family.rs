//! Scenario families: seeded worlds of a stated difficulty, for judging planners on worlds
//! they were not tuned on.
//!
//! Every family uses the thesis's 100 x 100 x 50 m area, a 0.5 m UAV sphere and the
//! default flight settings (0.5 s steps, 2 m/s per axis, a 10 m sensor, 600 steps). Start
//! and goal lie on opposite sides: one of the four vertical faces is drawn, the start lies
//! 5-10 m inside it, the goal 5-10 m inside the opposite face, so they are at least 80 m
//! apart; the other horizontal coordinate is uniform 5-95 m and the height 5-45 m.
//!
//! | family | fixed obstacles | moving spheres | shapes |
//! |---|---|---|---|
//! | `sparse` | 10-14 | 4 in half the worlds, else none | boxes, vertical cylinders, floating spheres of a few metres |
//! | `dense` | 27-33 | 8 | as `sparse` |
//! | `city` | 36-44 | 10 | mostly boxes and cylinders standing on the ground, half of them up to the ceiling; a few spheres |
//! | `legacy` | 10 | 6 | the generator of [`crate::random()`] with its defaults (start and goal 60 m apart, anywhere) |
//!
//! Fixed obstacles keep 3 m of clearance from the UAV at the start and the goal. Moving
//! spheres have radii of 1-2.5 m and speeds of 0.5-2 m/s in a uniform random direction,
//! start at least 15 m from the start (beyond the 10 m sensor), reflect off the bounds and
//! pass through fixed obstacles. A world of `sparse`, `dense` or `city` always has a route
//! from start to goal around its fixed obstacles: when A* over the fixed obstacles finds
//! none, the fixed obstacles are drawn again from the same stream (so "the planner could
//! not have arrived" is never the reason for a failure in a fixed world).
//!
//! The worlds of family `F` and seed `s` come from a ChaCha8 stream seeded with `s` on the
//! stream number of `F`, so `random:dense:3` and `random:city:3` are unrelated worlds and
//! the same name always gives the same world.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{PlannerError, Result};
use crate::random::{RandomScenarioConfig, moving_sphere, random, uniform};
use crate::scenario::{ObstacleSpec, Scenario};
use crate::{Bounds, ObstacleShape, Vec3};

/// A family of random worlds (see the module docs for what each holds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// The original generator ([`crate::random()`] with its defaults).
    Legacy,
    /// About 12 fixed obstacles; half the worlds with 4 moving spheres.
    Sparse,
    /// About 30 fixed obstacles and 8 moving spheres.
    Dense,
    /// About 40 fixed obstacles, tall boxes and cylinders up to the ceiling, 10 moving spheres.
    City,
}

/// The family names, for messages.
pub const FAMILY_NAMES: &str = "legacy, sparse, dense, city";

impl Family {
    /// Every family, in order of difficulty.
    pub const ALL: [Family; 4] = [Family::Legacy, Family::Sparse, Family::Dense, Family::City];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Legacy => "legacy",
            Self::Sparse => "sparse",
            Self::Dense => "dense",
            Self::City => "city",
        }
    }

    /// How its worlds are drawn (`None` for `legacy`, which keeps its own generator).
    pub fn config(self) -> Option<FamilyConfig> {
        let base = FamilyConfig {
            fixed: [10, 14],
            moving: 4,
            moving_probability: 0.5,
            box_half_extent: [1.5, 4.0],
            half_height: [3.0, 15.0],
            ceiling_fraction: 0.0,
            sphere_radius: [1.5, 4.0],
            cylinder_radius: [1.0, 3.0],
            shape_weights: [1.0, 1.0, 1.0],
            moving_radius: [1.0, 2.5],
            moving_speed: [0.5, 2.0],
        };
        match self {
            Self::Legacy => None,
            Self::Sparse => Some(base),
            Self::Dense => Some(FamilyConfig { fixed: [27, 33], moving: 8, moving_probability: 1.0, ..base }),
            Self::City => Some(FamilyConfig {
                fixed: [36, 44],
                moving: 10,
                moving_probability: 1.0,
                box_half_extent: [2.0, 6.0],
                half_height: [5.0, 20.0],
                ceiling_fraction: 0.5,
                shape_weights: [0.5, 0.35, 0.15],
                ..base
            }),
        }
    }
}

impl std::fmt::Display for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Family {
    type Err = PlannerError;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL.into_iter().find(|f| f.name() == s).ok_or_else(|| PlannerError::InvalidConfig {
            key: "family".into(),
            value: s.into(),
            accepted: FAMILY_NAMES.into(),
        })
    }
}

/// How a family's worlds are drawn. Sizes in metres, speeds in m/s; ranges `[low, high]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FamilyConfig {
    /// Fixed obstacles per world, uniform in this inclusive range.
    pub fixed: [u32; 2],
    /// Moving spheres in a world that has them.
    pub moving: u32,
    /// The probability that a world has moving spheres.
    pub moving_probability: f64,
    /// Box half extents along x and y.
    pub box_half_extent: [f64; 2],
    /// Half heights of boxes and cylinders (they stand on the ground).
    pub half_height: [f64; 2],
    /// The fraction of boxes and cylinders that reach the ceiling.
    pub ceiling_fraction: f64,
    /// Fixed sphere radii (floating anywhere in the height).
    pub sphere_radius: [f64; 2],
    /// Cylinder radii.
    pub cylinder_radius: [f64; 2],
    /// Relative weights of boxes, cylinders and spheres among the fixed obstacles.
    pub shape_weights: [f64; 3],
    /// Moving sphere radii.
    pub moving_radius: [f64; 2],
    /// Moving sphere speeds.
    pub moving_speed: [f64; 2],
}

/// Clearance of the UAV surface from fixed obstacles at the start and the goal, m.
const FIXED_CLEARANCE: f64 = 3.0;
/// Moving spheres start this far from the start (surface to UAV centre), m.
const MOVING_CLEARANCE: f64 = 15.0;
/// The UAV sphere's radius, m.
const UAV_RADIUS: f64 = 0.5;
/// How often the fixed obstacles are drawn again when they leave no route.
const REDRAWS: usize = 50;

/// The world of `family` and `seed`, with a route around its fixed obstacles guaranteed
/// (see the module docs).
pub fn family_scenario(family: Family, seed: u64) -> Scenario {
    let Some(cfg) = family.config() else { return random(seed, &RandomScenarioConfig::default()) };
    let mut rng = stream(family, seed);
    let mut s = draw(&cfg, &mut rng);
    for _ in 0..REDRAWS {
        if crate::astar::static_route(&s, 0.0).is_some() {
            break;
        }
        s.obstacles.retain(ObstacleSpec::is_moving);
        let moving = std::mem::take(&mut s.obstacles);
        s.obstacles = fixed_obstacles(&cfg, &mut rng, s.bounds, s.start, s.goal);
        s.obstacles.extend(moving);
    }
    s
}

/// A world of `family` drawn from `rng` without the route check: for training, which
/// draws tens of thousands of them and only needs their variety.
pub fn family_draw(family: Family, rng: &mut ChaCha8Rng) -> Scenario {
    match family.config() {
        Some(cfg) => draw(&cfg, rng),
        None => random(rng.random(), &RandomScenarioConfig::default()),
    }
}

fn stream(family: Family, seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1 + family as u64);
    rng
}

fn draw(cfg: &FamilyConfig, rng: &mut ChaCha8Rng) -> Scenario {
    let b = Bounds::default();
    let (start, goal) = start_and_goal(rng, b);
    let mut obstacles = fixed_obstacles(cfg, rng, b, start, goal);
    if rng.random::<f64>() < cfg.moving_probability {
        for _ in 0..cfg.moving {
            if let Some(o) = moving_sphere(rng, b, start, cfg.moving_radius, cfg.moving_speed, MOVING_CLEARANCE) {
                obstacles.push(o);
            }
        }
    }
    Scenario::new(b, start, goal, UAV_RADIUS, obstacles)
}

fn start_and_goal(rng: &mut ChaCha8Rng, b: Bounds) -> (Vec3, Vec3) {
    let axis = rng.random_range(0..2usize);
    let flip = rng.random::<bool>();
    let mut start = Vec3::ZERO;
    let mut goal = Vec3::ZERO;
    let near = uniform(rng, [5.0, 10.0]);
    let far = uniform(rng, [5.0, 10.0]);
    start[axis] = b.min[axis] + near;
    goal[axis] = b.max[axis] - far;
    let other = 1 - axis;
    start[other] = uniform(rng, [b.min[other] + 5.0, b.max[other] - 5.0]);
    goal[other] = uniform(rng, [b.min[other] + 5.0, b.max[other] - 5.0]);
    start.z = uniform(rng, [b.min.z + 5.0, b.max.z - 5.0]);
    goal.z = uniform(rng, [b.min.z + 5.0, b.max.z - 5.0]);
    if flip { (goal, start) } else { (start, goal) }
}

fn fixed_obstacles(cfg: &FamilyConfig, rng: &mut ChaCha8Rng, b: Bounds, start: Vec3, goal: Vec3) -> Vec<ObstacleSpec> {
    let n = rng.random_range(cfg.fixed[0]..=cfg.fixed[1]);
    let total: f64 = cfg.shape_weights.iter().sum();
    let mut out = Vec::with_capacity(n as usize);
    for _ in 0..n {
        // Up to 100 draws for a place clear of the start and the goal, then left out.
        for _ in 0..100 {
            let pick = rng.random::<f64>() * total;
            let (x, y) = (uniform(rng, [b.min.x, b.max.x]), uniform(rng, [b.min.y, b.max.y]));
            let tall = |rng: &mut ChaCha8Rng| {
                if rng.random::<f64>() < cfg.ceiling_fraction {
                    b.size().z / 2.0
                } else {
                    uniform(rng, cfg.half_height).min(b.size().z / 2.0)
                }
            };
            let (shape, center) = if pick < cfg.shape_weights[0] {
                let hz = tall(rng);
                let (hx, hy) = (uniform(rng, cfg.box_half_extent), uniform(rng, cfg.box_half_extent));
                (ObstacleShape::Box { half_extents: [hx, hy, hz] }, Vec3::new(x, y, b.min.z + hz))
            } else if pick < cfg.shape_weights[0] + cfg.shape_weights[1] {
                let hz = tall(rng);
                let r = uniform(rng, cfg.cylinder_radius);
                (ObstacleShape::Cylinder { radius: r, half_height: hz }, Vec3::new(x, y, b.min.z + hz))
            } else {
                let r = uniform(rng, cfg.sphere_radius);
                let z = uniform(rng, [b.min.z + r, b.max.z - r]);
                (ObstacleShape::Sphere { radius: r }, Vec3::new(x, y, z))
            };
            let spec = ObstacleSpec { shape, center, velocity: None };
            let o = spec.build();
            let keep = UAV_RADIUS + FIXED_CLEARANCE;
            if o.distance(start) > keep && o.distance(goal) > keep {
                out.push(spec);
                break;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn family_worlds_follow_their_description() {
        for family in [Family::Sparse, Family::Dense, Family::City] {
            let cfg = family.config().unwrap();
            let mut with_moving = 0;
            for seed in 0..40 {
                let s = family_scenario(family, seed);
                assert_eq!(s, family_scenario(family, seed), "{family} {seed} is not deterministic");
                s.validate().unwrap();
                assert!((s.goal - s.start).length() >= 80.0, "{family} {seed}");
                let moving = s.obstacles.iter().filter(|o| o.is_moving()).count() as u32;
                let fixed = s.obstacles.len() as u32 - moving;
                assert!(fixed <= cfg.fixed[1] && fixed + 3 >= cfg.fixed[0], "{family} {seed}: {fixed} fixed");
                assert!(moving == 0 || moving == cfg.moving, "{family} {seed}: {moving} moving");
                with_moving += usize::from(moving > 0);
                for o in s.obstacles.iter().filter(|o| o.is_moving()) {
                    let v = o.velocity.unwrap().length();
                    assert!((0.5..=2.0).contains(&v), "{v}");
                }
                assert!(crate::astar::static_route(&s, 0.0).is_some(), "{family} {seed} has no route");
            }
            match family {
                Family::Sparse => assert!((10..=30).contains(&with_moving), "{with_moving} of 40"),
                _ => assert_eq!(with_moving, 40),
            }
        }
        // City worlds have obstacles up to the ceiling.
        let tall = (0..20)
            .flat_map(|seed| family_scenario(Family::City, seed).obstacles)
            .filter(|o| match o.shape {
                ObstacleShape::Box { half_extents } => half_extents[2] == 25.0,
                ObstacleShape::Cylinder { half_height, .. } => half_height == 25.0,
                ObstacleShape::Sphere { .. } => false,
            })
            .count();
        assert!(tall > 100, "{tall}");
        // The families draw unrelated worlds from the same seed.
        assert_ne!(family_scenario(Family::Dense, 3).start, family_scenario(Family::City, 3).start);
        assert_eq!(family_scenario(Family::Legacy, 5), random(5, &RandomScenarioConfig::default()));
    }

    #[test]
    fn family_names_parse_and_bad_ones_name_the_accepted() {
        for f in Family::ALL {
            assert_eq!(f.name().parse::<Family>().unwrap(), f);
        }
        let e = "town".parse::<Family>().unwrap_err().to_string();
        assert!(e.contains("town") && e.contains("sparse, dense, city"), "{e}");
    }
}
