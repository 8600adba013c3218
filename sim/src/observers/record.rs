//! Streams a run's visual state to Rerun (the live viewer or an .rrd file), on the
//! `sim_time` timeline in seconds. Built only with the `rerun` feature; with recording
//! off nothing is built or logged.
//!
//! Entities: `/world/...` (walls, steps, obstacles, friction patches coloured by μ,
//! static), `/robot/<link>` (URDF visuals, static, moved by a transform each logged
//! step), `/contacts/<leg>/{force,cone}` (force arrows and friction cones, shrunk by S_μ
//! when a force plan is present), `/plan/...` (planned footholds and forces, body pose),
//! `/plots/torque/<joint>` (|τ| and its limit), `/plots/friction/<leg>` (μ_c and μ),
//! `/plots/body_height`, `/plots/safety` (S_τ and S_μ achieved), `/events` (phases,
//! slips, over-torque, falls).

use super::{Observer, View};
use crate::tasks::TaskPlan;
use crate::SimError;
use nalgebra::{Point3, UnitQuaternion, Vector3};
use rerun::{RecordingStream, RecordingStreamBuilder};
use std::path::PathBuf;

/// Where the recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Sink {
    /// An .rrd file.
    File(PathBuf),
    /// Start the `rerun` viewer (from `pip install rerun-sdk==0.36.3`) and stream to it.
    Spawn,
    /// Stream to a running viewer (default URL when `None`).
    Connect(Option<String>),
}

impl Sink {
    /// Parses `--rerun`: `out.rrd`, `spawn`, `connect` or `connect=URL`.
    pub fn parse(s: &str) -> Result<Sink, String> {
        match s {
            "spawn" => Ok(Sink::Spawn),
            "connect" => Ok(Sink::Connect(None)),
            _ if s.starts_with("connect=") => Ok(Sink::Connect(Some(s["connect=".len()..].to_owned()))),
            _ if s.ends_with(".rrd") => Ok(Sink::File(PathBuf::from(s))),
            _ => Err(format!("`{s}` is not a sink: give a file ending in .rrd, `spawn`, `connect` or `connect=URL`")),
        }
    }
}

/// Length of a force arrow per newton, m/N.
const ARROW_PER_NEWTON: f32 = 0.004;
/// Height of a drawn friction cone, m.
const CONE_HEIGHT: f64 = 0.06;

fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}
fn p3(p: &Point3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}
fn quat(q: &UnitQuaternion<f64>) -> rerun::Quaternion {
    let c = q.coords; // i, j, k, w
    rerun::Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32])
}
/// Red (μ = 0) to green (μ ≥ 1.2).
fn mu_color(mu: f64) -> rerun::Color {
    let s = (mu / 1.2).clamp(0.0, 1.0);
    rerun::Color::from_rgb((230.0 * (1.0 - s)) as u8, (200.0 * s) as u8, 60)
}

/// Rows buffered for `send_columns`: link transforms and every plotted series, sent
/// about once a second of sim time (row-by-row logging cost 12 % of run time at 60 Hz).
#[derive(Default)]
struct Columns {
    times: Vec<f64>,
    /// Per link: translations and rotations.
    transforms: Vec<(Vec<[f32; 3]>, Vec<rerun::Quaternion>)>,
    /// Per series entity (path, values per row, values), in a fixed order: the feet's
    /// friction, the joints' torque, body height, safety factors.
    scalars: Vec<(String, usize, Vec<f64>)>,
    /// Per leg: force arrows (vector, origin) and cone strips, with instances per row
    /// (0 rows while the foot is off the wall).
    arrows: Vec<ArrowColumns>,
    cones: Vec<ConeColumns>,
}

/// Force arrows of one foot: vectors, origins, instances per row.
type ArrowColumns = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<usize>);
/// Friction-cone strips of one foot and strips per row.
type ConeColumns = (Vec<Vec<[f32; 3]>>, Vec<usize>);

/// Logged rows buffered before they are sent.
const ROWS_PER_SEND: usize = 64;

/// The recorder of one run.
pub struct Recorder {
    rec: RecordingStream,
    every: u64,
    events_seen: usize,
    phase: &'static str,
    /// The task's activity last logged.
    activity: Option<usize>,
    s_mu: f64,
    links: Vec<String>,
    legs: Vec<String>,
    columns: Columns,
}

impl Recorder {
    /// Opens the sink, logs the static scene and the layout; `rate` is in Hz of sim time.
    pub fn new(sink: &Sink, rate: f64, run: &View<'_>) -> Result<Self, SimError> {
        let sc = &run.setup.scenario;
        // Rows arrive in batches (`send_columns` about once a second): let the batcher wake
        // once a second instead of every 8 ms.
        let batching = rerun::log::ChunkBatcherConfig { flush_tick: std::time::Duration::from_secs(1), ..rerun::log::ChunkBatcherConfig::DEFAULT };
        let builder = RecordingStreamBuilder::new("chimney").recording_id(format!("chimney-{}-{}", sc.name, sc.seed)).batcher_config(batching);
        let err = |e: rerun::RecordingStreamError| SimError::field(sc, "--rerun", e.to_string());
        let rec = match sink {
            Sink::File(p) => builder.save(p).map_err(err)?,
            Sink::Spawn => builder.spawn().map_err(err)?,
            Sink::Connect(None) => builder.connect_grpc().map_err(err)?,
            Sink::Connect(Some(url)) => builder.connect_grpc_opts(url.clone()).map_err(err)?,
        };
        rec.set_log_time_enabled(false);
        let dt = sc.physics.dt;
        let every = ((1.0 / rate) / dt).round().max(1.0) as u64;
        let s_mu = run.setup.stance.force_plan.as_ref().map_or(1.0, |p| p.s_mu.max(1.0));
        let links = run.physics.link_names.clone();
        let legs = run.setup.robot.legs.len();
        let robot = &run.setup.robot;
        let mut scalars: Vec<(String, usize, Vec<f64>)> = robot.legs.iter().map(|l| (format!("/plots/friction/{}", l.name), 2, Vec::new())).collect();
        scalars.extend(robot.joints.iter().map(|j| (format!("/plots/torque/{}", j.name), 2, Vec::new())));
        scalars.push(("/plots/body_height".into(), 1, Vec::new()));
        scalars.push(("/plots/safety".into(), 2, Vec::new()));
        let columns = Columns {
            scalars,
            transforms: vec![(Vec::new(), Vec::new()); links.len()],
            arrows: vec![(Vec::new(), Vec::new(), Vec::new()); legs],
            cones: vec![(Vec::new(), Vec::new()); legs],
            ..Default::default()
        };
        let leg_names = run.setup.robot.legs.iter().map(|l| l.name.clone()).collect();
        let mut r = Recorder { rec, every, events_seen: 0, phase: "", activity: None, s_mu, links, legs: leg_names, columns };
        r.log_static(run).map_err(err)?;
        r.log(run);
        Ok(r)
    }

    fn log_static(&mut self, run: &View<'_>) -> rerun::RecordingStreamResult<()> {
        let rec = &self.rec;
        rec.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
        let world = &run.setup.world;
        for w in &world.walls {
            let Some(face) = w.face() else { continue };
            let centre = face.point(0.0, 0.5 * face.height, -0.5 * w.thickness);
            let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[face.u, face.v, face.normal]));
            rec.log_static(
                format!("/world/walls/{}", w.name),
                &rerun::Boxes3D::from_centers_and_half_sizes([p3(&centre)], [[0.5 * face.width as f32, 0.5 * face.height as f32, 0.5 * w.thickness as f32]])
                    .with_quaternions([quat(&rot)])
                    .with_colors([mu_color(w.mu)])
                    .with_labels([format!("{} μ={}", w.name, w.mu)]),
            )?;
        }
        for (i, p) in world.patches.iter().enumerate() {
            let Some(wi) = world.wall_index(&p.wall) else { continue };
            let Some(face) = world.walls[wi].face() else { continue };
            let centre = face.point(0.5 * (p.u[0] + p.u[1]), 0.5 * (p.v[0] + p.v[1]), 0.001);
            let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[face.u, face.v, face.normal]));
            rec.log_static(
                format!("/world/patches/{i}"),
                &rerun::Boxes3D::from_centers_and_half_sizes([p3(&centre)], [[0.5 * (p.u[1] - p.u[0]) as f32, 0.5 * (p.v[1] - p.v[0]) as f32, 0.001]])
                    .with_quaternions([quat(&rot)])
                    .with_colors([mu_color(p.mu)])
                    .with_labels([format!("μ={}", p.mu)]),
            )?;
        }
        for (i, s) in world.steps.iter().enumerate() {
            let Some((centre, half, face)) = s.placement(world) else { continue };
            let rot = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_basis_unchecked(&[face.u, face.v, face.normal]));
            rec.log_static(format!("/world/steps/{i}"), &rerun::Boxes3D::from_centers_and_half_sizes([p3(&centre)], [half.map(|h| h as f32)]).with_quaternions([quat(&rot)]))?;
        }
        for o in &world.obstacles {
            let iso = o.pose.isometry();
            rec.log_static(
                format!("/world/obstacles/{}", o.name),
                &rerun::Boxes3D::from_centers_and_half_sizes([v3(&iso.translation.vector)], [o.size.map(|s| 0.5 * s as f32)]).with_quaternions([quat(&iso.rotation)]),
            )?;
        }
        // Robot links: the URDF visuals in each link's frame.
        for name in &run.physics.link_names {
            let Some(link) = run.setup.robot.urdf.links.iter().find(|l| &l.name == name) else { continue };
            for (k, vis) in link.visual.iter().enumerate() {
                let o = &vis.origin;
                let c = [o.xyz[0] as f32, o.xyz[1] as f32, o.xyz[2] as f32];
                let q = quat(&UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]));
                let path = format!("/robot/{name}/visual{k}");
                let grey = rerun::Color::from_rgb(120, 130, 150);
                match &vis.geometry {
                    urdf_rs::Geometry::Box { size } => rec.log_static(path, &rerun::Boxes3D::from_centers_and_half_sizes([c], [[0.5 * size[0] as f32, 0.5 * size[1] as f32, 0.5 * size[2] as f32]]).with_quaternions([q]).with_colors([grey]))?,
                    urdf_rs::Geometry::Cylinder { radius, length } => rec.log_static(path, &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32]).with_centers([c]).with_quaternions([q]).with_colors([grey]))?,
                    urdf_rs::Geometry::Sphere { radius } => rec.log_static(path, &rerun::Ellipsoids3D::from_centers_and_radii([c], [*radius as f32]).with_colors([rerun::Color::from_rgb(40, 40, 40)]))?,
                    urdf_rs::Geometry::Capsule { radius, length } => rec.log_static(path, &rerun::Capsules3D::from_lengths_and_radii([*length as f32], [*radius as f32]).with_translations([c]).with_quaternions([q]))?,
                    _ => {}
                }
            }
        }
        // Plot styles.
        for j in &run.setup.robot.joints {
            rec.log_static(format!("/plots/torque/{}", j.name), &rerun::SeriesLines::new().with_names(["|torque| [N·m]", "limit [N·m]"]))?;
        }
        for l in &run.setup.robot.legs {
            rec.log_static(format!("/plots/friction/{}", l.name), &rerun::SeriesLines::new().with_names(["μ_c = |f_t|/f_n", "μ"]))?;
            rec.log_static(format!("/contacts/{}/cone", l.name), &rerun::LineStrips3D::update_fields().with_colors([rerun::Color::from_rgb(80, 160, 255)]))?;
        }
        rec.log_static("/plots/body_height", &rerun::SeriesLines::new().with_names(["body z [m]"]))?;
        rec.log_static("/plots/safety", &rerun::SeriesLines::new().with_names(["S_τ", "S_μ"]))?;
        // Plan overlays.
        let holds: Vec<[f32; 3]> = run.setup.stance.footholds.iter().flatten().map(|f| p3(&f.contact)).collect();
        rec.log_static("/plan/footholds", &rerun::Points3D::new(holds.clone()).with_radii([0.01]).with_colors([rerun::Color::from_rgb(250, 200, 0)]))?;
        let body = run.setup.stance.body_pose.translation.vector;
        rec.log_static("/plan/body", &rerun::Points3D::new([v3(&body)]).with_radii([0.015]).with_labels(["planned body"]))?;
        if let Some(plan) = &run.setup.stance.force_plan {
            let origins: Vec<[f32; 3]> = plan.legs.iter().filter_map(|&l| run.setup.stance.footholds[l].as_ref().map(|f| p3(&f.contact))).collect();
            let vectors: Vec<[f32; 3]> = plan.forces.iter().map(|f| v3(&(f * ARROW_PER_NEWTON as f64))).collect();
            rec.log_static("/plan/forces", &rerun::Arrows3D::from_vectors(vectors).with_origins(origins).with_colors([rerun::Color::from_rgb(250, 200, 0)]))?;
        }
        if let TaskPlan::Climb(climb) = &run.setup.task {
            // The posture plan: the body's path through its rounds and every foothold.
            let path: Vec<[f32; 3]> = climb.plan.rounds.iter().map(|r| r.body_position.map(|x| x as f32)).collect();
            rec.log_static("/plan/body_path", &rerun::LineStrips3D::new([path.clone()]).with_colors([rerun::Color::from_rgb(250, 200, 0)]))?;
            rec.log_static("/plan/rounds", &rerun::Points3D::new(path).with_radii([0.012]).with_labels((0..climb.plan.rounds.len()).map(|j| format!("round {j}"))))?;
            let feet: Vec<[f32; 3]> = climb.plan.rounds.iter().flat_map(|r| r.feet.iter().map(|f| f.map(|x| x as f32))).collect();
            rec.log_static("/plan/climb_footholds", &rerun::Points3D::new(feet).with_radii([0.008]).with_colors([rerun::Color::from_rgb(250, 140, 0)]))?;
        }
        // The layout: the 3D view beside torque, feet and the events.
        use rerun::blueprint::{Blueprint, BlueprintActivation, Horizontal, Spatial3DView, TextLogView, TimeSeriesView, Vertical};
        let bp = Blueprint::new(Horizontal::new([
            Spatial3DView::new("scene").with_origin("/").with_contents(["/world/**", "/robot/**", "/contacts/**", "/plan/**"]).into(),
            Vertical::new([
                TimeSeriesView::new("joint torque vs limit").with_origin("/plots/torque").into(),
                TimeSeriesView::new("feet: μ_c vs μ").with_origin("/plots/friction").into(),
                TimeSeriesView::new("body height and safety factors").with_contents(["/plots/body_height", "/plots/safety"]).into(),
                TextLogView::new("events").with_origin("/events").into(),
            ])
            .into(),
        ]));
        bp.send(rec, BlueprintActivation { make_active: true, make_default: true })?;
        Ok(())
    }

    /// Logs the run's state if this step is on the logging grid; events every step.
    fn log(&mut self, run: &View<'_>) {
        let t = run.physics.time;
        self.log_events(run);
        if !run.steps.is_multiple_of(self.every) {
            return;
        }
        self.columns.times.push(t);
        for (k, h) in run.physics.links.iter().enumerate() {
            let pose = run.physics.pose_of(*h);
            let (tr, q) = &mut self.columns.transforms[k];
            tr.push(v3(&pose.translation.vector));
            q.push(quat(&pose.rotation));
        }
        let feet = run.feet;
        let mut s_mu = f64::INFINITY;
        let legs = feet.len();
        for (i, (c, centre)) in feet.iter().enumerate() {
            let leg = &run.setup.robot.legs[i];
            let (vectors, origins, n_arrows) = &mut self.columns.arrows[i];
            let (strips, n_strips) = &mut self.columns.cones[i];
            if c.in_contact() {
                let n = Vector3::from(c.normal);
                let point = centre - n * leg.kinematics.foot_radius;
                vectors.push(v3(&(c.force() * ARROW_PER_NEWTON as f64)));
                origins.push(p3(&point));
                n_arrows.push(1);
                let cone = cone(&point, &n, c.mu / self.s_mu);
                n_strips.push(cone.len());
                strips.extend(cone);
                s_mu = s_mu.min(planners::force::friction_safety(&c.force(), &n, c.mu));
            } else {
                n_arrows.push(0);
                n_strips.push(0);
            }
            self.columns.scalars[i].2.extend([c.friction_used(), c.mu]);
        }
        let mut s_tau = f64::INFINITY;
        for (j, s) in run.servos.iter().enumerate() {
            let tau = s.torque().abs();
            s_tau = s_tau.min(s.law.torque_max / tau.max(1e-9));
            self.columns.scalars[legs + j].2.extend([tau, s.law.torque_max]);
        }
        let n = self.columns.scalars.len();
        self.columns.scalars[n - 2].2.push(run.physics.body_pose().translation.z);
        self.columns.scalars[n - 1].2.extend([s_tau.min(20.0), s_mu.min(20.0)]);
        if self.columns.times.len() >= ROWS_PER_SEND {
            self.send_columns();
        }
    }

    /// Sends the buffered rows as columns on the `sim_time` timeline.
    fn send_columns(&mut self) {
        let c = &mut self.columns;
        if c.times.is_empty() {
            return;
        }
        let time = || rerun::TimeColumn::new_duration_secs("sim_time", c.times.iter().copied());
        for (name, (tr, q)) in self.links.iter().zip(c.transforms.iter_mut()) {
            let t = rerun::Transform3D::update_fields().with_many_translation(std::mem::take(tr)).with_many_quaternion(std::mem::take(q));
            if let Ok(cols) = t.columns_of_unit_batches() {
                let _ = self.rec.send_columns(format!("/robot/{name}"), [time()], cols);
            }
        }
        for (leg, ((vectors, origins, n_arrows), (strips, n_strips))) in self.legs.iter().zip(c.arrows.iter_mut().zip(c.cones.iter_mut())) {
            let a = rerun::Arrows3D::from_vectors(std::mem::take(vectors)).with_origins(std::mem::take(origins));
            if let Ok(cols) = a.columns(std::mem::take(n_arrows)) {
                let _ = self.rec.send_columns(format!("/contacts/{leg}/force"), [time()], cols);
            }
            let l = rerun::LineStrips3D::new(std::mem::take(strips));
            if let Ok(cols) = l.columns(std::mem::take(n_strips)) {
                let _ = self.rec.send_columns(format!("/contacts/{leg}/cone"), [time()], cols);
            }
        }
        let rows = c.times.len();
        for (path, per_row, values) in c.scalars.iter_mut() {
            let s = rerun::Scalars::new(std::mem::take(values));
            if let Ok(cols) = s.columns(std::iter::repeat_n(*per_row, rows)) {
                let _ = self.rec.send_columns(path.clone(), [time()], cols);
            }
        }
        c.times.clear();
    }

    fn log_events(&mut self, run: &View<'_>) {
        let st = &run.setup.scenario.stance;
        let t = run.physics.time;
        let phase = if t < st.push_ramp { "push: feet pushed into the walls, body held" } else if t < st.push_ramp + st.release { "release: the walls take the weight" } else { "hold" };
        let k = run.task.activity(t);
        if k != self.activity {
            self.activity = k;
            if let Some(k) = k {
                self.rec.set_duration_secs("sim_time", t);
                let _ = self.rec.log("/events/gait", &rerun::TextLog::new(run.task.describe(k)).with_level(rerun::TextLogLevel::DEBUG));
            }
        }
        let new_failures = run.failures.len() > self.events_seen;
        if phase == self.phase && !new_failures {
            return;
        }
        self.rec.set_duration_secs("sim_time", t);
        if phase != self.phase {
            self.phase = phase;
            let _ = self.rec.log("/events", &rerun::TextLog::new(phase).with_level(rerun::TextLogLevel::INFO));
        }
        let failures = run.failures;
        for f in &failures[self.events_seen..] {
            let _ = self.rec.log("/events", &rerun::TextLog::new(format!("{:?}: {}", f.kind, f.detail)).with_level(rerun::TextLogLevel::WARN));
        }
        self.events_seen = failures.len();
    }

}

impl Observer for Recorder {
    fn observe(&mut self, view: &View<'_>) {
        self.log(view);
    }

    /// Sends what is buffered and writes everything out (the .rrd footer).
    fn finish(mut self: Box<Self>) {
        self.send_columns();
        let _ = self.rec.flush_blocking();
    }
}

/// Eight lines from the contact point around the friction cone of half-angle atan(μ).
fn cone(point: &Point3<f64>, n: &Vector3<f64>, mu: f64) -> Vec<Vec<[f32; 3]>> {
    let t1 = n.cross(&if n.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() }).normalize();
    let t2 = n.cross(&t1);
    (0..8)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 8.0;
            let tip = point + (n + (t1 * a.cos() + t2 * a.sin()) * mu) * CONE_HEIGHT;
            vec![p3(point), p3(&tip)]
        })
        .collect()
}
