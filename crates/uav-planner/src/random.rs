//! Seeded random scenarios: start, goal, fixed obstacles and moving spheres drawn from one
//! ChaCha8 stream, so a seed always gives the same scenario.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::scenario::{ObstacleSpec, Scenario};
use crate::{Bounds, ObstacleShape, Vec3};

/// How random scenarios are drawn. Sizes in metres, speeds in m/s; ranges are `[low, high]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomScenarioConfig {
    /// The bounds. Default 100 x 100 x 50 m (the thesis's test area).
    pub bounds: Bounds,
    /// Fixed obstacles per scenario (their density over the bounds). Default 10.
    pub fixed: u32,
    /// Moving spheres per scenario. Default 6.
    pub moving: u32,
    /// UAV radius, m. Default 0.5.
    pub uav_radius: f64,
    /// Smallest start-goal distance, m. Default 60 (paths cross a good part of the area).
    pub min_start_goal_distance: f64,
    /// Start and goal keep at least this far from the bounds' faces, m. Default 5.
    pub margin: f64,
    /// Start and goal keep at least this clearance from fixed obstacles, m. Default 3.
    pub fixed_clearance: f64,
    /// Moving spheres start at least this far from the start, m. Default 15 (beyond the
    /// sensor's 10 m, so no flight begins with a sphere about to hit it).
    pub moving_clearance: f64,
    /// Box half extents along x and y, m. Default [2, 6].
    pub box_half_extent: [f64; 2],
    /// Box and cylinder half heights, m; both stand on the ground. Default [5, 25]
    /// (up to the full 50 m height).
    pub half_height: [f64; 2],
    /// Fixed sphere radii, m. Default [2, 5].
    pub sphere_radius: [f64; 2],
    /// Cylinder radii, m. Default [1, 3].
    pub cylinder_radius: [f64; 2],
    /// Moving sphere radii, m. Default [1, 2.5].
    pub moving_radius: [f64; 2],
    /// Moving sphere speeds, m/s. Default [0.5, 1.5] (the UAV flies 2 m/s per axis).
    pub moving_speed: [f64; 2],
}

impl Default for RandomScenarioConfig {
    fn default() -> Self {
        Self {
            bounds: Bounds::default(),
            fixed: 10,
            moving: 6,
            uav_radius: 0.5,
            min_start_goal_distance: 60.0,
            margin: 5.0,
            fixed_clearance: 3.0,
            moving_clearance: 15.0,
            box_half_extent: [2.0, 6.0],
            half_height: [5.0, 25.0],
            sphere_radius: [2.0, 5.0],
            cylinder_radius: [1.0, 3.0],
            moving_radius: [1.0, 2.5],
            moving_speed: [0.5, 1.5],
        }
    }
}

pub(crate) fn uniform(rng: &mut ChaCha8Rng, r: [f64; 2]) -> f64 {
    if r[1] > r[0] { rng.random_range(r[0]..r[1]) } else { r[0] }
}

fn point(rng: &mut ChaCha8Rng, lo: Vec3, hi: Vec3) -> Vec3 {
    Vec3::new(uniform(rng, [lo.x, hi.x]), uniform(rng, [lo.y, hi.y]), uniform(rng, [lo.z, hi.z]))
}

/// The random scenario of `seed`.
///
/// Start and goal are uniform in the bounds less `margin`, redrawn until they are
/// `min_start_goal_distance` apart. Fixed obstacles are boxes, cylinders (standing on the
/// ground) and floating spheres in equal proportions, uniform in the bounds; one that would
/// come within `fixed_clearance` of the start or goal is redrawn (up to 100 times, then
/// left out). Moving spheres start uniform in the bounds, `moving_clearance` from the
/// start, with a uniform random direction. Moving spheres pass through fixed obstacles
/// (they only reflect off the bounds).
pub fn random(seed: u64, cfg: &RandomScenarioConfig) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let b = cfg.bounds;
    let m = Vec3::splat(cfg.margin.max(cfg.uav_radius));
    let (mut start, mut goal) = (b.min + m, b.max - m);
    for _ in 0..1000 {
        start = point(&mut rng, b.min + m, b.max - m);
        goal = point(&mut rng, b.min + m, b.max - m);
        if (goal - start).length() >= cfg.min_start_goal_distance {
            break;
        }
    }
    let mut obstacles = Vec::new();
    for i in 0..cfg.fixed {
        for _ in 0..100 {
            let (shape, center) = match i % 3 {
                0 => {
                    let hz = uniform(&mut rng, cfg.half_height).min(b.size().z / 2.0);
                    let (hx, hy) = (uniform(&mut rng, cfg.box_half_extent), uniform(&mut rng, cfg.box_half_extent));
                    let c = point(&mut rng, b.min, b.max);
                    (ObstacleShape::Box { half_extents: [hx, hy, hz] }, Vec3::new(c.x, c.y, b.min.z + hz))
                }
                1 => {
                    let hz = uniform(&mut rng, cfg.half_height).min(b.size().z / 2.0);
                    let r = uniform(&mut rng, cfg.cylinder_radius);
                    let c = point(&mut rng, b.min, b.max);
                    (ObstacleShape::Cylinder { radius: r, half_height: hz }, Vec3::new(c.x, c.y, b.min.z + hz))
                }
                _ => {
                    let r = uniform(&mut rng, cfg.sphere_radius);
                    (ObstacleShape::Sphere { radius: r }, point(&mut rng, b.min, b.max))
                }
            };
            let spec = ObstacleSpec { shape, center, velocity: None };
            let o = spec.build();
            let keep = cfg.uav_radius + cfg.fixed_clearance;
            if o.distance(start) > keep && o.distance(goal) > keep {
                obstacles.push(spec);
                break;
            }
        }
    }
    for _ in 0..cfg.moving {
        if let Some(o) = moving_sphere(&mut rng, b, start, cfg.moving_radius, cfg.moving_speed, cfg.moving_clearance) {
            obstacles.push(o);
        }
    }
    Scenario::new(b, start, goal, cfg.uav_radius, obstacles)
}

/// A moving sphere of radius and speed uniform in their ranges, its centre uniform inside
/// `b` and more than `clearance` (surface to point) from `start`, its direction uniform;
/// up to 100 draws, else `None`.
pub(crate) fn moving_sphere(
    rng: &mut ChaCha8Rng,
    b: Bounds,
    start: Vec3,
    radius: [f64; 2],
    speed: [f64; 2],
    clearance: f64,
) -> Option<ObstacleSpec> {
    for _ in 0..100 {
        let r = uniform(rng, radius);
        let c = point(rng, b.min + Vec3::splat(r), b.max - Vec3::splat(r));
        // A uniform direction: a normal draw would need rand_distr; rejection from the
        // cube is exact and cheap.
        let mut dir = Vec3::ZERO;
        while !(0.01..=1.0).contains(&dir.length_squared()) {
            dir = point(rng, Vec3::splat(-1.0), Vec3::splat(1.0));
        }
        let v = dir.normalize() * uniform(rng, speed);
        if (c - start).length() - r > clearance {
            return Some(ObstacleSpec { shape: ObstacleShape::Sphere { radius: r }, center: c, velocity: Some(v) });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_scenarios_are_deterministic_per_seed_and_valid() {
        let cfg = RandomScenarioConfig::default();
        let a = random(7, &cfg);
        assert_eq!(a, random(7, &cfg));
        assert_ne!(a, random(8, &cfg));
        for seed in 0..50 {
            let s = random(seed, &cfg);
            s.validate().unwrap();
            assert!((s.goal - s.start).length() >= 60.0);
            assert_eq!(s.obstacles.iter().filter(|o| o.is_moving()).count(), 6);
            assert_eq!(s.obstacles.len(), 16, "seed {seed}");
        }
        let none = RandomScenarioConfig { fixed: 0, moving: 0, ..cfg };
        assert!(random(3, &none).obstacles.is_empty());
    }
}
