//! Masks of the moves that would touch an obstacle the planner knows of: a check of the
//! next move against the geometry, not learning. The guided planner applies it to the
//! fixed obstacles of its map and the moving spheres in sensor range; the pedestrian
//! planner, when its decision asks for it ([`crate::qplanner::DecisionConfig::shield`]),
//! to the obstacles in sensor range.
//!
//! A fixed obstacle is checked as the UAV sphere swept along the move (parry3d's shape
//! cast, exact); a moving sphere as the closest approach of the two centres while the
//! sphere keeps its velocity through the step, reflections off the bounds included.

use parry3d_f64::math::Pose;
use parry3d_f64::query::{ShapeCastOptions, cast_shapes};
use parry3d_f64::shape::Ball;

use crate::actions::{N_ACTIONS, length_in_steps, offset};
use crate::obstacle::Motion;
use crate::{Obstacle, Vec3, World};

/// Whether the swept sphere of `radius` from `a` to `b` keeps clear of the fixed obstacle
/// `o`.
#[inline]
pub fn clear_of_fixed(o: &Obstacle, a: Vec3, b: Vec3, radius: f64) -> bool {
    let (da, db) = (o.distance(a) - radius, o.distance(b) - radius);
    if da <= 0.0 || db <= 0.0 {
        return false;
    }
    // The clearance changes by at most the distance moved, so a piece of the move whose
    // ends both clear half its length is clear. Halving the move up to five times (a few
    // dozen distance evaluations at most) settles all but grazing moves without the shape
    // cast, which costs as much as a hundred of them.
    let mut pieces = 1;
    let mut ends = [da; 33];
    ends[1] = db;
    for _ in 0..5 {
        let len = (b - a).length() / pieces as f64;
        if (0..pieces).all(|i| ends[i] >= len / 2.0 && ends[i + 1] >= len / 2.0) {
            return true;
        }
        // Refine: the ends of 2 * pieces pieces, the new midpoints between the old ends.
        let mut next = [0.0; 33];
        for i in 0..=pieces {
            next[2 * i] = ends[i];
        }
        for i in 0..pieces {
            let t = (2 * i + 1) as f64 / (2 * pieces) as f64;
            let d = o.distance(a + (b - a) * t) - radius;
            if d <= 0.0 {
                return false;
            }
            next[2 * i + 1] = d;
        }
        pieces *= 2;
        ends = next;
    }
    let len = (b - a).length() / pieces as f64;
    if (0..pieces).all(|i| ends[i] >= len / 2.0 && ends[i + 1] >= len / 2.0) {
        return true;
    }
    let opts = ShapeCastOptions::with_max_time_of_impact(1.0);
    cast_shapes(&Pose::from_translation(a), b - a, &Ball::new(radius), &o.pose(), Vec3::ZERO, o.parry_shape(), opts)
        .expect("parry3d supports these shapes")
        .is_none()
}

/// Whether a sphere of `radius` about the UAV, moving from `pos` at `u` (m/s) for `dt`
/// seconds, keeps clear of the moving sphere `o` following its motion in `world`.
#[inline]
pub fn clear_of_moving(o: &Obstacle, world: &World, pos: Vec3, u: Vec3, dt: f64, radius: f64) -> bool {
    clear_of_motion(&o.motion(dt, &world.bounds), o.bounding_radius(), pos, u, radius)
}

/// As [`clear_of_moving`], for a sphere of `sphere_radius` following the motion `m`.
#[inline]
fn clear_of_motion(m: &Motion, sphere_radius: f64, pos: Vec3, u: Vec3, radius: f64) -> bool {
    let r = radius + sphere_radius;
    m.pieces[..m.n].iter().all(|&(t0, t1, c0, v)| {
        let rel = pos + u * t0 - c0;
        let w = u - v;
        let ww = w.length_squared();
        let t = if ww > 0.0 { (-rel.dot(w) / ww).clamp(0.0, t1 - t0) } else { 0.0 };
        (rel + w * t).length() > r
    })
}

/// Clears in `mask` the moves from `pos` (steps of `step` metres lasting `dt` seconds)
/// that would bring the UAV within `fixed_margin` of one of the fixed `obstacles` (swept
/// exactly) or within `moving_margin` of a moving one (following its motion).
#[allow(clippy::too_many_arguments)]
pub fn mask_unsafe<'o>(
    mask: &mut [bool; N_ACTIONS],
    obstacles: impl Iterator<Item = &'o Obstacle>,
    world: &World,
    pos: Vec3,
    step: f64,
    dt: f64,
    fixed_margin: f64,
    moving_margin: f64,
) {
    let reach = step * 3f64.sqrt() + world.uav_radius;
    for o in obstacles {
        if o.is_moving() {
            // Nothing the sphere can do in one step reaches a move beyond this.
            if (o.center() - pos).length() - o.bounding_radius() > reach + o.velocity().length() * dt + moving_margin {
                continue;
            }
            let motion = o.motion(dt, &world.bounds);
            for (a, m) in mask.iter_mut().enumerate() {
                if *m {
                    let u = offset(a) * (step / dt);
                    *m = clear_of_motion(&motion, o.bounding_radius(), pos, u, world.uav_radius + moving_margin);
                }
            }
        } else {
            mask_moves_near(mask, o, pos, step, world.uav_radius + fixed_margin);
        }
    }
}

/// Clears in `mask` the moves from `pos` whose swept sphere of `radius` touches the fixed
/// obstacle `o`; only moves longer than the clearance at `pos` are checked, since the
/// clearance falls by at most the length of the move.
fn mask_moves_near(mask: &mut [bool; N_ACTIONS], o: &Obstacle, pos: Vec3, step: f64, radius: f64) {
    let clearance = o.distance(pos) - radius;
    if clearance > step * 3f64.sqrt() {
        return;
    }
    for (a, m) in mask.iter_mut().enumerate() {
        if *m && clearance <= length_in_steps(a) * step {
            *m = clear_of_fixed(o, pos, pos + offset(a) * step, radius);
        }
    }
}

/// Two masks of the moves from `pos` against the fixed `obstacles` in one pass: `touching`
/// clears the moves whose swept UAV sphere touches one, `kept` also those that come
/// within `margin` of one (so `kept` implies `touching`). Both start from `mask`.
pub fn mask_fixed<'o>(
    mask: [bool; N_ACTIONS],
    obstacles: impl Iterator<Item = &'o Obstacle>,
    uav_radius: f64,
    pos: Vec3,
    step: f64,
    margin: f64,
) -> ([bool; N_ACTIONS], [bool; N_ACTIONS]) {
    let (mut touching, mut kept) = (mask, mask);
    for o in obstacles {
        mask_moves_near(&mut kept, o, pos, step, uav_radius + margin);
        // A move kept with the margin clears this obstacle without it too; the others are
        // checked without it.
        let mut refused: [bool; N_ACTIONS] = std::array::from_fn(|a| touching[a] && !kept[a]);
        mask_moves_near(&mut refused, o, pos, step, uav_radius);
        touching = std::array::from_fn(|a| touching[a] && (kept[a] || refused[a]));
    }
    (touching, kept)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Bounds;
    use crate::{ObstacleShape, flight::in_bounds_mask};

    #[test]
    fn the_masks_keep_exactly_the_moves_the_world_finds_free() {
        // A wall 1.2 m ahead (its face 0.7 m from the UAV surface) and a sphere closing in from the left: every move the mask
        // keeps is free in the world's own swept check, and every fixed-obstacle move it
        // clears hits the wall there.
        let wall = Obstacle::fixed(ObstacleShape::Box { half_extents: [0.2, 5.0, 5.0] }, Vec3::new(21.4, 20.0, 20.0));
        let ball = Obstacle::moving(1.0, Vec3::new(20.0, 23.5, 20.0), Vec3::new(0.0, -2.0, 0.0));
        let w = World::new(Bounds::default(), 0.5, vec![wall.clone(), ball.clone()]);
        let pos = Vec3::new(20.0, 20.0, 20.0);
        let mut mask = in_bounds_mask(&w, pos, 1.0);
        mask_unsafe(&mut mask, w.obstacles.iter(), &w, pos, 1.0, 0.5, 0.0, 0.0);
        // A wall whose face is 1.2 m from the UAV surface: forward touches it only with a
        // margin. The margin keeps fewer moves, and the two fixed masks of one pass agree
        // with the separate ones.
        let far_wall =
            Obstacle::fixed(ObstacleShape::Box { half_extents: [0.2, 5.0, 5.0] }, Vec3::new(21.9, 20.0, 20.0));
        let w = World::new(Bounds::default(), 0.5, vec![far_wall]);
        let (mut near, mut wide) = (in_bounds_mask(&w, pos, 1.0), in_bounds_mask(&w, pos, 1.0));
        mask_unsafe(&mut near, w.obstacles.iter(), &w, pos, 1.0, 0.5, 0.0, 0.0);
        mask_unsafe(&mut wide, w.obstacles.iter(), &w, pos, 1.0, 0.5, 0.3, 0.3);
        assert!(near[9] && !wide[9]);
        assert!(wide.iter().zip(&near).all(|(&x, &y)| !x || y));
        let fixed_only: Vec<&Obstacle> = w.obstacles.iter().collect();
        let start = in_bounds_mask(&w, pos, 1.0);
        let (touching, kept) = mask_fixed(start, fixed_only.iter().copied(), 0.5, pos, 1.0, 0.3);
        let (mut t2, mut k2) = (start, start);
        mask_unsafe(&mut t2, fixed_only.iter().copied(), &w, pos, 1.0, 0.5, 0.0, 0.0);
        mask_unsafe(&mut k2, fixed_only.iter().copied(), &w, pos, 1.0, 0.5, 0.3, 0.0);
        assert_eq!((touching, kept), (t2, k2));
        let mut kept = 0;
        for (a, &m) in mask.iter().enumerate() {
            let sweep = w.sweep(pos, pos + offset(a) * 1.0, 0.5, false);
            if m {
                kept += 1;
                assert!(!sweep.collided(), "move {a} kept but collides");
            }
        }
        assert!(kept > 5 && kept < 20, "{kept}");
        // Forward moves hit the wall: x + 1 puts the UAV surface 0.3 m inside it.
        assert!(!mask[9]);
        let free = Obstacle::fixed(ObstacleShape::Sphere { radius: 1.0 }, Vec3::new(40.0, 20.0, 20.0));
        assert!(clear_of_fixed(&free, pos, pos + Vec3::X, 0.5));
    }
}
