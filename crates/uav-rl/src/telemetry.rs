//! What an environment shows of itself: the telemetry model every task fills and every
//! sink (MCAP, Rerun, CSV traces) reads without knowing which task produced it.
//!
//! A run's telemetry has two parts:
//!
//! - [`Geometry`], the scene that stays put during an episode: obstacle shapes, bounds,
//!   the desired path, the formation slots' reference trajectory. A task reports it after
//!   every `reset` through [`crate::Env::geometry`], since most tasks draw a new path or new
//!   obstacles per episode.
//! - [`Frame`], one per step through [`crate::Env::telemetry`]: the pose and velocity of
//!   every named body (UAVs, leader, platform, moving obstacles) and named scalars (reward
//!   terms, errors, actions, faults).
//!
//! # Frame convention
//!
//! Positions are in metres in one world frame, **x east, y north, z up** (the convention of
//! Rerun's and Foxglove's 3-D views), whatever the task simulates in: a task flying in NED
//! converts (`(n, e, d) -> (e, n, -d)`). Orientations are unit quaternions `[x, y, z, w]`
//! rotating body axes into the world frame, the order both viewers take.

use std::borrow::Cow;

/// A name that is usually a literal (`"uav"`, `"platform"`) and sometimes built
/// (`"obstacle_3"`); literals cost no allocation per step.
pub type Name = Cow<'static, str>;

/// What a body is, so a viewer can draw it with the right shape and colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BodyKind {
    /// A UAV the agent controls (or one of several followers).
    Uav,
    /// A UAV flown by a reference trajectory (the formation leader).
    Leader,
    /// A landing platform on a ground vehicle.
    Platform,
    /// A moving obstacle.
    Obstacle,
    /// A goal or target point.
    Target,
}

impl BodyKind {
    /// The lower-case name sinks use in entity paths and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            BodyKind::Uav => "uav",
            BodyKind::Leader => "leader",
            BodyKind::Platform => "platform",
            BodyKind::Obstacle => "obstacle",
            BodyKind::Target => "target",
        }
    }

    /// A colour per kind (RGBA), the same in every sink.
    pub fn color(self) -> [u8; 4] {
        match self {
            BodyKind::Uav => [30, 144, 255, 255],
            BodyKind::Leader => [255, 140, 0, 255],
            BodyKind::Platform => [60, 179, 113, 255],
            BodyKind::Obstacle => [220, 20, 60, 255],
            BodyKind::Target => [255, 215, 0, 255],
        }
    }
}

/// One body's state at a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Unique within the task (`"uav"`, `"follower_2"`); sinks use it as the entity or
    /// frame id.
    pub name: Name,
    /// What it is.
    pub kind: BodyKind,
    /// Position in the world frame, m.
    pub position: [f64; 3],
    /// Body-to-world rotation `[x, y, z, w]`.
    pub orientation: [f64; 4],
    /// Velocity in the world frame, m/s.
    pub velocity: [f64; 3],
    /// Size of the marker a viewer draws (half-extents of a box), m.
    pub half_size: [f64; 3],
}

impl Body {
    /// A body at `position`, level, at rest, with a marker of half-size `half_size` on
    /// every axis.
    pub fn new(name: impl Into<Name>, kind: BodyKind, position: [f64; 3], half_size: f64) -> Self {
        Self {
            name: name.into(),
            kind,
            position,
            orientation: [0.0, 0.0, 0.0, 1.0],
            velocity: [0.0; 3],
            half_size: [half_size; 3],
        }
    }

    /// The same body with velocity `v` (world frame, m/s).
    pub fn with_velocity(mut self, v: [f64; 3]) -> Self {
        self.velocity = v;
        self
    }

    /// The same body with orientation from roll, pitch and yaw (rad, z-y-x Euler angles in
    /// the world frame of this module: yaw about z up, counter-clockwise from east).
    pub fn with_euler(mut self, roll: f64, pitch: f64, yaw: f64) -> Self {
        self.orientation = quaternion_from_euler(roll, pitch, yaw);
        self
    }

    /// The same body with the aerospace attitude of a task simulated in NED with
    /// forward-right-down body axes: roll `phi`, pitch `theta` (nose up positive) and yaw
    /// `psi` (clockwise from north), rad. In this module's frame (body forward-left-up)
    /// that is roll `phi`, pitch `-theta`, yaw `pi/2 - psi`.
    pub fn with_ned_attitude(self, phi: f64, theta: f64, psi: f64) -> Self {
        self.with_euler(phi, -theta, std::f64::consts::FRAC_PI_2 - psi)
    }

    /// The same body with marker half-extents `h`, m.
    pub fn with_half_size(mut self, h: [f64; 3]) -> Self {
        self.half_size = h;
        self
    }
}

/// `[x, y, z, w]` of the rotation `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn quaternion_from_euler(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll * 0.5).sin_cos();
    let (sp, cp) = (pitch * 0.5).sin_cos();
    let (sy, cy) = (yaw * 0.5).sin_cos();
    [sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy]
}

/// Converts a north-east-down vector to this module's east-north-up frame.
pub fn ned_to_enu(v: [f64; 3]) -> [f64; 3] {
    [v[1], v[0], -v[2]]
}

/// A static shape of the scene.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// An axis-aligned box.
    Box {
        /// Centre, m.
        center: [f64; 3],
        /// Half-extents, m.
        half_extents: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// Centre, m.
        center: [f64; 3],
        /// Radius, m.
        radius: f64,
    },
    /// A cylinder with its axis along world z.
    Cylinder {
        /// Centre, m.
        center: [f64; 3],
        /// Radius, m.
        radius: f64,
        /// Half of its height, m.
        half_height: f64,
    },
    /// A polyline (a desired path, a reference trajectory, a boundary).
    Path {
        /// The vertices, m.
        points: Vec<[f64; 3]>,
        /// Whether the last vertex joins the first.
        closed: bool,
    },
    /// Separate points (waypoints, formation slots).
    Points {
        /// The points, m.
        points: Vec<[f64; 3]>,
        /// Radius a viewer draws each with, m.
        radius: f64,
    },
}

/// One named static shape.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometryItem {
    /// Unique within the scene (`"desired_path"`, `"obstacle_4"`).
    pub name: Name,
    /// The shape.
    pub shape: Shape,
    /// RGBA colour.
    pub color: [u8; 4],
}

/// The static scene of an episode.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Geometry {
    /// Every shape, in drawing order.
    pub items: Vec<GeometryItem>,
}

impl Geometry {
    /// Adds a shape.
    pub fn push(&mut self, name: impl Into<Name>, shape: Shape, color: [u8; 4]) {
        self.items.push(GeometryItem { name: name.into(), shape, color });
    }
}

/// One step's telemetry. Sinks reuse one frame across steps, so a task clears nothing and
/// allocates nothing once the vectors have grown: [`Frame::clear`] is called before
/// [`crate::Env::telemetry`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Frame {
    /// Simulated time since the episode's reset, s (`None`: the task has no clock, the
    /// sinks then use the step index).
    pub sim_time: Option<f64>,
    /// Every body's state.
    pub bodies: Vec<Body>,
    /// Named scalars: reward terms, tracking errors, actions, faults.
    pub scalars: Vec<(Name, f64)>,
}

impl Frame {
    /// Empties the frame, keeping its allocations.
    pub fn clear(&mut self) {
        self.sim_time = None;
        self.bodies.clear();
        self.scalars.clear();
    }

    /// Adds a scalar.
    pub fn scalar(&mut self, name: impl Into<Name>, value: f64) {
        self.scalars.push((name.into(), value));
    }

    /// Adds the `(name, value)` pairs of a task's [`crate::Env::info`].
    pub fn scalars_from(&mut self, info: &[(&'static str, f64)]) {
        self.scalars.extend(info.iter().map(|&(n, v)| (Cow::Borrowed(n), v)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
        // v' = q v q*, expanded.
        let [x, y, z, w] = q;
        let t = [2.0 * (y * v[2] - z * v[1]), 2.0 * (z * v[0] - x * v[2]), 2.0 * (x * v[1] - y * v[0])];
        [
            v[0] + w * t[0] + (y * t[2] - z * t[1]),
            v[1] + w * t[1] + (z * t[0] - x * t[2]),
            v[2] + w * t[2] + (x * t[1] - y * t[0]),
        ]
    }

    #[test]
    fn euler_quaternion_rotates_as_the_angles_say() {
        let close = |a: [f64; 3], b: [f64; 3]| a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12);
        // Yaw 90 deg turns the nose (body x) from east to north.
        let q = quaternion_from_euler(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(close(rotate(q, [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]));
        // Pitch 90 deg turns body x to -z (nose down under Ry).
        let q = quaternion_from_euler(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        assert!(close(rotate(q, [1.0, 0.0, 0.0]), [0.0, 0.0, -1.0]));
        // Roll 90 deg turns body y to z.
        let q = quaternion_from_euler(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
        assert!(close(rotate(q, [0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]));
        let q = quaternion_from_euler(0.3, -0.7, 2.1);
        assert!((q.iter().map(|c| c * c).sum::<f64>() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ned_attitude_points_the_body_axes_where_ned_says() {
        let close = |a: [f64; 3], b: [f64; 3]| a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12);
        for &(phi, theta, psi) in &[(0.0, 0.0, 0.0), (0.3, -0.2, 1.1), (-1.0, 0.6, -2.5), (0.1, 1.2, 3.0)] {
            let (sf, cf) = f64::sin_cos(phi);
            let (st, ct) = f64::sin_cos(theta);
            let (sp, cp) = f64::sin_cos(psi);
            // Columns of R_ned_frd = Rz(psi) Ry(theta) Rx(phi): body forward and right in NED.
            let fwd = [ct * cp, ct * sp, -st];
            let right = [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct];
            let q = Body::new("b", BodyKind::Uav, [0.0; 3], 1.0).with_ned_attitude(phi, theta, psi).orientation;
            assert!(close(rotate(q, [1.0, 0.0, 0.0]), ned_to_enu(fwd)));
            let left = ned_to_enu(right).map(|v| -v);
            assert!(close(rotate(q, [0.0, 1.0, 0.0]), left));
        }
    }

    #[test]
    fn ned_maps_to_enu() {
        assert_eq!(ned_to_enu([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0]);
    }

    #[test]
    fn clear_keeps_capacity() {
        let mut f = Frame::default();
        f.bodies.push(Body::new("uav", BodyKind::Uav, [0.0; 3], 0.2));
        f.scalar("reward", 1.0);
        f.sim_time = Some(0.1);
        let cap = f.bodies.capacity();
        f.clear();
        assert!(f.bodies.is_empty() && f.scalars.is_empty() && f.sim_time.is_none());
        assert_eq!(f.bodies.capacity(), cap);
    }
}
