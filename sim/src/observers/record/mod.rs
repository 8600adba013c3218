//! Streams a run's visual state to Rerun (the live viewer or an .rrd file), on the
//! `sim_time` timeline in seconds. Built only with the `rerun` feature; with recording
//! off nothing is built or logged.
//!
//! The recording is named after its scenario and seed and carries the scenario, robot,
//! chimney version and git revision as properties. Entities: `/world/...` (wall
//! outlines, steps, obstacles, friction patches coloured by μ, static), `/robot/<link>`
//! (URDF visuals in their leg's colour, static, moved by a transform each logged step;
//! `/robot/body/activity`: what the task is doing, labelled at the body),
//! `/contacts/<leg>/{force,cone}` (force arrows and friction cones, shrunk by S_μ when a
//! force plan is present), `/plan/...` (planned footholds and forces, body path),
//! `/plots/normal/<leg>` (simulated and planned normal force), `/plots/friction/<leg>`
//! (μ_c, μ and μ/S_μ), `/plots/torque/<joint>` (|τ| and its limit),
//! `/plots/body_height`, `/plots/safety` (S_τ and S_μ achieved), `/events` (phases,
//! failures), `/events/gait` (a climb's phases), `/failures/<kind>` (where each failure
//! happened); a transition's `/plan/transition_footholds`, `/plots/contact/<leg>` (its
//! contact sequence), `/plots/complementarity` and `/events/transition`. Colours and the layout: [`layout`].

pub mod layout;
mod scene;
pub mod sweep;

use super::{Observer, View};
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

    /// A recording stream to this sink, `name`d, with `properties` (name, text).
    pub fn open(&self, id: &str, name: &str, properties: &[(&'static str, String)]) -> Result<RecordingStream, rerun::RecordingStreamError> {
        // Rows arrive in batches (`send_columns` about once a second): let the batcher wake
        // once a second instead of every 8 ms.
        let batching = rerun::log::ChunkBatcherConfig { flush_tick: std::time::Duration::from_secs(1), ..rerun::log::ChunkBatcherConfig::DEFAULT };
        // A fixed id (so two recordings of one scenario compare in the viewer) stops the
        // builder from sending the recording's name: ask for it back.
        let builder = RecordingStreamBuilder::new(APP_ID).recording_id(id).send_properties(true).recording_name(name).batcher_config(batching);
        let rec = match self {
            Sink::File(p) => builder.save(p)?,
            Sink::Spawn => builder.spawn()?,
            Sink::Connect(None) => builder.connect_grpc()?,
            Sink::Connect(Some(url)) => builder.connect_grpc_opts(url.clone())?,
        };
        rec.set_log_time_enabled(false);
        let mut values = rerun::AnyValues::default();
        for (k, v) in properties {
            values = values.with_component::<rerun::components::Text>(*k, [v.as_str()]);
        }
        rec.send_property("chimney", &values)?;
        Ok(rec)
    }
}

/// The application id of every chimney recording.
pub const APP_ID: &str = "chimney";

/// What every recording says of the build: chimney's version and git revision.
pub fn build_properties() -> [(&'static str, String); 2] {
    [("version", env!("CARGO_PKG_VERSION").to_owned()), ("git_revision", env!("CHIMNEY_GIT_REVISION").to_owned())]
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

/// Rows buffered for `send_columns`: link transforms and every plotted series, sent
/// about once a second of sim time (row-by-row logging cost 12 % of run time at 60 Hz).
#[derive(Default)]
struct Columns {
    times: Vec<f64>,
    /// Per link: translations and rotations.
    transforms: Vec<(Vec<[f32; 3]>, Vec<rerun::Quaternion>)>,
    /// Per series entity (path, values per row, values), in [`Series`] order.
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

/// Where each plotted series sits in [`Columns::scalars`]: per leg normal force (2
/// values) and friction (3), per joint torque (2), then body height (1), safety (2).
struct Series {
    legs: usize,
    joints: usize,
}

impl Series {
    fn normal(&self, leg: usize) -> usize {
        leg
    }
    fn friction(&self, leg: usize) -> usize {
        self.legs + leg
    }
    fn torque(&self, joint: usize) -> usize {
        2 * self.legs + joint
    }
    fn body_height(&self) -> usize {
        2 * self.legs + self.joints
    }
    fn safety(&self) -> usize {
        2 * self.legs + self.joints + 1
    }
}

/// Logged rows buffered before they are sent.
const ROWS_PER_SEND: usize = 64;

/// The recorder of one run.
pub struct Recorder {
    rec: RecordingStream,
    every: u64,
    events_seen: usize,
    /// Grasp events logged so far.
    grasps_seen: usize,
    phase: &'static str,
    /// The task's activity last logged.
    activity: Option<usize>,
    /// The friction safety factor the force planner keeps (the drawn cones are μ/S_μ).
    s_mu: f64,
    links: Vec<String>,
    legs: Vec<String>,
    series: Series,
    columns: Columns,
}

impl Recorder {
    /// Opens the sink, logs the static scene and the layout; `rate` is in Hz of sim time.
    pub fn new(sink: &Sink, rate: f64, run: &View<'_>) -> Result<Self, SimError> {
        let (sc, robot) = (&run.setup.scenario, &run.setup.robot);
        let err = |e: rerun::RecordingStreamError| SimError::field(sc, "--rerun", e.to_string());
        let mut properties = vec![("scenario", sc.name.clone()), ("scenario_file", sc.path.display().to_string()), ("robot", robot.name.clone()), ("seed", sc.seed.to_string())];
        properties.extend(build_properties());
        let rec = sink.open(&format!("chimney-{}-{}", sc.name, sc.seed), &format!("{} (seed {})", sc.name, sc.seed), &properties).map_err(err)?;
        let every = ((1.0 / rate) / sc.physics.dt).round().max(1.0) as u64;
        let s_mu = crate::stance::force_settings(sc.stance.force_plan.as_ref(), sc.physics.gravity).s_mu.max(1.0);
        let links = run.physics.robot.link_names.clone();
        let series = Series { legs: robot.legs.len(), joints: robot.joints.len() };
        let mut scalars: Vec<(String, usize, Vec<f64>)> = robot.legs.iter().map(|l| (format!("/plots/normal/{}", l.name), 2, Vec::new())).collect();
        scalars.extend(robot.legs.iter().map(|l| (format!("/plots/friction/{}", l.name), 3, Vec::new())));
        scalars.extend(robot.joints.iter().map(|j| (format!("/plots/torque/{}", j.name), 2, Vec::new())));
        scalars.push(("/plots/body_height".into(), 1, Vec::new()));
        scalars.push(("/plots/safety".into(), 2, Vec::new()));
        let columns = Columns {
            scalars,
            transforms: vec![(Vec::new(), Vec::new()); links.len()],
            arrows: vec![(Vec::new(), Vec::new(), Vec::new()); series.legs],
            cones: vec![(Vec::new(), Vec::new()); series.legs],
            ..Default::default()
        };
        let legs = robot.legs.iter().map(|l| l.name.clone()).collect();
        let mut r = Recorder { rec, every, events_seen: 0, grasps_seen: 0, phase: "", activity: None, s_mu, links, legs, series, columns };
        scene::log_static(&r.rec, run, s_mu).map_err(err)?;
        r.log(run);
        Ok(r)
    }

    /// Logs the run's state if this step is on the logging grid; events every step.
    fn log(&mut self, run: &View<'_>) {
        let t = run.physics.time;
        self.log_events(run);
        if !run.steps.is_multiple_of(self.every) {
            return;
        }
        self.columns.times.push(t);
        for (k, h) in run.physics.robot.links.iter().enumerate() {
            let pose = run.physics.pose_of(*h);
            let (tr, q) = &mut self.columns.transforms[k];
            tr.push(v3(&pose.translation.vector));
            q.push(quat(&pose.rotation));
        }
        let planned = run.task.planned_forces(t);
        let mut s_mu = f64::INFINITY;
        for (i, (c, centre)) in run.feet.iter().enumerate() {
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
            let plan = planned.and_then(|p| p.iter().find(|f| f.leg == i));
            let planned_normal = plan.map_or(f64::NAN, |f| f.force.dot(&f.normal));
            let mu = plan.map_or(c.mu, |f| f.mu);
            self.columns.scalars[self.series.normal(i)].2.extend([c.normal_force, planned_normal]);
            self.columns.scalars[self.series.friction(i)].2.extend([c.friction_used(), mu, mu / self.s_mu]);
        }
        let mut s_tau = f64::INFINITY;
        for (j, s) in run.servos.iter().enumerate() {
            let tau = s.torque().abs();
            s_tau = s_tau.min(s.law.torque_max / tau.max(1e-9));
            self.columns.scalars[self.series.torque(j)].2.extend([tau, s.law.torque_max]);
        }
        self.columns.scalars[self.series.body_height()].2.push(run.physics.body_pose().translation.z);
        self.columns.scalars[self.series.safety()].2.extend([s_tau.min(20.0), s_mu.min(20.0)]);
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
                let text = run.task.describe(k);
                let _ = self.rec.log("/events/gait", &rerun::TextLog::new(text.as_str()).with_level(rerun::TextLogLevel::DEBUG));
                // The current activity, labelled where the robot is (it moves with the body).
                let _ = self.rec.log("/robot/body/activity", &rerun::Points3D::new([[0.0, 0.0, 0.12]]).with_radii([0.004]).with_colors([layout::PLAN]).with_labels([text]));
            }
        }
        // Grasps: each event where it happened (the gripper's grasp point), and while a
        // gripper holds, its shear against its capacity.
        for e in &run.grasping.events[self.grasps_seen..] {
            self.rec.set_duration_secs("sim_time", e.time);
            let (text, level) = match &e.kind {
                crate::grasp::GraspEventKind::Grasped { hold, limit, cautious, .. } => (format!("{} grasped {hold}: adhesion limit {limit:.1} N (planners count on {cautious:.1})", e.gripper), rerun::TextLogLevel::INFO),
                crate::grasp::GraspEventKind::Missed { reason } => (format!("{} missed: {reason}", e.gripper), rerun::TextLogLevel::WARN),
                crate::grasp::GraspEventKind::Released { hold } => (format!("{} let go of {hold}", e.gripper), rerun::TextLogLevel::INFO),
                crate::grasp::GraspEventKind::Failed { hold, reason, .. } => (format!("{} lost {hold}: {reason}", e.gripper), rerun::TextLogLevel::ERROR),
            };
            let _ = self.rec.log("/events/grasps", &rerun::TextLog::new(text.as_str()).with_level(level));
        }
        self.grasps_seen = run.grasping.events.len();
        if run.steps.is_multiple_of(self.every) {
            for (g, d) in run.setup.robot.grippers.iter().zip(&run.grasping.demand) {
                if let Some((shear, capacity)) = d {
                    self.rec.set_duration_secs("sim_time", t);
                    let _ = self.rec.log(format!("/grasps/{}", run.setup.robot.legs[g.leg].name), &rerun::Scalars::new([*shear, *capacity]));
                }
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
        let body = run.physics.body_pose().translation.vector;
        for f in &run.failures[self.events_seen..] {
            self.rec.set_duration_secs("sim_time", f.time);
            let text = format!("{:?}: {}", f.kind, f.detail);
            let _ = self.rec.log("/events", &rerun::TextLog::new(text.as_str()).with_level(rerun::TextLogLevel::ERROR));
            // Where it happened, in the scene: the body's position then.
            let _ = self.rec.log(format!("/failures/{:?}", f.kind), &rerun::Points3D::new([v3(&body)]).with_radii([0.03]).with_colors([layout::FAILURE]).with_labels([text]));
        }
        self.events_seen = run.failures.len();
    }
}

impl Observer for Recorder {
    fn observe(&mut self, view: &View<'_>) {
        self.log(view);
    }

    /// Sends what is buffered, logs the outcome (and the failures judged at the end, such
    /// as a climb's), and writes everything out (the .rrd footer).
    fn finish(mut self: Box<Self>, result: &crate::RunResult) {
        self.send_columns();
        let o = &result.outcome;
        for f in &o.failures[self.events_seen.min(o.failures.len())..] {
            self.rec.set_duration_secs("sim_time", f.time);
            let _ = self.rec.log("/events", &rerun::TextLog::new(format!("{:?}: {}", f.kind, f.detail)).with_level(rerun::TextLogLevel::ERROR));
        }
        self.rec.set_duration_secs("sim_time", result.sim_time);
        let verdict = if o.success { format!("SUCCESS: {}", o.reason) } else { format!("FAILURE: {}", o.reason) };
        let _ = self.rec.log("/events", &rerun::TextLog::new(verdict).with_level(if o.success { rerun::TextLogLevel::INFO } else { rerun::TextLogLevel::ERROR }));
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
