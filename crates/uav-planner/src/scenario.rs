//! Scenario files: the JSON description of one flight, its validation, and the world it
//! builds. The format is documented in the crate's top-level docs.
//!
//! The parser walks the JSON value itself rather than deriving `Deserialize`, so that every
//! error names the JSON path of the offending field (`obstacles[2].radius`), including
//! fields inside the `type`-tagged obstacle objects, where derived parsing loses the path.

use serde::Serialize;
use serde_json::{Map, Value};

use crate::error::{PlannerError, Result};
use crate::{Bounds, Obstacle, ObstacleShape, Vec3, World};

/// One obstacle of a scenario: its shape, its centre at time zero and, for moving spheres,
/// its velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObstacleSpec {
    /// Shape and size (flattened into the object with its `type` tag).
    #[serde(flatten)]
    pub shape: ObstacleShape,
    /// Centre at time zero, m.
    pub center: Vec3,
    /// Velocity, m/s; only spheres may have one. `None` (or zero) for a fixed obstacle.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec3>,
}

impl ObstacleSpec {
    /// Whether this obstacle moves.
    pub fn is_moving(&self) -> bool {
        self.velocity.is_some_and(|v| v != Vec3::ZERO)
    }

    /// The obstacle at time zero.
    pub fn build(&self) -> Obstacle {
        match (self.shape, self.velocity) {
            (ObstacleShape::Sphere { radius }, Some(v)) if v != Vec3::ZERO => Obstacle::moving(radius, self.center, v),
            _ => Obstacle::fixed(self.shape, self.center),
        }
    }
}

/// One flight: the world at time zero, the task and the simulation settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    /// The bounds. Key `bounds` with `min` and `max`, m; the thesis's area is 100 x 100 x 50.
    pub bounds: Bounds,
    /// Start position, m.
    pub start: Vec3,
    /// Destination, m.
    pub goal: Vec3,
    /// The UAV sphere's radius, m.
    pub uav_radius: f64,
    /// The obstacles at time zero.
    pub obstacles: Vec<ObstacleSpec>,
    /// Duration of one step, s. Optional, default 0.5.
    pub dt: f64,
    /// The UAV's speed along one axis, m/s: one step moves `uav_speed * dt` along each
    /// non-zero axis of the action. Optional, default 2.0, so the step is 1 m.
    pub uav_speed: f64,
    /// The sensor's detection range, m. Optional, default 10 (sections 3.1.4 and 3.2.4).
    pub detection_range: f64,
    /// Steps before a flight counts as timed out. Optional, default 600 (four times the
    /// steps of the longest straight flight across the default bounds).
    pub max_steps: u32,
}

/// The largest magnitude of a coordinate of the bounds, m: 1,000 km, far beyond any flight,
/// and small enough that lattice and sensor arithmetic stays exact to well under a metre.
pub const MAX_COORDINATE: f64 = 1.0e6;
/// The largest detection range, m.
pub const MAX_DETECTION_RANGE: f64 = 1.0e3;
/// The largest `uav_speed`, m/s.
pub const MAX_UAV_SPEED: f64 = 1.0e3;
/// The longest step, s.
pub const MAX_DT: f64 = 3.6e3;
/// The most steps a flight may last (`max_steps`).
pub const MAX_STEPS: u32 = 1_000_000;
/// The most nodes the A* lattice of a scenario may have (bounds over the step length per
/// axis): about 0.5 GB of search state at most.
pub const MAX_LATTICE_NODES: u64 = 1 << 24;

/// The defaults of the optional keys.
pub const DEFAULT_DT: f64 = 0.5;
/// Default `uav_speed`, m/s.
pub const DEFAULT_UAV_SPEED: f64 = 2.0;
/// Default `detection_range`, m (the thesis's 10 m).
pub const DEFAULT_DETECTION_RANGE: f64 = 10.0;
/// Default `max_steps`.
pub const DEFAULT_MAX_STEPS: u32 = 600;

impl Scenario {
    /// A scenario with the optional settings at their defaults.
    pub fn new(bounds: Bounds, start: Vec3, goal: Vec3, uav_radius: f64, obstacles: Vec<ObstacleSpec>) -> Self {
        Self {
            bounds,
            start,
            goal,
            uav_radius,
            obstacles,
            dt: DEFAULT_DT,
            uav_speed: DEFAULT_UAV_SPEED,
            detection_range: DEFAULT_DETECTION_RANGE,
            max_steps: DEFAULT_MAX_STEPS,
        }
    }

    /// The length of an axis move, m.
    pub fn step_length(&self) -> f64 {
        self.uav_speed * self.dt
    }

    /// Half the side of a sensor cube, m: the goal is reached when it lies in the UAV's own
    /// grid cube, within this distance of the UAV on every axis.
    ///
    /// Section 3.1.2 requires the destination cube to be one of the 342 cubes around the
    /// UAV's own, so the flight must end when the goal enters that cube: there the state no
    /// longer says where the goal is.
    pub fn goal_tolerance(&self) -> f64 {
        self.detection_range / 6.0
    }

    /// The nodes of the lattice of the step length over the bounds (an upper estimate of
    /// the A* lattice's, which leaves out the UAV radius at the faces): what the
    /// validation bounds and evaluations report as the world's size.
    pub fn lattice_nodes(&self) -> f64 {
        let extent = self.bounds.max - self.bounds.min;
        (0..3).map(|i| (extent[i] / self.step_length()).floor() + 1.0).product()
    }

    /// Whether the UAV at `pos` has reached the goal.
    pub fn reached(&self, pos: Vec3) -> bool {
        goal_reached(pos, self.goal, self.goal_tolerance())
    }

    /// The world at time zero.
    pub fn world(&self) -> World {
        World::new(self.bounds, self.uav_radius, self.obstacles.iter().map(ObstacleSpec::build).collect())
    }

    /// Parses and validates a scenario from JSON text.
    pub fn from_json_str(text: &str) -> Result<Self> {
        let v: Value = serde_json::from_str(text).map_err(|e| {
            PlannerError::scenario("$", format!("not valid JSON (line {}, column {}): {e}", e.line(), e.column()))
        })?;
        Self::from_json_value(&v)
    }

    /// Reads, parses and validates a scenario file; errors carry the file name.
    pub fn from_json_file(path: impl AsRef<std::path::Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| PlannerError::io(path, e))?;
        Self::from_json_str(&text).map_err(|e| match e {
            PlannerError::Scenario { path: p, message, .. } => {
                PlannerError::Scenario { file: Some(path.display().to_string()), path: p, message }
            }
            other => other,
        })
    }

    /// Parses and validates a scenario from a JSON value.
    pub fn from_json_value(v: &Value) -> Result<Self> {
        let root = object(v, "$")?;
        known_keys(
            root,
            "",
            &["bounds", "start", "goal", "uav_radius", "obstacles", "dt", "uav_speed", "detection_range", "max_steps"],
        )?;
        let b = object(required(root, "", "bounds")?, "bounds")?;
        known_keys(b, "bounds", &["min", "max"])?;
        let bounds = Bounds {
            min: vec3(required(b, "bounds", "min")?, "bounds.min")?,
            max: vec3(required(b, "bounds", "max")?, "bounds.max")?,
        };
        let start = vec3(required(root, "", "start")?, "start")?;
        let goal = vec3(required(root, "", "goal")?, "goal")?;
        let uav_radius = number(required(root, "", "uav_radius")?, "uav_radius")?;
        let list = required(root, "", "obstacles")?
            .as_array()
            .ok_or_else(|| PlannerError::scenario("obstacles", "expected an array of obstacle objects"))?;
        let obstacles = list
            .iter()
            .enumerate()
            .map(|(i, o)| obstacle(o, &format!("obstacles[{i}]")))
            .collect::<Result<Vec<_>>>()?;
        let mut s = Self::new(bounds, start, goal, uav_radius, obstacles);
        if let Some(x) = root.get("dt") {
            s.dt = number(x, "dt")?;
        }
        if let Some(x) = root.get("uav_speed") {
            s.uav_speed = number(x, "uav_speed")?;
        }
        if let Some(x) = root.get("detection_range") {
            s.detection_range = number(x, "detection_range")?;
        }
        if let Some(x) = root.get("max_steps") {
            s.max_steps =
                x.as_u64().filter(|&n| n >= 1 && n <= u32::MAX as u64).ok_or_else(|| {
                    PlannerError::scenario("max_steps", format!("expected a positive integer, got {x}"))
                })? as u32;
        }
        s.validate()?;
        Ok(s)
    }

    /// Checks the values: positive sizes and settings, start and goal inside the bounds,
    /// the UAV clear of every obstacle at the start and the goal outside fixed obstacles.
    pub fn validate(&self) -> Result<()> {
        let positive = |x: f64, path: &str| {
            if x > 0.0 && x.is_finite() {
                Ok(())
            } else {
                Err(PlannerError::scenario(path, format!("must be a positive number, got {x}")))
            }
        };
        for (name, p) in [("bounds.min", self.bounds.min), ("bounds.max", self.bounds.max)] {
            if p.abs().max_element() > MAX_COORDINATE {
                return Err(PlannerError::scenario(
                    name,
                    format!("{p} is too far out (accepted: coordinates within +-{MAX_COORDINATE:e} m)"),
                ));
            }
        }
        if !(self.bounds.max.cmpgt(self.bounds.min).all()) {
            return Err(PlannerError::scenario("bounds.max", "must exceed bounds.min on every axis"));
        }
        positive(self.uav_radius, "uav_radius")?;
        positive(self.dt, "dt")?;
        positive(self.uav_speed, "uav_speed")?;
        positive(self.detection_range, "detection_range")?;
        let at_most = |x: f64, max: f64, path: &str, unit: &str| {
            if x <= max {
                Ok(())
            } else {
                Err(PlannerError::scenario(path, format!("{x} {unit} is absurd (accepted: at most {max} {unit})")))
            }
        };
        at_most(self.detection_range, MAX_DETECTION_RANGE, "detection_range", "m")?;
        at_most(self.uav_speed, MAX_UAV_SPEED, "uav_speed", "m/s")?;
        at_most(self.dt, MAX_DT, "dt", "s")?;
        if self.max_steps == 0 || self.max_steps > MAX_STEPS {
            return Err(PlannerError::scenario(
                "max_steps",
                format!("{} (accepted: an integer in 1..=1000000, the path of a flight is kept)", self.max_steps),
            ));
        }
        // The A* baseline holds the lattice of the step length over the bounds; a step far
        // smaller than the area would make it larger than any machine's memory.
        let extent = self.bounds.max - self.bounds.min;
        let nodes = self.lattice_nodes();
        if nodes.is_nan() || nodes > MAX_LATTICE_NODES as f64 {
            return Err(PlannerError::scenario(
                "uav_speed",
                format!(
                    "a step of uav_speed * dt = {} m over bounds of {} x {} x {} m makes an A* lattice of {nodes:.3e} nodes (accepted: at most {MAX_LATTICE_NODES}; lengthen the step or shrink the bounds)",
                    self.step_length(),
                    extent.x,
                    extent.y,
                    extent.z
                ),
            ));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let p = format!("obstacles[{i}]");
            match o.shape {
                ObstacleShape::Box { half_extents } => {
                    for (j, &h) in half_extents.iter().enumerate() {
                        positive(h, &format!("{p}.half_extents[{j}]"))?;
                    }
                }
                ObstacleShape::Sphere { radius } => positive(radius, &format!("{p}.radius"))?,
                ObstacleShape::Cylinder { radius, half_height } => {
                    positive(radius, &format!("{p}.radius"))?;
                    positive(half_height, &format!("{p}.half_height"))?;
                }
            }
            if o.velocity.is_some() && !matches!(o.shape, ObstacleShape::Sphere { .. }) {
                return Err(PlannerError::scenario(format!("{p}.velocity"), "only spheres may move"));
            }
            if o.is_moving() && !self.bounds.contains_sphere(o.center, o.build().bounding_radius()) {
                return Err(PlannerError::scenario(
                    format!("{p}.center"),
                    "a moving sphere must start inside the bounds",
                ));
            }
        }
        for (name, p) in [("start", self.start), ("goal", self.goal)] {
            if !self.bounds.contains_sphere(p, self.uav_radius) {
                return Err(PlannerError::scenario(
                    name,
                    format!(
                        "out of bounds: the UAV sphere at {p} does not fit inside bounds {} .. {}",
                        self.bounds.min, self.bounds.max
                    ),
                ));
            }
        }
        if self.reached(self.start) {
            return Err(PlannerError::scenario(
                "goal",
                format!(
                    "the goal {} is reached at the start {}: it lies within detection_range / 6 = {:.3} m of it on every axis, so the flight would end before it began (accepted: a goal farther from the start)",
                    self.goal,
                    self.start,
                    self.goal_tolerance()
                ),
            ));
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            let ob = o.build();
            if ob.distance(self.start) <= self.uav_radius {
                return Err(PlannerError::scenario(
                    "start",
                    format!("the UAV sphere at the start overlaps obstacles[{i}]"),
                ));
            }
            if !o.is_moving() && ob.distance(self.goal) <= self.uav_radius {
                return Err(PlannerError::scenario("goal", format!("the goal lies inside obstacles[{i}]")));
            }
        }
        Ok(())
    }

    /// The scenario as pretty JSON in the file format (all optional keys written).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serialises")
    }
}

/// Whether `goal` lies within `tolerance` of `pos` on every axis.
#[inline]
pub fn goal_reached(pos: Vec3, goal: Vec3, tolerance: f64) -> bool {
    (goal - pos).abs().max_element() <= tolerance
}

fn join(parent: &str, key: &str) -> String {
    if parent.is_empty() { key.to_string() } else { format!("{parent}.{key}") }
}

fn object<'v>(v: &'v Value, path: &str) -> Result<&'v Map<String, Value>> {
    v.as_object().ok_or_else(|| PlannerError::scenario(path, format!("expected an object, got {}", kind(v))))
}

fn required<'v>(m: &'v Map<String, Value>, parent: &str, key: &str) -> Result<&'v Value> {
    m.get(key).ok_or_else(|| PlannerError::scenario(join(parent, key), "missing key"))
}

fn known_keys(m: &Map<String, Value>, parent: &str, allowed: &[&str]) -> Result<()> {
    match m.keys().find(|k| !allowed.contains(&k.as_str())) {
        Some(k) => {
            Err(PlannerError::scenario(join(parent, k), format!("unknown key (accepted: {})", allowed.join(", "))))
        }
        None => Ok(()),
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn number(v: &Value, path: &str) -> Result<f64> {
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| PlannerError::scenario(path, format!("expected a number, got {}", kind(v))))
}

fn vec3(v: &Value, path: &str) -> Result<Vec3> {
    let a = v.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
        PlannerError::scenario(path, format!("expected an array of 3 numbers [x, y, z], got {}", kind(v)))
    })?;
    Ok(Vec3::new(
        number(&a[0], &format!("{path}[0]"))?,
        number(&a[1], &format!("{path}[1]"))?,
        number(&a[2], &format!("{path}[2]"))?,
    ))
}

fn obstacle(v: &Value, path: &str) -> Result<ObstacleSpec> {
    let m = object(v, path)?;
    let ty = required(m, path, "type")?;
    let ty_path = join(path, "type");
    let ty =
        ty.as_str().ok_or_else(|| PlannerError::scenario(&ty_path, format!("expected a string, got {}", kind(ty))))?;
    let field = |key: &str| -> Result<f64> { number(required(m, path, key)?, &join(path, key)) };
    let shape = match ty {
        "box" => {
            known_keys(m, path, &["type", "center", "half_extents"])?;
            let h = vec3(required(m, path, "half_extents")?, &join(path, "half_extents"))?;
            ObstacleShape::Box { half_extents: h.to_array() }
        }
        "sphere" => {
            known_keys(m, path, &["type", "center", "radius", "velocity"])?;
            ObstacleShape::Sphere { radius: field("radius")? }
        }
        "cylinder" => {
            known_keys(m, path, &["type", "center", "radius", "half_height"])?;
            ObstacleShape::Cylinder { radius: field("radius")?, half_height: field("half_height")? }
        }
        other => {
            return Err(PlannerError::scenario(
                ty_path,
                format!("unknown obstacle type `{other}` (accepted: box, sphere, cylinder)"),
            ));
        }
    };
    let center = vec3(required(m, path, "center")?, &join(path, "center"))?;
    let velocity = m.get("velocity").map(|x| vec3(x, &join(path, "velocity"))).transpose()?;
    Ok(ObstacleSpec { shape, center, velocity })
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXAMPLE: &str = r#"{"bounds": {"min": [0,0,0], "max": [100,100,50]}, "start": [5,5,10], "goal": [95,90,30], "uav_radius": 0.5, "obstacles": [ {"type": "box", "center": [50,50,25], "half_extents": [5,5,25]}, {"type": "sphere", "center": [30,60,20], "radius": 3}, {"type": "cylinder", "center": [70,20,25], "radius": 2, "half_height": 25}, {"type": "sphere", "center": [40,40,15], "radius": 2, "velocity": [1.5,0,0]}]}"#;

    fn err_path(text: &str) -> String {
        Scenario::from_json_str(text).unwrap_err().json_path().unwrap().to_string()
    }

    #[test]
    fn the_documented_example_parses_with_defaults() {
        let s = Scenario::from_json_str(EXAMPLE).unwrap();
        assert_eq!(s.obstacles.len(), 4);
        assert_eq!(s.obstacles[2].shape, ObstacleShape::Cylinder { radius: 2.0, half_height: 25.0 });
        assert!(s.obstacles[3].is_moving() && !s.obstacles[0].is_moving());
        assert_eq!((s.dt, s.uav_speed, s.detection_range, s.max_steps), (0.5, 2.0, 10.0, 600));
        assert_eq!(s.step_length(), 1.0);
        // Writing and reading again gives the same scenario.
        assert_eq!(Scenario::from_json_str(&s.to_json()).unwrap(), s);
    }

    #[test]
    fn errors_name_the_json_path_of_the_offending_field() {
        assert_eq!(err_path(&EXAMPLE.replace(r#""uav_radius": 0.5, "#, "")), "uav_radius");
        assert_eq!(
            err_path(&EXAMPLE.replace(r#""radius": 2, "half"#, r#""radius": -2, "half"#)),
            "obstacles[2].radius"
        );
        assert_eq!(err_path(&EXAMPLE.replace(r#""radius": 3}"#, r#""radius": "3"}"#)), "obstacles[1].radius");
        assert_eq!(err_path(&EXAMPLE.replace("[95,90,30]", "[95,90,60]")), "goal");
        assert_eq!(err_path(&EXAMPLE.replace("[5,5,10]", "[49,49,10]")), "start");
        assert_eq!(err_path(&EXAMPLE.replace("[5,5,10]", "[5,true,10]")), "start[1]");
        assert_eq!(err_path(&EXAMPLE.replace(r#""max": [100,100,50]"#, r#""max": [100,100]"#)), "bounds.max");
        assert_eq!(
            err_path(&EXAMPLE.replace(r#""half_extents": [5,5,25]"#, r#""half_extents": [5,0,25]"#)),
            "obstacles[0].half_extents[1]"
        );
        assert_eq!(err_path(&EXAMPLE.replace(r#""type": "box""#, r#""type": "cone""#)), "obstacles[0].type");
        assert_eq!(
            err_path(&EXAMPLE.replace(r#""radius": 2, "velocity""#, r#""radius": 2, "speed""#)),
            "obstacles[3].speed"
        );
        assert_eq!(err_path(&EXAMPLE.replace("}]}", r#"}], "dt": -1}"#)), "dt");
        // Absurd sizes and a flight that would end before it began.
        assert_eq!(err_path(&EXAMPLE.replace(r#""max": [100,100,50]"#, r#""max": [1e300,100,50]"#)), "bounds.max");
        assert_eq!(err_path(&EXAMPLE.replace(r#""min": [0,0,0]"#, r#""min": [-1e300,0,0]"#)), "bounds.min");
        assert_eq!(err_path(&EXAMPLE.replace("}]}", r#"}], "detection_range": 1e300}"#)), "detection_range");
        assert_eq!(err_path(&EXAMPLE.replace("}]}", r#"}], "uav_speed": 1e12}"#)), "uav_speed");
        assert_eq!(err_path(&EXAMPLE.replace("[95,90,30]", "[5,5,10]")), "goal");
        assert_eq!(err_path(&EXAMPLE.replace("[95,90,30]", "[6,5.5,11]")), "goal");
        let big = EXAMPLE
            .replace(r#""max": [100,100,50]"#, r#""max": [1000,1000,50]"#)
            .replace("}]}", r#"}], "uav_speed": 0.2}"#);
        assert_eq!(err_path(&big), "uav_speed");
        assert_eq!(err_path("[1, 2]"), "$");
        let e = Scenario::from_json_str(&EXAMPLE.replace(r#""radius": 3}"#, r#""radius": -3}"#)).unwrap_err();
        assert!(e.is_input_error());
        assert_eq!(e.to_string(), "obstacles[1].radius: must be a positive number, got -3");
    }
}
