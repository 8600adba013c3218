//! How a recording looks in the viewer, defined once: the colours (one a leg, the same
//! in the 3D scene and in every plot; outcomes; surfaces by μ) and the blueprint (which
//! views, where, the default camera).
//!
//! The blueprint is logged here rather than with `rerun::blueprint::Blueprint` because
//! the Rust builder of rerun 0.36.3 cannot set a view's properties, and the 3D view's
//! default camera (`EyeControls3D`: eye position, target, the entity it follows) is one.
//! The entities are the builder's own: `container/<id>`, `view/<id>` with its
//! `ViewContents` and property archetypes, `viewport`, the panels.

use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes as bp;
use rerun::external::re_sdk_types::blueprint::components as bpc;
use robots::RobotModel;
use std::collections::BTreeMap;
use rerun::{AsComponents, RecordingStream, RecordingStreamBuilder, RecordingStreamResult, SerializedComponentBatch};

/// One colour a leg, in `RobotModel::legs` order (wrapping after eight).
const LEGS: [[u8; 3]; 8] = [[31, 119, 220], [255, 127, 14], [44, 180, 44], [214, 39, 40], [148, 103, 189], [23, 190, 207], [227, 119, 194], [188, 189, 34]];

pub fn leg_color(leg: usize) -> rerun::Color {
    let [r, g, b] = LEGS[leg % LEGS.len()];
    rgb(r, g, b)
}

/// The leg's colour lightened toward white by `s` ∈ [0, 1] (planned series, further
/// joints of a leg).
pub fn leg_tint(leg: usize, s: f32) -> rerun::Color {
    let [r, g, b] = LEGS[leg % LEGS.len()].map(|c| (c as f32 + (255.0 - c as f32) * s) as u8);
    rerun::Color::from_rgb(r, g, b)
}

const fn rgb(r: u8, g: u8, b: u8) -> rerun::Color {
    rerun::Color(rerun::datatypes::Rgba32::from_rgb(r, g, b))
}

/// The body, the walls' outlines, a limit or reference line, a plan overlay, a failure.
pub const BODY: rerun::Color = rgb(90, 95, 110);
pub const WALL: rerun::Color = rgb(170, 180, 200);
pub const REFERENCE: rerun::Color = rgb(150, 150, 150);
pub const PLAN: rerun::Color = rgb(250, 200, 0);
pub const FAILURE: rerun::Color = rgb(255, 40, 40);

/// The leg each URDF link belongs to (`None`: the body and what hangs off it): the
/// child links of a leg's joints, and every link below one of them.
pub fn link_legs(robot: &RobotModel) -> BTreeMap<String, Option<usize>> {
    let parent: BTreeMap<&str, &str> = robot.urdf.joints.iter().map(|j| (j.child.link.as_str(), j.parent.link.as_str())).collect();
    let mut own: BTreeMap<&str, usize> = BTreeMap::new();
    for (li, leg) in robot.legs.iter().enumerate() {
        for &j in &leg.joints {
            if let Some(uj) = robot.urdf.joints.iter().find(|u| u.name == robot.joints[j].name) {
                own.insert(uj.child.link.as_str(), li);
            }
        }
        own.insert(leg.foot_link.as_str(), li);
    }
    robot
        .urdf
        .links
        .iter()
        .map(|l| {
            let mut at = l.name.as_str();
            let mut leg = own.get(at).copied();
            for _ in 0..robot.urdf.links.len() {
                if leg.is_some() {
                    break;
                }
                let Some(&up) = parent.get(at) else { break };
                at = up;
                leg = own.get(at).copied();
            }
            (l.name.clone(), leg)
        })
        .collect()
}

/// A surface of friction μ: red (0) to green (1.2 and more), see-through.
pub fn mu_color(mu: f64) -> rerun::Color {
    let s = (mu / 1.2).clamp(0.0, 1.0);
    rerun::Color::from_unmultiplied_rgba((230.0 * (1.0 - s)) as u8, (200.0 * s) as u8, 60, 70)
}

/// A sweep point's outcome, as in the PNG map.
pub fn outcome_color(o: crate::batch::PointOutcome) -> rerun::Color {
    let [r, g, b] = crate::plot::outcome_color(o);
    rerun::Color::from_rgb(r, g, b)
}

/// A node of the layout.
pub enum Node {
    Container { kind: bpc::ContainerKind, name: Option<String>, shares: Vec<f32>, children: Vec<Node> },
    View { class: &'static str, name: String, origin: String, contents: Vec<String>, properties: Vec<(&'static str, Vec<SerializedComponentBatch>)> },
}

impl Node {
    pub fn horizontal(shares: Vec<f32>, children: Vec<Node>) -> Node {
        Node::Container { kind: bpc::ContainerKind::Horizontal, name: None, shares, children }
    }
    pub fn vertical(shares: Vec<f32>, children: Vec<Node>) -> Node {
        Node::Container { kind: bpc::ContainerKind::Vertical, name: None, shares, children }
    }
    pub fn tabs(children: Vec<Node>) -> Node {
        Node::Container { kind: bpc::ContainerKind::Tabs, name: None, shares: Vec::new(), children }
    }
    pub fn grid(name: &str, children: Vec<Node>) -> Node {
        Node::Container { kind: bpc::ContainerKind::Grid, name: Some(name.into()), shares: Vec::new(), children }
    }
    fn view(class: &'static str, name: &str, origin: &str, contents: &[&str]) -> Node {
        Node::View { class, name: name.into(), origin: origin.into(), contents: contents.iter().map(|c| c.to_string()).collect(), properties: Vec::new() }
    }
    pub fn spatial3d(name: &str, contents: &[&str]) -> Node {
        Node::view("3D", name, "/", contents)
    }
    pub fn spatial2d(name: &str, origin: &str) -> Node {
        Node::view("2D", name, origin, &["$origin/**"])
    }
    pub fn time_series(name: &str, contents: &[&str]) -> Node {
        Node::view("TimeSeries", name, "/", contents)
    }
    pub fn text_log(name: &str, origin: &str) -> Node {
        Node::view("TextLog", name, origin, &["$origin/**"])
    }
    /// A property of the view (`EyeControls3D`, …), by its archetype's name.
    pub fn with_property(mut self, name: &'static str, archetype: &dyn AsComponents) -> Node {
        if let Node::View { properties, .. } = &mut self {
            properties.push((name, archetype.as_serialized_batches()));
        }
        self
    }
}

/// Logs the layout under `root` to its own blueprint store and makes it the recording's
/// active and default blueprint; the blueprint panel is folded away and the time panel
/// reduced to its slider, which follows the latest data of `timeline`, if there is one
/// (a file opens at its end, where the outcome is).
pub fn send(rec: &RecordingStream, app_id: &'static str, root: Node, timeline: Option<&str>) -> RecordingStreamResult<()> {
    let (bp_rec, storage) = RecordingStreamBuilder::new(app_id).blueprint().memory()?;
    bp_rec.set_time_sequence("blueprint", 0);
    // The viewport's root is a container: a lone view goes in a tab.
    let root = if matches!(root, Node::View { .. }) { Node::tabs(vec![root]) } else { root };
    let mut next = 0u32;
    let root_id = log_node(&bp_rec, &root, &mut next)?;
    bp_rec.log("viewport", &bp::ViewportBlueprint::new().with_root_container(bpc::RootContainer(root_id)).with_auto_layout(false).with_auto_views(false))?;
    bp_rec.log("blueprint_panel", &bp::PanelBlueprint::new().with_state(bpc::PanelState::Collapsed))?;
    let mut time_panel = bp::TimePanelBlueprint::new().with_state(bpc::PanelState::Collapsed);
    if let Some(t) = timeline {
        time_panel = time_panel.with_timeline(t).with_play_state(bpc::PlayState::Following);
    }
    bp_rec.log("time_panel", &time_panel)?;
    let msgs = storage.take();
    let Some(blueprint_id) = msgs.iter().find_map(|m| match m {
        LogMsg::SetStoreInfo(info) => Some(info.info.store_id.clone()),
        _ => None,
    }) else {
        return Ok(());
    };
    rec.send_blueprint(msgs, BlueprintActivationCommand { blueprint_id, make_active: true, make_default: true });
    Ok(())
}

/// A stable id for the n-th node (the viewer keys containers and views by UUID).
fn node_id(n: u32) -> rerun::datatypes::Uuid {
    let mut bytes = *b"chimney-layout\0\0";
    bytes[12..].copy_from_slice(&n.to_be_bytes());
    bytes[6] = (bytes[6] & 0x0f) | 0x80; // version 8 (custom), RFC 4122 variant
    bytes[8] = (bytes[8] & 0x3f) | 0x80;
    rerun::datatypes::Uuid { bytes }
}

fn uuid_text(id: &rerun::datatypes::Uuid) -> String {
    let h: String = id.bytes.iter().map(|b| format!("{b:02x}")).collect();
    format!("{}-{}-{}-{}-{}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32])
}

/// Logs a node and its children; returns its id.
fn log_node(rec: &RecordingStream, node: &Node, next: &mut u32) -> RecordingStreamResult<rerun::datatypes::Uuid> {
    let id = node_id(*next);
    *next += 1;
    match node {
        Node::Container { kind, name, shares, children } => {
            let mut paths = Vec::new();
            for child in children {
                let child_id = log_node(rec, child, next)?;
                let prefix = if matches!(child, Node::View { .. }) { "view" } else { "container" };
                paths.push(bpc::IncludedContent(format!("{prefix}/{}", uuid_text(&child_id)).as_str().into()));
            }
            let mut arch = bp::ContainerBlueprint::new(*kind).with_contents(paths);
            if let Some(n) = name {
                arch = arch.with_display_name(n.as_str());
            }
            if !shares.is_empty() {
                arch = match kind {
                    bpc::ContainerKind::Vertical => arch.with_row_shares(shares.iter().map(|&s| bpc::RowShare(s.into()))),
                    _ => arch.with_col_shares(shares.iter().map(|&s| bpc::ColumnShare(s.into()))),
                };
            }
            rec.log(format!("container/{}", uuid_text(&id)), &arch)?;
        }
        Node::View { class, name, origin, contents, properties } => {
            let path = format!("view/{}", uuid_text(&id));
            rec.log(format!("{path}/ViewContents"), &bp::ViewContents::new(contents.iter().map(|c| bpc::QueryExpression(c.as_str().into()))))?;
            rec.log(path.clone(), &bp::ViewBlueprint::new(bpc::ViewClass((*class).into())).with_display_name(name.as_str()).with_space_origin(origin.as_str()))?;
            for (prop, batches) in properties {
                rec.log_serialized_batches(format!("{path}/{prop}"), false, batches.iter().cloned())?;
            }
        }
    }
    Ok(id)
}
