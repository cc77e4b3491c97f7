//! A recording's Foxglove layout, from its [`ResolvedLayout`]: the file
//! `<stem>.foxglove-layout.json` beside `<stem>.mcap`, which Foxglove imports (Layouts →
//! Import from file) to show the same arrangement as the Rerun blueprint.
//!
//! The file is Foxglove's layout JSON (the "panels state" its layout export writes):
//!
//! | key | what it holds |
//! |---|---|
//! | `configById` | one entry per panel, `"<Type>!<id>"`: a `3D!scene` panel and one `Plot!<n>` per plot |
//! | `layout` | the mosaic tree: a panel id, or `{first, second, direction: row\|column, splitPercentage}` |
//! | `globalVariables`, `userNodes`, `linkedGlobalVariables`, `playbackConfig` | empty defaults |
//!
//! The 3-D panel follows frame `world` (the parent of every `/tf` transform), shows `/scene`
//! and every `/trajectory/<body>`, and its camera frames what the recording held (target,
//! distance, and `phi`, the angle down from the vertical, in degrees). Each plot panel plots
//! message paths `/metrics.<scalar>` (per step) against the log time, which is the
//! recording clock of [`super`], or `/train/episodes.<figure>` (per episode) against the
//! episode's `step` field.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};
use uav_rl::layout::Plot;

use super::layout::PALETTE;
use super::layout::ResolvedLayout;

/// The layout file of the MCAP file `mcap`: `log.mcap` -> `log.foxglove-layout.json`.
pub fn path_for(mcap: &Path) -> PathBuf {
    let stem = mcap.file_stem().and_then(|s| s.to_str()).unwrap_or("log");
    mcap.with_file_name(format!("{stem}.foxglove-layout.json"))
}

/// The topic every plot of per-step scalars reads.
pub const STEP_TOPIC: &str = "/metrics";
/// The topic every plot of per-episode figures reads.
pub const EPISODE_TOPIC: &str = "/train/episodes";

/// A plot panel. Per-step scalars are drawn against the log time (the recording clock);
/// per-episode figures against their `step` field, since a training's episodes that are not
/// logged in full share the log time of the last logged frame.
fn plot_panel(plot: &Plot, topic: &str) -> Value {
    let paths: Vec<Value> = plot
        .series
        .iter()
        .zip(PALETTE.iter().cycle())
        .map(|(s, c)| {
            json!({
                "value": format!("{topic}.{s}"), "enabled": true, "timestampMethod": "receiveTime", "label": s,
                "color": format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
            })
        })
        .collect();
    let per_episode = topic == EPISODE_TOPIC;
    json!({
        "foxglovePanelTitle": plot.label(),
        "title": plot.label(),
        "paths": paths,
        "showXAxisLabels": true,
        "showYAxisLabels": true,
        "showLegend": true,
        "legendDisplay": "floating",
        "showPlotValuesInLegend": false,
        "isSynced": !per_episode,
        "xAxisVal": if per_episode { "custom" } else { "timestamp" },
        "xAxisPath": if per_episode { json!({ "value": format!("{EPISODE_TOPIC}.step"), "enabled": true }) } else { Value::Null }
    })
}

/// A mosaic of `ids` split evenly along `direction` (`row`: side by side).
fn split(ids: &[Value], direction: &str) -> Value {
    match ids.len() {
        0 => Value::Null,
        1 => ids[0].clone(),
        n => {
            let k = n / 2;
            json!({
                "first": split(&ids[..k], direction),
                "second": split(&ids[k..], direction),
                "direction": direction,
                "splitPercentage": 100.0 * k as f64 / n as f64
            })
        }
    }
}

/// The layout JSON of `layout`; the 3-D panel shows the trajectories of `trajectories` (the
/// bodies whose `/trajectory/<body>` topic the file has). `training`: the learning curves
/// get as much room as the task's plots (in an evaluation, a quarter).
pub fn layout_json(layout: &ResolvedLayout, trajectories: &[&str], training: bool) -> Value {
    let mut config = serde_json::Map::new();
    let mut topics = serde_json::Map::new();
    topics.insert("/scene".into(), json!({ "visible": true }));
    for b in trajectories {
        topics.insert(format!("/trajectory/{b}"), json!({ "visible": true }));
    }
    // Foxglove's orbit: `phi` down from the vertical, `thetaOffset` about the vertical
    // (counter-clockwise from the x axis, as the azimuth), both in degrees.
    let (target, distance, phi, theta) = match layout.camera {
        Some(c) => (c.target, c.distance, 90.0 - c.elevation_deg, c.azimuth_deg),
        None => ([0.0; 3], 20.0, 55.0, 235.0),
    };
    config.insert(
        "3D!scene".into(),
        json!({
            "cameraState": {
                "perspective": true,
                "distance": distance,
                "phi": phi,
                "thetaOffset": theta,
                "target": [0.0, 0.0, 0.0],
                "targetOffset": target,
                "targetOrientation": [0.0, 0.0, 0.0, 1.0],
                "fovy": 45.0,
                "near": 0.1,
                "far": (8.0 * distance).max(5000.0)
            },
            "followMode": "follow-none",
            "followTf": "world",
            "scene": {},
            "transforms": {},
            "topics": topics,
            "layers": {
                "grid": {
                    "visible": true, "frameLocked": true, "label": "Grid", "instanceId": "grid",
                    "layerId": "foxglove.Grid", "size": (2.0 * distance).round().max(10.0), "divisions": 20,
                    "lineWidth": 1, "color": "#248eff80", "position": [target[0], target[1], 0.0],
                    "rotation": [0, 0, 0], "order": 1
                }
            }
        }),
    );
    let mut panel = 0;
    let mut panels = |plots: &[Plot], topic: &str, config: &mut serde_json::Map<String, Value>| {
        plots
            .iter()
            .map(|p| {
                let id = format!("Plot!uav{panel}");
                panel += 1;
                config.insert(id.clone(), plot_panel(p, topic));
                Value::String(id)
            })
            .collect::<Vec<_>>()
    };
    let steps = panels(&layout.plots, STEP_TOPIC, &mut config);
    let curves = panels(&layout.episode_plots, EPISODE_TOPIC, &mut config);
    // The task's plots two to a row, as in the Rerun grid.
    let rows: Vec<Value> = steps.chunks(2).map(|r| split(r, "row")).collect();
    let right = match (rows.is_empty(), curves.is_empty()) {
        (true, true) => Value::Null,
        (false, true) => split(&rows, "column"),
        (true, false) => split(&curves, "row"),
        (false, false) => json!({
            "first": split(&rows, "column"),
            "second": split(&curves, "row"),
            "direction": "column",
            "splitPercentage": if training { 50.0 } else { 75.0 }
        }),
    };
    let tree = if right.is_null() {
        json!("3D!scene")
    } else {
        json!({ "first": "3D!scene", "second": right, "direction": "row", "splitPercentage": 42.0 })
    };
    json!({
        "configById": config,
        "globalVariables": {},
        "userNodes": {},
        "linkedGlobalVariables": [],
        "playbackConfig": { "speed": 1.0 },
        "layout": tree
    })
}

#[cfg(test)]
mod tests {
    use super::super::layout::Camera;
    use super::*;

    /// Every message path the layout's plots read, `(topic, field)`.
    fn message_paths(layout: &Value) -> Vec<(String, String)> {
        let mut out = Vec::new();
        if let Some(config) = layout["configById"].as_object() {
            for (id, panel) in config {
                if !id.starts_with("Plot!") {
                    continue;
                }
                for p in panel["paths"].as_array().into_iter().flatten() {
                    if let Some((topic, field)) = p["value"].as_str().and_then(|v| v.rsplit_once('.')) {
                        out.push((topic.to_string(), field.to_string()));
                    }
                }
            }
        }
        out
    }

    /// Every panel id the mosaic tree places.
    fn placed_panels(tree: &Value) -> Vec<String> {
        match tree {
            Value::String(id) => vec![id.clone()],
            Value::Object(m) => {
                let mut v = placed_panels(&m["first"]);
                v.extend(placed_panels(&m["second"]));
                v
            }
            _ => Vec::new(),
        }
    }

    fn layout(n_plots: usize, n_curves: usize) -> ResolvedLayout {
        let plot = |i: usize| Plot::new(format!("p{i}"), "m", [format!("s{i}_m")]);
        ResolvedLayout {
            plots: (0..n_plots).map(plot).collect(),
            episode_plots: (0..n_curves).map(|i| Plot::new("return", "", [format!("r{i}")])).collect(),
            camera: Some(Camera::framing(&super::super::layout::Extent { min: [0.0; 3], max: [10.0, 10.0, 0.0] })),
        }
    }

    #[test]
    fn every_panel_is_placed_once_and_every_path_names_a_topic() {
        for (n, m) in [(0, 0), (1, 0), (0, 3), (5, 3), (6, 1)] {
            let v = layout_json(&layout(n, m), &[], false);
            let mut placed = placed_panels(&v["layout"]);
            placed.sort();
            let mut ids: Vec<String> = v["configById"].as_object().unwrap().keys().cloned().collect();
            ids.sort();
            assert_eq!(placed, ids, "{n} plots, {m} curves");
            let paths = message_paths(&v);
            assert_eq!(paths.len(), n + m);
            assert!(paths.iter().all(|(t, _)| t == STEP_TOPIC || t == EPISODE_TOPIC));
            assert!(paths.contains(&(STEP_TOPIC.to_string(), "s0_m".to_string())) || n == 0);
        }
        let v = layout_json(&layout(1, 1), &["uav"], true);
        assert_eq!(v["configById"]["3D!scene"]["followTf"], "world");
        assert_eq!(v["configById"]["3D!scene"]["topics"]["/trajectory/uav"]["visible"], true);
        assert_eq!(v["configById"]["Plot!uav0"]["title"], "p0 (m)");
        // The episodes' figures against their step, the steps' scalars against the clock.
        assert_eq!(v["configById"]["Plot!uav0"]["xAxisVal"], "timestamp");
        assert_eq!(v["configById"]["Plot!uav1"]["xAxisVal"], "custom");
        assert_eq!(v["configById"]["Plot!uav1"]["xAxisPath"]["value"], "/train/episodes.step");
    }

    #[test]
    fn the_file_sits_beside_its_mcap() {
        assert_eq!(path_for(Path::new("runs/a/log.mcap")), Path::new("runs/a/log.foxglove-layout.json"));
        assert_eq!(
            path_for(Path::new("runs/a/log-from-step-40.mcap")),
            Path::new("runs/a/log-from-step-40.foxglove-layout.json")
        );
    }
}
