//! A recording's Rerun blueprint, from its [`ResolvedLayout`]: the 3-D scene with its eye
//! placed to frame the vehicles and shapes, one time-series view per plot of the task's
//! per-step scalars, and one per plot of the learning curves.
//!
//! ```text
//! ┌──────────────┬──────────────────────────────┐
//! │              │ grid: the task's plots        │
//! │  3-D scene   │ (two columns)                 │
//! │              ├──────────────────────────────┤
//! │              │ learning curves (training:    │
//! │              │ a grid; evaluation: tabs)     │
//! └──────────────┴──────────────────────────────┘
//! ```
//!
//! The blueprint is written with the SDK's blueprint archetypes rather than its builder
//! (`rerun::blueprint::Blueprint`), because the builder has no way to set a 3-D view's eye
//! in 0.36. Its ids are derived from the view's place in the layout, so two recordings of
//! the same task have the same blueprint.

use rerun::RecordingStream;
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, EyeControls3D, PanelBlueprint, TimeAxis, TimePanelBlueprint, ViewBlueprint, ViewContents,
    ViewportBlueprint,
};
use rerun::external::re_sdk_types::blueprint::components::{
    AutoLayout, AutoViews, ColumnShare, ContainerKind, Eye3DKind, GridColumns, IncludedContent, LinkAxis, PanelState,
    PlayState, QueryExpression, RootContainer, RowShare, TimeRange, TimelineName, ViewClass, ViewOrigin,
};
use rerun::external::re_sdk_types::datatypes;

use super::layout::ResolvedLayout;
use crate::error::{Result, RunError};

/// Entity-path part for a free-form name (Rerun splits paths on `/` and escapes the rest).
pub fn part(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' || c == '-' { c } else { '_' }).collect()
}

/// The entity of the per-step scalar `name`.
pub fn step_entity(name: &str) -> String {
    format!("metrics/{}", part(name))
}

/// The entity of the per-episode figure `name`.
pub fn episode_entity(name: &str) -> String {
    format!("metrics/episodes/{}", part(name))
}

/// One view of the blueprint.
#[derive(Debug, Clone, PartialEq)]
struct ViewSpec {
    /// `3D` or `TimeSeries`.
    class: &'static str,
    /// Its title.
    name: String,
    /// Its origin.
    origin: String,
    /// The entity paths it shows (`world` for the scene: everything under it).
    entities: Vec<String>,
}

/// The views of `layout`, scene first, then the task's plots, then the learning curves.
fn views(layout: &ResolvedLayout) -> (ViewSpec, Vec<ViewSpec>, Vec<ViewSpec>) {
    let scene =
        ViewSpec { class: "3D", name: "3-D scene".into(), origin: "/world".into(), entities: vec!["world".into()] };
    let plots = |plots: &[uav_rl::layout::Plot], path: fn(&str) -> String| {
        plots
            .iter()
            .map(|p| ViewSpec {
                class: "TimeSeries",
                name: p.label(),
                origin: "/".into(),
                entities: p.series.iter().map(|s| path(s)).collect(),
            })
            .collect::<Vec<_>>()
    };
    (scene, plots(&layout.plots, step_entity), plots(&layout.episode_plots, episode_entity))
}

/// A blueprint id: the view's or container's place in the layout, as a version-4 UUID.
fn id(kind: u8, index: usize) -> (datatypes::Uuid, String) {
    let mut bytes = [0u8; 16];
    bytes[..4].copy_from_slice(b"uav-");
    bytes[6] = 0x40;
    bytes[7] = kind;
    bytes[8] = 0x80;
    bytes[9..16].copy_from_slice(&(index as u64).to_be_bytes()[1..]);
    let h: String = bytes.iter().map(|b| format!("{b:02x}")).collect();
    let text = format!("{}-{}-{}-{}-{}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32]);
    (datatypes::Uuid { bytes }, text)
}

/// Builds the blueprint stream's messages.
struct Builder {
    rec: RecordingStream,
    next: usize,
}

impl Builder {
    fn view(&mut self, spec: &ViewSpec, eye: Option<&EyeControls3D>) -> Result<String> {
        let (_, uuid) = id(1, self.next);
        self.next += 1;
        let path = format!("view/{uuid}");
        let queries: Vec<QueryExpression> = if spec.class == "3D" {
            vec![QueryExpression("+ $origin/**".into())]
        } else {
            spec.entities.iter().map(|e| QueryExpression(format!("+ /{e}").into())).collect()
        };
        self.rec.log(format!("{path}/ViewContents"), &ViewContents::new(queries))?;
        let view = ViewBlueprint::new(ViewClass(spec.class.into()))
            .with_display_name(rerun::components::Name(spec.name.clone().into()))
            .with_space_origin(ViewOrigin(spec.origin.as_str().into()));
        self.rec.log(path.as_str(), &view)?;
        if let Some(eye) = eye {
            self.rec.log(format!("{path}/EyeControls3D"), eye)?;
        }
        if spec.class == "TimeSeries" {
            // The whole recording, not a window around the time cursor.
            let axis = TimeAxis::new()
                .with_link(LinkAxis::Independent)
                .with_view_range(TimeRange(datatypes::TimeRange::EVERYTHING));
            self.rec.log(format!("{path}/TimeAxis"), &axis)?;
        }
        Ok(path)
    }

    fn container(
        &mut self,
        kind: ContainerKind,
        children: Vec<String>,
        shares: Option<&[f32]>,
        columns: Option<u32>,
    ) -> Result<(datatypes::Uuid, String)> {
        let (uuid, text) = id(2, self.next);
        self.next += 1;
        let path = format!("container/{text}");
        let mut c =
            ContainerBlueprint::new(kind).with_contents(children.iter().map(|p| IncludedContent(p.as_str().into())));
        if let Some(s) = shares {
            c = match kind {
                ContainerKind::Horizontal => c.with_col_shares(s.iter().map(|&v| ColumnShare(v.into()))),
                _ => c.with_row_shares(s.iter().map(|&v| RowShare(v.into()))),
            };
        }
        if let Some(n) = columns {
            c = c.with_grid_columns(GridColumns(n.into()));
        }
        self.rec.log(path.as_str(), &c)?;
        Ok((uuid, path))
    }
}

/// Sends the blueprint of `layout` to `rec`, as its active and default one. `training`:
/// the learning curves get as much room as the task's plots (in an evaluation, a quarter).
pub fn send(rec: &RecordingStream, layout: &ResolvedLayout, training: bool) -> Result<()> {
    let (bp, storage) = rerun::RecordingStreamBuilder::new("uav").blueprint().memory()?;
    // The viewer tells blueprint data apart by this timeline.
    bp.set_time_sequence("blueprint", 0);
    let mut b = Builder { rec: bp, next: 0 };
    let (scene, plots, curves) = views(layout);
    let eye = layout.camera.map(|c| {
        let f = |p: [f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
        EyeControls3D::new()
            .with_kind(Eye3DKind::Orbital)
            .with_position(f(c.eye))
            .with_look_target(f(c.target))
            .with_eye_up([0.0f32, 0.0, 1.0])
    });
    let scene = b.view(&scene, eye.as_ref())?;
    let mut column = Vec::new();
    let mut shares = Vec::new();
    if !plots.is_empty() {
        let views = plots.iter().map(|v| b.view(v, None)).collect::<Result<Vec<_>>>()?;
        let columns = if views.len() > 1 { 2 } else { 1 };
        column.push(b.container(ContainerKind::Grid, views, None, Some(columns))?.1);
        shares.push(if training { 1.0 } else { 3.0 });
    }
    if !curves.is_empty() {
        let views = curves.iter().map(|v| b.view(v, None)).collect::<Result<Vec<_>>>()?;
        // A training's curves side by side; an evaluation's figures (a point per episode)
        // one at a time, each readable, in tabs.
        let (kind, columns) = if training { (ContainerKind::Grid, Some(3)) } else { (ContainerKind::Tabs, None) };
        column.push(b.container(kind, views, None, columns)?.1);
        shares.push(1.0);
    }
    let mut root = vec![scene];
    if !column.is_empty() {
        root.push(b.container(ContainerKind::Vertical, column, Some(&shares), None)?.1);
    }
    let (root_id, _) = b.container(ContainerKind::Horizontal, root, Some(&[0.42, 0.58]), None)?;
    let viewport = ViewportBlueprint::new()
        .with_root_container(RootContainer(root_id))
        .with_auto_layout(AutoLayout(false.into()))
        .with_auto_views(AutoViews(false.into()));
    b.rec.log("viewport", &viewport)?;
    // A training's curves run over the global step (most episodes have no recording
    // clock); an evaluation's episodes are laid end to end on the recording clock, where
    // the global step would leave gaps between them.
    let timeline = if training { "step" } else { "sim_time" };
    b.rec.log("blueprint_panel", &PanelBlueprint::new().with_state(PanelState::Collapsed))?;
    b.rec.log("selection_panel", &PanelBlueprint::new().with_state(PanelState::Collapsed))?;
    b.rec.log(
        "time_panel",
        // Following: the cursor at the end, where the whole trajectories are drawn.
        &TimePanelBlueprint::new()
            .with_state(PanelState::Collapsed)
            .with_timeline(TimelineName(timeline.into()))
            .with_play_state(PlayState::Following),
    )?;
    b.rec.flush_blocking().map_err(|e| RunError::failed(format!("cannot build the Rerun blueprint: {e}")))?;
    let msgs = storage.take();
    let Some(blueprint_id) = msgs.iter().find_map(|m| match m {
        LogMsg::SetStoreInfo(info) => Some(info.info.store_id.clone()),
        _ => None,
    }) else {
        return Err(RunError::failed("cannot build the Rerun blueprint: its stream has no store"));
    };
    rec.send_blueprint(msgs, BlueprintActivationCommand { blueprint_id, make_active: true, make_default: true });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_distinct_uuids() {
        let a = id(1, 0).1;
        let b = id(1, 1).1;
        let c = id(2, 0).1;
        assert!(a != b && a != c && b != c);
        for t in [a, b, c] {
            assert_eq!(t.len(), 36);
            assert_eq!(t.as_bytes()[14], b'4', "{t}");
        }
    }
}
