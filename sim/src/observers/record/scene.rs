//! The static part of a recording: the world (walls as outlines so the robot stays in
//! sight from any side), the robot's URDF shapes in their leg's colour, the plan
//! overlays, the series' names and colours, and the layout with its camera.

use super::layout::{self, leg_color, leg_tint, link_legs, Node};
use super::{p3, quat, v3, View, ARROW_PER_NEWTON};
use crate::tasks::TaskPlan;
use nalgebra::{Point3, Rotation3, UnitQuaternion, Vector3};
use rerun::{RecordingStream, RecordingStreamResult};
use robots::RobotModel;

pub fn log_static(rec: &RecordingStream, run: &View<'_>, s_mu: f64) -> RecordingStreamResult<()> {
    rec.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    log_world(rec, run)?;
    log_robot(rec, run)?;
    log_series(rec, &run.setup.robot, s_mu)?;
    log_plan(rec, run)?;
    layout::send(rec, super::APP_ID, layout_of(run), Some("sim_time"))
}

fn face_rotation(face: &worlds::Face) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[face.u, face.v, face.normal]))
}

fn log_world(rec: &RecordingStream, run: &View<'_>) -> RecordingStreamResult<()> {
    let world = &run.setup.world;
    for w in &world.walls {
        let Some(face) = w.face() else { continue };
        if let Some(o) = &w.outline {
            // A face cut to its outline: the outline's edges, on the face and behind it.
            let ring = |d: f64| -> Vec<[f32; 3]> { o.iter().chain(o.first()).map(|c| p3(&face.point(c[0], c[1], d))).collect() };
            rec.log_static(
                format!("/world/walls/{}", w.name),
                &rerun::LineStrips3D::new([ring(0.0), ring(-w.thickness)]).with_colors([layout::WALL]).with_labels([format!("{} μ={}", w.name, w.mu)]).with_show_labels(false),
            )?;
            continue;
        }
        let centre = face.point(0.0, 0.5 * face.height, -0.5 * w.thickness);
        rec.log_static(
            format!("/world/walls/{}", w.name),
            &rerun::Boxes3D::from_centers_and_half_sizes([p3(&centre)], [[0.5 * face.width as f32, 0.5 * face.height as f32, 0.5 * w.thickness as f32]])
                .with_quaternions([quat(&face_rotation(&face))])
                .with_colors([layout::WALL])
                .with_fill_mode(rerun::FillMode::MajorWireframe)
                .with_labels([format!("{} μ={}", w.name, w.mu)])
                .with_show_labels(false),
        )?;
    }
    for (i, p) in world.patches.iter().enumerate() {
        let Some(wi) = world.wall_index(&p.wall) else { continue };
        let Some(face) = world.walls[wi].face() else { continue };
        let centre = face.point(0.5 * (p.u[0] + p.u[1]), 0.5 * (p.v[0] + p.v[1]), 0.001);
        rec.log_static(
            format!("/world/patches/{i}"),
            &rerun::Boxes3D::from_centers_and_half_sizes([p3(&centre)], [[0.5 * (p.u[1] - p.u[0]) as f32, 0.5 * (p.v[1] - p.v[0]) as f32, 0.001]])
                .with_quaternions([quat(&face_rotation(&face))])
                .with_colors([layout::mu_color(p.mu)])
                .with_fill_mode(rerun::FillMode::Solid)
                .with_labels([format!("μ={}", p.mu)])
                .with_show_labels(false),
        )?;
    }
    for (i, s) in world.steps.iter().enumerate() {
        let Some((centre, half, face)) = s.placement(world) else { continue };
        rec.log_static(
            format!("/world/steps/{i}"),
            &rerun::Boxes3D::from_centers_and_half_sizes([p3(&centre)], [half.map(|h| h as f32)]).with_quaternions([quat(&face_rotation(&face))]).with_colors([layout::WALL]).with_fill_mode(rerun::FillMode::Solid),
        )?;
    }
    // Holds in their friction's colour (as patches), labelled with their surface.
    for h in &world.holds {
        let Some((_, centre, half, axes)) = h.placement(world) else { continue };
        rec.log_static(
            format!("/world/holds/{}", h.name),
            &rerun::Boxes3D::from_centers_and_half_sizes([p3(&centre)], [half.map(|x| x as f32)])
                .with_quaternions([quat(&UnitQuaternion::from_rotation_matrix(&axes))])
                .with_colors([layout::mu_color(h.mu)])
                .with_fill_mode(rerun::FillMode::Solid)
                .with_labels([format!("{} μ={} {:?}", h.name, h.mu, h.surface).to_lowercase()])
                .with_show_labels(false),
        )?;
    }
    for o in &world.obstacles {
        let iso = o.pose.isometry();
        rec.log_static(
            format!("/world/obstacles/{}", o.name),
            &rerun::Boxes3D::from_centers_and_half_sizes([v3(&iso.translation.vector)], [o.size.map(|s| 0.5 * s as f32)]).with_quaternions([quat(&iso.rotation)]).with_colors([layout::WALL]).with_fill_mode(rerun::FillMode::Solid),
        )?;
    }
    Ok(())
}

/// Robot links: their URDF visuals, solid, in their leg's colour.
fn log_robot(rec: &RecordingStream, run: &View<'_>) -> RecordingStreamResult<()> {
    let robot = &run.setup.robot;
    let legs = link_legs(robot);
    for name in &run.physics.robot.link_names {
        let Some(link) = robot.urdf.links.iter().find(|l| &l.name == name) else { continue };
        let color = legs.get(name).copied().flatten().map_or(layout::BODY, leg_color);
        for (k, vis) in link.visual.iter().enumerate() {
            let o = &vis.origin;
            let c = [o.xyz[0] as f32, o.xyz[1] as f32, o.xyz[2] as f32];
            let q = quat(&UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]));
            let path = format!("/robot/{name}/visual{k}");
            match &vis.geometry {
                urdf_rs::Geometry::Box { size } => rec.log_static(
                    path,
                    &rerun::Boxes3D::from_centers_and_half_sizes([c], [[0.5 * size[0] as f32, 0.5 * size[1] as f32, 0.5 * size[2] as f32]]).with_quaternions([q]).with_colors([color]).with_fill_mode(rerun::FillMode::Solid),
                )?,
                urdf_rs::Geometry::Cylinder { radius, length } => {
                    rec.log_static(path, &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32]).with_centers([c]).with_quaternions([q]).with_colors([color]).with_fill_mode(rerun::FillMode::Solid))?
                }
                urdf_rs::Geometry::Sphere { radius } => rec.log_static(path, &rerun::Ellipsoids3D::from_centers_and_radii([c], [*radius as f32]).with_colors([color]).with_fill_mode(rerun::FillMode::Solid))?,
                urdf_rs::Geometry::Capsule { radius, length } => {
                    rec.log_static(path, &rerun::Capsules3D::from_lengths_and_radii([*length as f32], [*radius as f32]).with_translations([c]).with_quaternions([q]).with_colors([color]))?
                }
                _ => {}
            }
        }
    }
    Ok(())
}

/// The plotted series' names and colours: a leg's series in its colour.
fn log_series(rec: &RecordingStream, robot: &RobotModel, s_mu: f64) -> RecordingStreamResult<()> {
    for (li, l) in robot.legs.iter().enumerate() {
        rec.log_static(
            format!("/plots/normal/{}", l.name),
            &rerun::SeriesLines::new().with_names([format!("{} f_n simulated [N]", l.name), format!("{} f_n planned [N]", l.name)]).with_colors([leg_color(li), leg_tint(li, 0.6)]).with_widths([2.0, 1.5]),
        )?;
        rec.log_static(
            format!("/plots/friction/{}", l.name),
            &rerun::SeriesLines::new()
                .with_names([format!("{} μ_c = |f_t|/f_n", l.name), "μ".to_string(), format!("μ/S_μ (S_μ = {s_mu})")])
                .with_colors([leg_color(li), layout::REFERENCE, layout::PLAN]),
        )?;
        rec.log_static(format!("/contacts/{}/cone", l.name), &rerun::LineStrips3D::update_fields().with_colors([leg_tint(li, 0.4)]))?;
        rec.log_static(format!("/contacts/{}/force", l.name), &rerun::Arrows3D::update_fields().with_colors([leg_color(li)]))?;
        for (k, &j) in l.joints.iter().enumerate() {
            let joint = &robot.joints[j].name;
            rec.log_static(
                format!("/plots/torque/{joint}"),
                &rerun::SeriesLines::new().with_names([format!("|τ| {joint} [N·m]"), "limit [N·m]".to_string()]).with_colors([leg_tint(li, 0.25 * k as f32), layout::REFERENCE]),
            )?;
        }
    }
    rec.log_static("/plots/body_height", &rerun::SeriesLines::new().with_names(["body z [m]"]).with_colors([layout::BODY]))?;
    rec.log_static("/plots/safety", &rerun::SeriesLines::new().with_names(["S_τ achieved", "S_μ achieved"]).with_colors([rerun::Color::from_rgb(230, 90, 200), layout::PLAN]))?;
    Ok(())
}

/// The plans: stance footholds and forces; a climb's body path and footholds (their
/// labels are in the selection panel, drawn only where they cannot collide).
fn log_plan(rec: &RecordingStream, run: &View<'_>) -> RecordingStreamResult<()> {
    let (robot, stance) = (&run.setup.robot, &run.setup.stance);
    let (holds, names): (Vec<[f32; 3]>, Vec<String>) = stance.footholds.iter().enumerate().filter_map(|(li, f)| f.as_ref().map(|f| (p3(&f.contact), robot.legs[li].name.clone()))).unzip();
    let colors: Vec<rerun::Color> = stance.footholds.iter().enumerate().filter(|(_, f)| f.is_some()).map(|(li, _)| leg_color(li)).collect();
    rec.log_static("/plan/footholds", &rerun::Points3D::new(holds).with_radii([0.01]).with_colors(colors).with_labels(names).with_show_labels(false))?;
    let body = stance.body_pose.translation.vector;
    rec.log_static("/plan/body", &rerun::Points3D::new([v3(&body)]).with_radii([0.015]).with_colors([layout::PLAN]).with_labels(["planned body"]).with_show_labels(false))?;
    // The stance's planned forces, while the stance is all there is (a climb's feet move on).
    if let (Some(plan), TaskPlan::Hold) = (&stance.force_plan, &run.setup.task) {
        let origins: Vec<[f32; 3]> = plan.legs.iter().filter_map(|&l| stance.footholds[l].as_ref().map(|f| p3(&f.contact))).collect();
        let vectors: Vec<[f32; 3]> = plan.forces.iter().map(|f| v3(&(f * ARROW_PER_NEWTON as f64))).collect();
        rec.log_static("/plan/forces", &rerun::Arrows3D::from_vectors(vectors).with_origins(origins).with_colors([layout::PLAN]))?;
    }
    if let TaskPlan::Climb(climb) = &run.setup.task {
        // The posture plan: the body's path through its rounds and every foothold.
        let path: Vec<[f32; 3]> = climb.plan.rounds.iter().map(|r| r.body_position.map(|x| x as f32)).collect();
        rec.log_static("/plan/body_path", &rerun::LineStrips3D::new([path.clone()]).with_colors([layout::PLAN]))?;
        rec.log_static(
            "/plan/rounds",
            &rerun::Points3D::new(path).with_radii([0.012]).with_colors([layout::PLAN]).with_labels((0..climb.plan.rounds.len()).map(|j| format!("round {j}"))).with_show_labels(false),
        )?;
        let (feet, colors): (Vec<[f32; 3]>, Vec<rerun::Color>) =
            climb.plan.rounds.iter().flat_map(|r| r.feet.iter().zip(&climb.plan.legs).map(|(f, &l)| (f.map(|x| x as f32), leg_tint(l, 0.3)))).unzip();
        rec.log_static("/plan/climb_footholds", &rerun::Points3D::new(feet).with_radii([0.008]).with_colors(colors))?;
        if let Some(t) = &climb.transition {
            log_transition(rec, run, t)?;
        }
    }
    Ok(())
}

/// Which kind of surface a transition's foot is on, as a level of its contact-sequence
/// plot: the ground 0, an obstacle's top (a brick) 1, a wall 2; lifted −1.
fn surface_level(name: &str) -> f64 {
    if name.starts_with("ground") {
        0.0
    } else if name.ends_with("/top") {
        1.0
    } else {
        2.0
    }
}

/// A transition's plan (section 5.3): its footholds, and ahead on the `sim_time`
/// timeline the contact sequence (`/plots/contact/<leg>`: the surface level of each
/// foot, −1 while it swings), each lift instant's largest complementarity residual
/// (`/plots/complementarity`, eq 5.17b: contact distance × normal force, N·m) and one
/// event a round (`/events/transition`: what lifts, from where to where).
fn log_transition(rec: &RecordingStream, run: &View<'_>, t: &crate::tasks::climb::transition::TransitionStage) -> RecordingStreamResult<()> {
    let p = &t.plan;
    let (feet, (colors, labels)): (Vec<[f32; 3]>, (Vec<rerun::Color>, Vec<String>)) = p
        .rounds
        .iter()
        .enumerate()
        .flat_map(|(i, r)| r.feet.iter().enumerate().map(move |(f, x)| (x.map(|v| v as f32), (leg_tint(p.legs[f], 0.5), format!("round {i}: {} on {}", p.leg_names[f], p.region_name(i, f))))))
        .unzip();
    rec.log_static("/plan/transition_footholds", &rerun::Points3D::new(feet).with_radii([0.01]).with_colors(colors).with_labels(labels).with_show_labels(false))?;
    let start = run.setup.scenario.settle_time() + crate::tasks::climb::HOLD_BEFORE;
    let phases = &t.schedule.phases;
    let level = |i: usize, f: usize| surface_level(p.region_name(i, f));
    rec.set_duration_secs("sim_time", 0.0);
    for (f, name) in p.leg_names.iter().enumerate() {
        rec.log(format!("/plots/contact/{name}"), &rerun::Scalars::new([level(0, f)]))?;
    }
    for i in 1..p.rounds.len() {
        let round: Vec<_> = phases.iter().filter(|ph| ph.round == i).collect();
        let Some(first) = round.first() else { continue };
        let at = |kind: planners::control::gait::PhaseKind| round.iter().find(|ph| ph.kind == kind).map(|ph| start + ph.start);
        let lifted: Vec<usize> = (0..p.legs.len()).filter(|&f| p.rounds[i].lifted[f]).collect();
        rec.set_duration_secs("sim_time", start + first.start);
        let moves: Vec<String> = lifted.iter().map(|&f| format!("{} {} → {}", p.leg_names[f], p.region_name(i - 1, f), p.region_name(i, f))).collect();
        let text = if moves.is_empty() { format!("transition round {i}: the body moves, every foot down") } else { format!("transition round {i}: lift {}", moves.join(", ")) };
        rec.log("/events/transition", &rerun::TextLog::new(text.as_str()).with_level(rerun::TextLogLevel::INFO))?;
        let residual = p.rounds[i].complementarity.iter().fold(0.0, |a: f64, c| a.max(c.abs()));
        if let Some(lift) = at(planners::control::gait::PhaseKind::Lift) {
            rec.set_duration_secs("sim_time", lift);
            rec.log("/plots/complementarity", &rerun::Scalars::new([residual]))?;
            for &f in &lifted {
                rec.log(format!("/plots/contact/{}", p.leg_names[f]), &rerun::Scalars::new([-1.0]))?;
            }
        }
        if let Some(load) = at(planners::control::gait::PhaseKind::Load) {
            rec.set_duration_secs("sim_time", load);
            for &f in &lifted {
                rec.log(format!("/plots/contact/{}", p.leg_names[f]), &rerun::Scalars::new([level(i, f)]))?;
            }
        }
    }
    Ok(())
}

/// Where the camera starts: from the open side of the walls (along the body's x axis,
/// between the walls), a little above the body, looking at it; it follows the body.
fn eye(run: &View<'_>) -> rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D {
    let body = run.setup.stance.body_pose;
    let target = Point3::from(body.translation.vector);
    let forward = body.rotation * Vector3::x();
    let eye = target + forward * 1.6 + Vector3::z() * 0.7;
    rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D::new()
        .with_kind(rerun::external::re_sdk_types::blueprint::components::Eye3DKind::Orbital)
        .with_position(p3(&eye))
        .with_look_target(p3(&target))
        .with_eye_up([0.0, 0.0, 1.0])
        .with_tracking_entity("/robot/body")
}

/// The scene beside the plots: per-leg normal force vs plan and friction use (tabs of
/// grids), torques; below, body height and safety factors, and the event log.
fn layout_of(run: &View<'_>) -> Node {
    let legs = &run.setup.robot.legs;
    let per_leg = |what: &str, title: &str| {
        Node::grid(title, legs.iter().map(|l| Node::time_series(&format!("{} {what}", l.name), &[&format!("/plots/{what}/{}", l.name)])).collect())
    };
    let scene = Node::spatial3d("scene", &["/world/**", "/robot/**", "/contacts/**", "/plan/**", "/failures/**"]).with_property("EyeControls3D", &eye(run));
    Node::horizontal(
        vec![0.55, 0.45],
        vec![
            scene,
            Node::vertical(
                vec![0.55, 0.25, 0.2],
                vec![
                    Node::tabs({
                        let mut tabs = vec![
                            per_leg("normal", "normal force: simulated vs planned"),
                            per_leg("friction", "friction: μ_c vs μ/S_μ"),
                            Node::time_series("joint torque vs limit", &["/plots/torque/**"]),
                        ];
                        // Each gripper's shear against its capacity (adhesion limit plus
                        // friction) while it holds.
                        if !run.setup.robot.grippers.is_empty() {
                            tabs.push(Node::time_series("grasps: shear vs adhesion limit + friction", &["/grasps/**"]));
                        }
                        // A transition's contact sequence: each foot's surface (ground 0,
                        // brick 1, wall 2, swinging −1) and the complementarity residuals.
                        if matches!(&run.setup.task, TaskPlan::Climb(c) if c.transition.is_some()) {
                            tabs.push(Node::time_series("contact sequence: ground 0, brick 1, wall 2, lifted −1", &["/plots/contact/**", "/plots/complementarity"]));
                        }
                        tabs
                    }),
                    Node::time_series("body height and safety factors", &["/plots/body_height", "/plots/safety"]),
                    Node::text_log("events", "/events"),
                ],
            ),
        ],
    )
}
