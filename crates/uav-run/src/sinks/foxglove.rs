//! Foxglove's message schemas in their JSON encoding: the JSON Schema text each channel
//! declares, and the writers of the messages.
//!
//! Foxglove recognises a channel by its schema *name* (`foxglove.FrameTransforms`,
//! `foxglove.SceneUpdate`, `foxglove.PosesInFrame`); the schema data describes the fields
//! that the messages here fill, with Foxglove's field names and units (times as
//! `{sec, nsec}`, colours in `[0, 1]`, sizes as full extents).

use std::fmt::Write as _;

use serde_json::{Value, json};
use uav_rl::telemetry::{Body, Geometry, Shape};

/// Schema name of the per-step transforms of every body.
pub const FRAME_TRANSFORMS: &str = "foxglove.FrameTransforms";
/// Schema name of the scene (static shapes, body markers).
pub const SCENE_UPDATE: &str = "foxglove.SceneUpdate";
/// Schema name of a whole trajectory.
pub const POSES_IN_FRAME: &str = "foxglove.PosesInFrame";
/// The fixed frame every position is given in.
pub const WORLD_FRAME: &str = "world";

fn number() -> Value {
    json!({ "type": "number" })
}

fn time(title: &str) -> Value {
    json!({
        "type": "object", "title": title,
        "properties": {
            "sec": { "type": "integer", "minimum": 0 },
            "nsec": { "type": "integer", "minimum": 0, "maximum": 999_999_999 }
        }
    })
}

fn record(title: &str, fields: &[(&str, Value)]) -> Value {
    let props: serde_json::Map<String, Value> = fields.iter().map(|(k, v)| (k.to_string(), v.clone())).collect();
    json!({ "title": title, "type": "object", "properties": props })
}

fn vector3(title: &str) -> Value {
    record(title, &[("x", number()), ("y", number()), ("z", number())])
}

fn quaternion() -> Value {
    record("foxglove.Quaternion", &[("x", number()), ("y", number()), ("z", number()), ("w", number())])
}

fn pose() -> Value {
    record("foxglove.Pose", &[("position", vector3("foxglove.Vector3")), ("orientation", quaternion())])
}

fn color() -> Value {
    record("foxglove.Color", &[("r", number()), ("g", number()), ("b", number()), ("a", number())])
}

fn array(items: Value) -> Value {
    json!({ "type": "array", "items": items })
}

/// The JSON Schema text of one of the three Foxglove schemas used here.
pub fn schema(name: &str) -> String {
    let v = match name {
        FRAME_TRANSFORMS => record(
            FRAME_TRANSFORMS,
            &[(
                "transforms",
                array(record(
                    "foxglove.FrameTransform",
                    &[
                        ("timestamp", time("time")),
                        ("parent_frame_id", json!({ "type": "string" })),
                        ("child_frame_id", json!({ "type": "string" })),
                        ("translation", vector3("foxglove.Vector3")),
                        ("rotation", quaternion()),
                    ],
                )),
            )],
        ),
        POSES_IN_FRAME => record(
            POSES_IN_FRAME,
            &[("timestamp", time("time")), ("frame_id", json!({ "type": "string" })), ("poses", array(pose()))],
        ),
        _ => {
            let primitive = |title: &str, extra: &[(&str, Value)]| {
                let mut fields = vec![("pose", pose()), ("size", vector3("foxglove.Vector3")), ("color", color())];
                fields.extend(extra.iter().cloned());
                array(record(title, &fields))
            };
            let line = record(
                "foxglove.LinePrimitive",
                &[
                    ("type", json!({ "title": "foxglove.LineType", "type": "integer", "enum": [0, 1, 2] })),
                    ("pose", pose()),
                    ("thickness", number()),
                    ("scale_invariant", json!({ "type": "boolean" })),
                    ("points", array(vector3("foxglove.Point3"))),
                    ("color", color()),
                    ("colors", array(color())),
                    ("indices", array(json!({ "type": "integer", "minimum": 0 }))),
                ],
            );
            let entity = record(
                "foxglove.SceneEntity",
                &[
                    ("timestamp", time("time")),
                    ("frame_id", json!({ "type": "string" })),
                    ("id", json!({ "type": "string" })),
                    ("lifetime", time("duration")),
                    ("frame_locked", json!({ "type": "boolean" })),
                    (
                        "metadata",
                        array(record(
                            "foxglove.KeyValuePair",
                            &[("key", json!({"type": "string"})), ("value", json!({"type": "string"}))],
                        )),
                    ),
                    ("cubes", primitive("foxglove.CubePrimitive", &[])),
                    ("spheres", primitive("foxglove.SpherePrimitive", &[])),
                    (
                        "cylinders",
                        primitive("foxglove.CylinderPrimitive", &[("bottom_scale", number()), ("top_scale", number())]),
                    ),
                    ("lines", array(line)),
                ],
            );
            let deletion = record(
                "foxglove.SceneEntityDeletion",
                &[
                    ("timestamp", time("time")),
                    ("type", json!({ "title": "foxglove.SceneEntityDeletionType", "type": "integer", "enum": [0, 1] })),
                    ("id", json!({ "type": "string" })),
                ],
            );
            record(SCENE_UPDATE, &[("deletions", array(deletion)), ("entities", array(entity))])
        }
    };
    v.to_string()
}

/// `{sec, nsec}` of a clock in seconds (negative clamps to 0).
pub fn stamp(t_s: f64) -> Value {
    let ns = (t_s.max(0.0) * 1e9).round() as u64;
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

/// Appends a JSON number, `null` for NaN or an infinity (which JSON cannot hold).
pub fn push_number(out: &mut String, v: f64) {
    if v.is_finite() {
        let _ = write!(out, "{v}");
    } else {
        out.push_str("null");
    }
}

/// Appends a JSON string literal.
pub fn push_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Writes a `foxglove.FrameTransforms` message: `world -> <body>` for every body.
pub fn frame_transforms(out: &mut String, t_s: f64, bodies: &[Body]) {
    let ns = (t_s.max(0.0) * 1e9).round() as u64;
    let (sec, nsec) = (ns / 1_000_000_000, ns % 1_000_000_000);
    out.push_str("{\"transforms\":[");
    for (i, b) in bodies.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "{{\"timestamp\":{{\"sec\":{sec},\"nsec\":{nsec}}},\"parent_frame_id\":\"{WORLD_FRAME}\",");
        out.push_str("\"child_frame_id\":");
        push_string(out, &b.name);
        out.push_str(",\"translation\":");
        push_xyz(out, b.position);
        out.push_str(",\"rotation\":{\"x\":");
        push_number(out, b.orientation[0]);
        out.push_str(",\"y\":");
        push_number(out, b.orientation[1]);
        out.push_str(",\"z\":");
        push_number(out, b.orientation[2]);
        out.push_str(",\"w\":");
        push_number(out, b.orientation[3]);
        out.push_str("}}");
    }
    out.push_str("]}");
}

fn push_xyz(out: &mut String, p: [f64; 3]) {
    out.push_str("{\"x\":");
    push_number(out, p[0]);
    out.push_str(",\"y\":");
    push_number(out, p[1]);
    out.push_str(",\"z\":");
    push_number(out, p[2]);
    out.push('}');
}

fn rgba(c: [u8; 4]) -> Value {
    let f = |v: u8| f64::from(v) / 255.0;
    json!({ "r": f(c[0]), "g": f(c[1]), "b": f(c[2]), "a": f(c[3]) })
}

fn pose_at(p: [f64; 3], q: [f64; 4]) -> Value {
    json!({ "position": { "x": p[0], "y": p[1], "z": p[2] }, "orientation": { "x": q[0], "y": q[1], "z": q[2], "w": q[3] } })
}

const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

fn entity(t_s: f64, frame_id: &str, id: &str, locked: bool) -> serde_json::Map<String, Value> {
    let mut m = serde_json::Map::new();
    m.insert("timestamp".into(), stamp(t_s));
    m.insert("frame_id".into(), json!(frame_id));
    m.insert("id".into(), json!(id));
    m.insert("lifetime".into(), json!({ "sec": 0, "nsec": 0 }));
    m.insert("frame_locked".into(), json!(locked));
    m.insert("metadata".into(), json!([]));
    for k in ["cubes", "spheres", "cylinders", "lines"] {
        m.insert(k.into(), json!([]));
    }
    m
}

/// A `foxglove.SceneUpdate` that deletes the previous episode's scene and draws this one's
/// static shapes in `world`, plus one marker per body, locked to the body's own frame.
pub fn scene_update(t_s: f64, geometry: &Geometry, bodies: &[Body]) -> String {
    let mut entities = Vec::new();
    for item in &geometry.items {
        let mut e = entity(t_s, WORLD_FRAME, &item.name, false);
        let color = rgba(item.color);
        match &item.shape {
            Shape::Box { center, half_extents } => {
                let size = half_extents.map(|h| 2.0 * h);
                e["cubes"] = json!([{ "pose": pose_at(*center, IDENTITY), "size": { "x": size[0], "y": size[1], "z": size[2] }, "color": color }]);
            }
            Shape::Sphere { center, radius } => {
                let d = 2.0 * radius;
                e["spheres"] =
                    json!([{ "pose": pose_at(*center, IDENTITY), "size": { "x": d, "y": d, "z": d }, "color": color }]);
            }
            Shape::Cylinder { center, radius, half_height } => {
                let d = 2.0 * radius;
                e["cylinders"] = json!([{
                    "pose": pose_at(*center, IDENTITY), "size": { "x": d, "y": d, "z": 2.0 * half_height },
                    "bottom_scale": 1.0, "top_scale": 1.0, "color": color
                }]);
            }
            Shape::Path { points, closed } => {
                let pts: Vec<Value> = points.iter().map(|p| json!({ "x": p[0], "y": p[1], "z": p[2] })).collect();
                e["lines"] = json!([{
                    "type": if *closed { 1 } else { 0 }, "pose": pose_at([0.0; 3], IDENTITY), "thickness": 2.0,
                    "scale_invariant": true, "points": pts, "color": color, "colors": [], "indices": []
                }]);
            }
            Shape::Points { points, radius } => {
                let d = 2.0 * radius;
                let spheres: Vec<Value> = points
                    .iter()
                    .map(|p| json!({ "pose": pose_at(*p, IDENTITY), "size": { "x": d, "y": d, "z": d }, "color": color }))
                    .collect();
                e["spheres"] = Value::Array(spheres);
            }
        }
        entities.push(Value::Object(e));
    }
    for b in bodies {
        let mut e = entity(t_s, &b.name, &format!("body/{}", b.name), true);
        let size = b.half_size.map(|h| 2.0 * h);
        e["cubes"] = json!([{ "pose": pose_at([0.0; 3], IDENTITY), "size": { "x": size[0], "y": size[1], "z": size[2] }, "color": rgba(b.kind.color()) }]);
        entities.push(Value::Object(e));
    }
    json!({ "deletions": [{ "timestamp": stamp(t_s), "type": 1, "id": "" }], "entities": entities }).to_string()
}

/// A `foxglove.PosesInFrame` of a whole trajectory in `world`.
pub fn poses_in_frame(t_s: f64, poses: &[([f64; 3], [f64; 4])]) -> String {
    let poses: Vec<Value> = poses.iter().map(|(p, q)| pose_at(*p, *q)).collect();
    json!({ "timestamp": stamp(t_s), "frame_id": WORLD_FRAME, "poses": poses }).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use uav_rl::telemetry::BodyKind;

    #[test]
    fn schemas_are_json_with_the_foxglove_title() {
        for name in [FRAME_TRANSFORMS, SCENE_UPDATE, POSES_IN_FRAME] {
            let v: Value = serde_json::from_str(&schema(name)).unwrap();
            assert_eq!(v["title"], name);
        }
    }

    #[test]
    fn transforms_are_valid_json_with_split_time() {
        let mut out = String::new();
        let b = Body::new("uav \"1\"", BodyKind::Uav, [1.0, -2.5, f64::NAN], 0.2);
        frame_transforms(&mut out, 12.25, &[b.clone(), b]);
        let v: Value = serde_json::from_str(&out).unwrap();
        let t = &v["transforms"][1];
        assert_eq!(t["timestamp"]["sec"], 12);
        assert_eq!(t["timestamp"]["nsec"], 250_000_000);
        assert_eq!(t["child_frame_id"], "uav \"1\"");
        assert_eq!(t["translation"]["y"], -2.5);
        assert!(t["translation"]["z"].is_null());
        assert_eq!(t["rotation"]["w"], 1.0);
    }

    #[test]
    fn scene_sizes_are_full_extents() {
        let mut g = Geometry::default();
        g.push("box", Shape::Box { center: [0.0; 3], half_extents: [1.0, 2.0, 3.0] }, [255, 0, 0, 255]);
        g.push("path", Shape::Path { points: vec![[0.0; 3], [1.0, 1.0, 1.0]], closed: true }, [0, 0, 255, 128]);
        let v: Value = serde_json::from_str(&scene_update(0.5, &g, &[])).unwrap();
        assert_eq!(v["entities"][0]["cubes"][0]["size"]["z"], 6.0);
        assert_eq!(v["entities"][1]["lines"][0]["type"], 1);
        assert_eq!(v["entities"][1]["lines"][0]["points"][1]["x"], 1.0);
        assert_eq!(v["deletions"][0]["type"], 1);
    }
}
