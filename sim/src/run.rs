//! The scenario loop: load, place the stance, step with the servos in the loop,
//! measure, judge. A [`Setup`] (robot, world, scenario) is constant and can feed many
//! runs; each run builds its own [`Physics`] state.

use crate::metrics::{Failure, FailureKind, FootMetrics, JointMetrics, Monitor};
use crate::physics::{BuildOptions, Physics};
use crate::sensors::{self, BodyState, FootContact};
use crate::servo::Servo;
use crate::dynamixel::hardware::RobotHardware;
use crate::dynamixel::BusSettings;
use crate::stance::{plan_stance, StancePlan};
use planners::control::climb::ClimbController;
use planners::control::gait::PhaseKind;
use planners::control::stance::StanceController;
use crate::climb::{ClimbMetrics, ClimbPlan, InstantRecord};
use crate::SimError;
use robots::RobotModel;
use serde::Serialize;
use std::path::Path;
use worlds::{Scenario, World};

/// Everything a run needs, loaded and validated: constant for the life of the run.
#[derive(Debug, Clone)]
pub struct Setup {
    pub scenario: Scenario,
    pub robot: RobotModel,
    pub world: World,
}

impl Setup {
    /// Loads a scenario file and the robot and world it names.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, SimError> {
        Self::from_scenario(Scenario::load(path)?)
    }

    pub fn from_scenario(scenario: Scenario) -> Result<Self, SimError> {
        let robot_path = robots::find_robot(&scenario.robot, scenario.base_dir()).map_err(|e| match e {
            robots::RobotError::Unknown { name, known } => SimError::Stance {
                path: scenario.path.clone(),
                field: "robot".into(),
                message: format!("unknown robot `{name}`: known robots are {known:?} (or give a path to a robot.toml)"),
            },
            e => e.into(),
        })?;
        let robot = RobotModel::load(robot_path)?;
        let world = scenario.load_world()?;
        Ok(Setup { scenario, robot, world })
    }
}

/// How to run, beyond what the scenario says.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Override of the scenario's duration, s.
    pub duration: Option<f64>,
    /// Rate of the trace in the result, Hz of simulated time (0 = no trace).
    pub trace_rate: f64,
    pub build: BuildOptions,
    /// Show progress on stderr (only when it is a terminal).
    pub progress: bool,
    /// Expose each bus on a pseudo-terminal for outside clients (the ROBOTIS SDK, robot
    /// code): the scenario's own controller is off and the body stays on its stand.
    pub dxl_pty: bool,
    /// Pace the run against the wall clock: 1.0 is real time (default with `dxl_pty`).
    pub realtime_factor: Option<f64>,
    /// Stream the run to Rerun: the sink (`out.rrd`, `spawn`, `connect[=URL]`) and the
    /// logging rate in Hz of sim time. Needs the `rerun` feature.
    pub rerun: Option<(String, f64)>,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions { duration: None, trace_rate: 50.0, build: BuildOptions::default(), progress: false, dxl_pty: false, realtime_factor: None, rerun: None }
    }
}

/// One sample of the trace.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TraceSample {
    pub time: f64,
    pub body: BodyState,
    /// Per leg: normal and tangential force, N.
    pub foot_normal_force: Vec<f64>,
    pub foot_tangential_force: Vec<f64>,
    /// Per joint: delivered torque, N·m.
    pub joint_torque: Vec<f64>,
}

/// Whether the success criteria held, and why not.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Outcome {
    pub success: bool,
    /// One line: the first failure, or that every criterion held.
    pub reason: String,
    pub failures: Vec<Failure>,
}

/// Everything a run produced. Deterministic: no wall-clock time in it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct RunResult {
    pub scenario: String,
    pub robot: String,
    pub seed: u64,
    pub outcome: Outcome,
    /// Simulated time reached, s.
    pub sim_time: f64,
    pub steps: u64,
    pub dt: f64,
    /// When the stance was loaded and the criteria began to apply, s.
    pub settle_time: f64,
    pub body_start: [f64; 3],
    pub body_end: BodyState,
    /// Mean body speed over the creep window, m/s.
    pub creep_speed: Option<f64>,
    pub min_body_height: f64,
    /// Sum of the feet's normal forces at the end, N.
    pub total_normal_force: f64,
    pub feet: Vec<FootMetrics>,
    pub joints: Vec<JointMetrics>,
    /// The force plan the stance followed, if the scenario asked for one.
    pub force_plan: Option<planners::force::ForcePlan>,
    /// The buses, when they are in the loop.
    pub bus: Option<BusMetrics>,
    /// What a climbing task did.
    pub climb: Option<ClimbMetrics>,
    pub trace: Vec<TraceSample>,
}

/// The state of a run in progress: physics, servos, monitor.
pub struct Run<'a> {
    pub setup: &'a Setup,
    pub stance: StancePlan,
    pub physics: Physics,
    pub servos: Vec<Servo>,
    joint_state: Vec<(f64, f64)>,
    pub monitor: Monitor,
    pub steps: u64,
    hand_released: bool,
    /// The servos as Dynamixels on their buses, when the bus is in the loop.
    pub hardware: Option<RobotHardware>,
    /// The stance controller (drives the buses when they are in the loop).
    pub controller: StanceController,
    next_cycle: f64,
    last_cycle: f64,
    pub bus_metrics: BusMetrics,
    /// Outside clients' pseudo-terminals, one per bus (then no internal controller).
    #[cfg(unix)]
    pub ptys: Vec<crate::dynamixel::pty::Pty>,
    /// Keep the body on its stand for the whole run.
    pub hold_body: bool,
    /// The feet's contacts measured at the end of the last step.
    pub last_feet: Vec<(FootContact, nalgebra::Point3<f64>)>,
    /// A climbing task's plan and its controller (takes over from the stance).
    pub climb_plan: Option<ClimbPlan>,
    pub climber: Option<ClimbController>,
    /// The critical instants measured so far.
    pub instants: Vec<InstantRecord>,
    next_phase: usize,
}

/// What the buses did in a run.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct BusMetrics {
    /// Control cycles run.
    pub cycles: u64,
    /// Mean time between cycles, s, and the control rate it gives, Hz.
    pub mean_period: f64,
    pub rate: f64,
    /// Longest wire time of one cycle on one bus, s.
    pub max_wire_time: f64,
    /// Bytes on all buses.
    pub bytes: u64,
}

/// Stiffness of the hand that holds the body during the push, N/m (30x the legs').
const HAND_STIFFNESS: f64 = 1.0e6;
/// Its angular stiffness per linear stiffness, N·m/rad per N/m.
const HAND_ANGULAR_PER_LINEAR: f64 = 0.1;
/// Inertia used to damp the hand's rotation critically, kg·m².
const HAND_INERTIA: f64 = 0.3;

impl<'a> Run<'a> {
    /// Builds the world and places the robot with its feet touching their footholds.
    pub fn new(setup: &'a Setup, build: BuildOptions) -> Result<Self, SimError> {
        let sc = &setup.scenario;
        let stance = plan_stance(&setup.robot, &setup.world, sc)?;
        let physics = Physics::new(&setup.robot, &setup.world, &sc.physics, &stance.body_pose, &stance.q_touch, build)?;
        let mut servos: Vec<Servo> = setup.robot.joints.iter().zip(&stance.q_touch).map(|(j, q)| Servo::new(j.law, *q)).collect();
        for (s, g) in servos.iter_mut().zip(&stance.q_hover) {
            s.goal = *g;
        }
        let monitor = Monitor::new(
            sc.success.clone(),
            setup.robot.legs.iter().map(|l| l.name.clone()).collect(),
            stance.footholds.iter().map(Option::is_some).collect(),
            setup.robot.joints.iter().map(|j| (j.name.clone(), j.law.torque_max)).collect(),
            sc.settle_time(),
        );
        let n = setup.robot.joints.len();
        let controller = StanceController::new(&setup.robot, stance.q_hover.clone(), stance.q_push.clone(), sc.stance.push_ramp);
        let hardware = sc.bus.in_loop.then(|| RobotHardware::new(&setup.robot, BusSettings { answer_errors: sc.bus.answer_errors }));
        let mut monitor = monitor;
        let (climb_plan, climber) = match &sc.task {
            worlds::Task::Climb(task) => {
                let plan = crate::climb::plan_climb(setup, task, &stance)?;
                let mut servos = planners::control::servos::ServoGroup::new(&setup.robot);
                servos.started = true; // the stance controller powers them up
                let start = sc.settle_time() + crate::climb::HOLD_BEFORE;
                let c = ClimbController::new(&setup.robot, plan.schedule.clone(), plan.gait, start, servos, stance.q_push.clone());
                monitor.check_creep = false;
                (Some(plan), Some(c))
            }
            worlds::Task::Hold => (None, None),
        };
        if hardware.is_some() {
            // Power-on: torque off until the controller enables it.
            for s in &mut servos {
                s.torque_enabled = false;
            }
        }
        Ok(Run {
            setup,
            stance,
            physics,
            servos,
            joint_state: vec![(0.0, 0.0); n],
            monitor,
            steps: 0,
            hand_released: false,
            hardware,
            controller,
            next_cycle: 0.0,
            last_cycle: 0.0,
            bus_metrics: BusMetrics::default(),
            #[cfg(unix)]
            ptys: Vec::new(),
            hold_body: false,
            last_feet: Vec::new(),
            climb_plan,
            climber,
            instants: Vec::new(),
            next_phase: 0,
        })
    }

    /// Whether the climb controller has taken over at `t`.
    fn climbing(&self, t: f64) -> bool {
        self.climber.as_ref().is_some_and(|c| t >= c.start_time)
    }

    /// After a step of a climb: feet off and on their footholds as the gait moves them,
    /// and the forces of each critical instant whose phase just ended.
    fn follow_climb(&mut self, t: f64, feet: &[(FootContact, nalgebra::Point3<f64>)]) {
        let Some(c) = self.climber.as_ref() else { return };
        let tau = t - c.start_time;
        let Some(k) = c.schedule.phase_index(tau) else { return };
        let phase = &c.schedule.phases[k];
        if tau >= 0.0 {
            for li in 0..self.setup.robot.legs.len() {
                let moving = phase.leg == li && matches!(phase.kind, PhaseKind::Unload | PhaseKind::Lift | PhaseKind::Swing | PhaseKind::Place | PhaseKind::Load);
                self.monitor.set_foothold(li, !moving);
            }
        }
        while self.next_phase < c.schedule.phases.len() && c.schedule.phases[self.next_phase].end <= tau {
            let p = &c.schedule.phases[self.next_phase];
            self.next_phase += 1;
            let Some(i) = p.instant else { continue };
            let inst = &c.schedule.instants[i];
            let (mut planned, mut simulated, mut errors, mut normals, mut mus, mut fs) = (vec![], vec![], vec![], vec![], vec![], vec![]);
            for (ci, contact) in inst.posture.contacts.iter().enumerate() {
                let fp = inst.plan.forces[ci];
                let f = feet[contact.leg].0.force();
                errors.push((f - fp).norm() / fp.norm().max(1e-9));
                planned.push(fp.into());
                simulated.push(f.into());
                normals.push(contact.normal);
                mus.push(contact.mu);
                fs.push(f);
            }
            self.instants.push(InstantRecord {
                round: inst.round,
                label: inst.label.clone(),
                time: t,
                legs: inst.posture.contacts.iter().map(|c| self.setup.robot.legs[c.leg].name.clone()).collect(),
                planned,
                simulated,
                errors,
                planned_s_mu: inst.plan.s_mu,
                simulated_s_mu: crate::climb::friction_safety(&fs, &normals, &mus),
                planned_s_tau: inst.plan.s_tau,
            });
        }
    }

    /// Direct control (no bus): the stance controller's goals set the joints at once.
    fn stance_goals(&mut self, t: f64) {
        let goals = if self.climbing(t) {
            let imu = Some(sensors::imu(&self.physics));
            self.climber.as_mut().expect("climbing").goals(t, imu)
        } else {
            self.controller.goals(t)
        };
        for (servo, goal) in self.servos.iter_mut().zip(goals) {
            servo.goal = goal;
        }
    }

    /// The holding hand: stiff during the push ramp, then let go over the release time
    /// with its stiffness falling geometrically from `HAND_STIFFNESS` to 1 N/m, then zero.
    fn hand(&mut self, t: f64) {
        let st = &self.setup.scenario.stance;
        let s = if t < st.push_ramp {
            0.0
        } else if st.release > 0.0 {
            (t - st.push_ramp) / st.release
        } else {
            1.0
        };
        let s = if self.hold_body { 0.0 } else { s };
        let k = if s >= 1.0 { 0.0 } else { HAND_STIFFNESS * HAND_STIFFNESS.powf(-s) };
        if s > 1.0 && self.hand_released {
            return;
        }
        self.hand_released = s >= 1.0;
        self.physics.hold_body(k, k * HAND_ANGULAR_PER_LINEAR, self.setup.robot.total_mass, HAND_INERTIA);
    }

    fn read_servos(&mut self) {
        self.physics.joint_states(&mut self.joint_state);
        for (s, (q, w)) in self.servos.iter_mut().zip(&self.joint_state) {
            s.position = *q;
            s.velocity = *w;
        }
    }

    /// Outside clients: present values from the joints, each pty's bytes through its
    /// bus, answers back, then goals and gains to the joints.
    #[cfg(unix)]
    fn serve_ptys(&mut self) {
        let robot = &self.setup.robot;
        let dt = self.setup.scenario.physics.dt;
        let hw = self.hardware.as_mut().expect("ptys serve the hardware");
        hw.sense(robot, &self.servos, dt);
        for (k, pty) in self.ptys.iter_mut().enumerate() {
            let bytes = pty.read_available();
            if bytes.is_empty() {
                continue;
            }
            let t = hw.buses[k].transact(&bytes);
            self.bus_metrics.bytes += (bytes.len() + t.response.len()) as u64;
            if !t.response.is_empty() {
                let _ = pty.write_all(&t.response);
            }
        }
        hw.actuate(robot, &mut self.servos);
    }

    /// One control cycle through the buses: present values from the joints, the
    /// controller's packets, then goals and gains back to the joints. The next cycle
    /// starts when the slowest bus is free and the host has done its work.
    fn bus_cycle(&mut self, t: f64) {
        let robot = &self.setup.robot;
        let hw = self.hardware.as_mut().expect("bus in the loop");
        hw.sense(robot, &self.servos, t - self.last_cycle);
        hw.begin_cycle();
        let mut ports = hw.ports();
        let mut dyn_ports: Vec<&mut dyn planners::control::ServoBus> = ports.iter_mut().map(|p| p as &mut dyn planners::control::ServoBus).collect();
        // The emulated bus cannot fail to carry a packet; a controller error is a bug.
        match self.climber.as_mut().filter(|c| t >= c.start_time) {
            Some(c) => c.cycle(t, Some(sensors::imu(&self.physics)), &mut dyn_ports).expect("the climb controller's packets are well formed"),
            None => self.controller.cycle(t, &mut dyn_ports).expect("the stance controller's packets are well formed"),
        }
        let bytes: u64 = ports.iter().map(|p| p.bytes).sum();
        drop(ports);
        hw.actuate(robot, &mut self.servos);
        let wire = hw.busy.iter().copied().fold(0.0, f64::max);
        let period = wire + self.setup.scenario.bus.host_overhead;
        let m = &mut self.bus_metrics;
        m.cycles += 1;
        m.bytes += bytes;
        m.max_wire_time = m.max_wire_time.max(wire);
        self.last_cycle = t;
        self.next_cycle = t + period.max(self.setup.scenario.physics.dt);
    }

    /// The contact of every foot, and its centre.
    pub fn feet(&self) -> Vec<(FootContact, nalgebra::Point3<f64>)> {
        (0..self.setup.robot.legs.len())
            .map(|i| (sensors::foot_contact(&self.physics, i), sensors::foot_position(&self.physics, i)))
            .collect()
    }

    /// One control + physics step, then measurement.
    pub fn step(&mut self) {
        let t = self.physics.time;
        self.read_servos();
        #[cfg(unix)]
        if !self.ptys.is_empty() {
            self.serve_ptys();
        } else if self.hardware.is_some() {
            if t >= self.next_cycle - 1e-9 {
                self.bus_cycle(t);
            }
        } else {
            self.stance_goals(t);
        }
        self.physics.command_servos(&self.servos);
        self.hand(t);
        self.physics.step(1.0);
        self.steps += 1;
        self.read_servos();
        let t = self.physics.time;
        let max_speed = self.physics.max_link_speed();
        self.monitor.check_stability(t, max_speed, self.setup.scenario.physics.max_speed);
        if self.monitor.must_stop() {
            return;
        }
        let feet = self.feet();
        let torques: Vec<(f64, f64)> = self.servos.iter().map(|s| (s.torque(), s.demand())).collect();
        let body = self.physics.body_pose().translation.vector.into();
        let positions: Vec<f64> = self.servos.iter().map(|s| s.position).collect();
        self.follow_climb(t, &feet);
        let sliding: Vec<f64> = feet
            .iter()
            .enumerate()
            .map(|(i, (c, centre))| {
                if !c.in_contact() {
                    return 0.0;
                }
                let n = nalgebra::Vector3::from(c.normal);
                let r = self.setup.robot.legs[i].kinematics.foot_radius;
                let v = self.physics.foot_point_velocity(i, &(centre - n * r));
                (v - n * v.dot(&n)).norm()
            })
            .collect();
        self.monitor.observe(t, body, &feet, &sliding, &torques, &positions);
        self.last_feet = feet;
    }

    fn sample(&self) -> TraceSample {
        let feet = self.feet();
        TraceSample {
            time: self.physics.time,
            body: sensors::body_state(&self.physics),
            foot_normal_force: feet.iter().map(|(c, _)| c.normal_force).collect(),
            foot_tangential_force: feet.iter().map(|(c, _)| c.tangential_force).collect(),
            joint_torque: self.servos.iter().map(Servo::torque).collect(),
        }
    }
}

/// Runs a scenario to its end (or to a physical failure that ends it early).
pub fn run(setup: &Setup, options: &RunOptions) -> Result<RunResult, SimError> {
    let sc = &setup.scenario;
    let duration = options.duration.unwrap_or(sc.duration);
    let mut run = Run::new(setup, options.build)?;
    let dt = sc.physics.dt;
    #[cfg(unix)]
    if options.dxl_pty {
        run.hold_body = true;
        if run.hardware.is_none() {
            run.hardware = Some(RobotHardware::new(&setup.robot, BusSettings { answer_errors: sc.bus.answer_errors }));
            for s in &mut run.servos {
                s.torque_enabled = false;
            }
        }
        for b in &setup.robot.buses {
            let pty = crate::dynamixel::pty::Pty::open().map_err(|e| SimError::Stance { path: sc.path.clone(), field: "--dxl-pty".into(), message: e.to_string() })?;
            println!("bus {} ({} baud): {}", b.name, b.baud, pty.path);
            run.ptys.push(pty);
        }
        use std::io::Write;
        let _ = std::io::stdout().flush();
    }
    let pace = options.realtime_factor.or(options.dxl_pty.then_some(1.0));
    let bad_rerun = |message: String| SimError::Stance { path: sc.path.clone(), field: "--rerun".into(), message };
    #[cfg(feature = "rerun")]
    let mut recorder = match &options.rerun {
        Some((sink, rate)) => {
            let sink = crate::record::Sink::parse(sink).map_err(bad_rerun)?;
            Some(crate::record::Recorder::new(&sink, *rate, &run)?)
        }
        None => None,
    };
    #[cfg(not(feature = "rerun"))]
    if options.rerun.is_some() {
        return Err(bad_rerun("this chimney was built without Rerun: build with `--features rerun` (cargo run --release --features rerun -- ...)".into()));
    }
    // A climb runs until its schedule is done (and a hold after), within the duration.
    let duration = match (&run.climber, options.duration) {
        (Some(c), None) => duration.min(c.start_time + c.schedule.duration + crate::climb::HOLD_AFTER),
        _ => duration,
    };
    let total_steps = (duration / dt).round() as u64;
    let trace_every = if options.trace_rate > 0.0 { ((1.0 / options.trace_rate) / dt).round().max(1.0) as u64 } else { 0 };
    let mut trace = Vec::new();
    let progress = options.progress && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let started = std::time::Instant::now();
    let mut last_report = started;
    if trace_every > 0 {
        trace.push(run.sample());
    }
    while run.steps < total_steps && !run.monitor.must_stop() {
        run.step();
        #[cfg(feature = "rerun")]
        if let Some(r) = recorder.as_mut() {
            r.observe(&run);
        }
        if let Some(rtf) = pace {
            let due = run.physics.time / rtf;
            let now = started.elapsed().as_secs_f64();
            if due > now {
                std::thread::sleep(std::time::Duration::from_secs_f64(due - now));
            }
        }
        if trace_every > 0 && run.steps % trace_every == 0 {
            trace.push(run.sample());
        }
        if progress && last_report.elapsed().as_secs_f64() > 0.5 {
            last_report = std::time::Instant::now();
            eprint!("\r  t = {:.2} / {:.2} s", run.physics.time, duration);
        }
    }
    if progress && started.elapsed().as_secs_f64() > 0.5 {
        eprintln!("\r  t = {:.2} / {:.2} s", run.physics.time, duration);
    }
    #[cfg(feature = "rerun")]
    if let Some(r) = recorder {
        r.finish();
    }
    let end = sensors::body_state(&run.physics);
    let climb = climb_metrics(&run, &end);
    if let Some(m) = &climb {
        if !run.monitor.must_stop() {
            judge_climb(&mut run, m);
        }
    }
    let creep = run.monitor.finish(run.physics.time, end.position.into());
    let failures = run.monitor.failures.clone();
    let success = failures.is_empty() && run.physics.time + 0.5 * dt >= sc.settle_time();
    let reason = match failures.first() {
        Some(f) => format!("{:?} at {:.3} s: {}", f.kind, f.time, f.detail),
        None if success => "every success criterion held".into(),
        None => format!("the run ended at {:.3} s, before the stance was loaded ({:.3} s)", run.physics.time, sc.settle_time()),
    };
    let feet = run.monitor.feet.clone();
    Ok(RunResult {
        scenario: sc.name.clone(),
        robot: setup.robot.name.clone(),
        seed: sc.seed,
        outcome: Outcome { success, reason, failures },
        sim_time: run.physics.time,
        steps: run.steps,
        dt,
        settle_time: sc.settle_time(),
        body_start: run.stance.body_pose.translation.vector.into(),
        body_end: end,
        creep_speed: creep,
        min_body_height: run.monitor.min_body_height,
        total_normal_force: feet.iter().map(|f| f.final_contact.normal_force).sum(),
        feet,
        joints: run.monitor.joint_metrics.clone(),
        force_plan: run.stance.force_plan.clone(),
        climb,
        bus: run.hardware.is_some().then(|| {
            let mut m = run.bus_metrics.clone();
            if m.cycles > 1 {
                m.mean_period = run.last_cycle / (m.cycles - 1) as f64;
                m.rate = 1.0 / m.mean_period;
            }
            m
        }),
        trace,
    })
}

/// A climb's metrics, and its own success criteria judged into the monitor.
fn climb_metrics(run: &Run, end: &sensors::BodyState) -> Option<ClimbMetrics> {
    let (plan, c) = (run.climb_plan.as_ref()?, run.climber.as_ref()?);
    let t = run.physics.time;
    let tau = t - c.start_time;
    let per_round = plan.gait.leg_time() * plan.order.len() as f64;
    let rounds_planned = plan.plan.rounds.len() - 1;
    let rounds_done = if tau <= 0.0 { 0 } else { ((tau + 1e-9) / per_round).floor() as usize }.min(rounds_planned);
    let height_climbed = end.position[2] - run.stance.body_pose.translation.z;
    let errors: Vec<f64> = run.instants.iter().flat_map(|i| i.errors.iter().copied()).collect();
    let (median, p90) = crate::climb::percentiles(errors);
    let peak = run.monitor.joint_metrics.iter().map(|j| j.peak_torque_ratio).fold(0.0, f64::max);
    let (planned_s_tau, planned_s_mu) = plan.schedule.lowest_safety_factors();
    let leg_of = &plan.plan.legs;
    let duration = plan.schedule.duration;
    let m = ClimbMetrics {
        height_climbed,
        planned_climb: plan.plan.climb(),
        rounds_planned,
        rounds_done,
        max_slip: run.monitor.feet.iter().map(|f| f.max_slip).fold(0.0, f64::max),
        peak_torque_ratio: peak,
        planned_s_tau,
        planned_s_mu,
        simulated_s_tau: 1.0 / peak.max(1e-12),
        simulated_s_mu: run.instants.iter().map(|i| i.simulated_s_mu).fold(f64::INFINITY, f64::min),
        force_error_median: median,
        force_error_p90: p90,
        unreachable_cycles: c.unreachable.clone(),
        max_yaw_deg: plan.plan.rounds.iter().map(|r| r.rotation[2].abs()).fold(0.0, f64::max).to_degrees(),
        regions_used: plan.regions_used(run.setup.robot.legs.len(), leg_of),
        speed: if duration > 0.0 { plan.plan.climb() / duration * 60.0 } else { 0.0 },
        posture_variables: plan.plan.variables,
        posture_binaries: plan.plan.binaries,
        posture_constraints: plan.plan.constraints,
        posture_solution: plan.plan.solution.clone(),
        force_plans: plan.schedule.instants.len() + 1,
        force_plan_time: plan.schedule.force_time,
        rounds: plan.plan.rounds.clone(),
        instants: run.instants.clone(),
    };
    Some(m)
}

/// Judges a climb's own criteria (height, rounds, force agreement) into the monitor.
fn judge_climb(run: &mut Run, m: &ClimbMetrics) {
    let Some(plan) = run.climb_plan.as_ref() else { return };
    let t = run.physics.time;
    let task = plan.task.clone();
    if m.rounds_done < m.rounds_planned {
        run.monitor.record(FailureKind::ClimbShort, t, format!("the run ended after {} of {} rounds", m.rounds_done, m.rounds_planned));
    }
    if m.height_climbed < task.min_climb {
        run.monitor.record(FailureKind::ClimbShort, t, format!("climbed {:.3} m, less than {} m", m.height_climbed, task.min_climb));
    }
    if m.force_error_median > task.max_force_error {
        run.monitor.record(
            FailureKind::ForceMismatch,
            t,
            format!("simulated foot forces {:.1} % off the plan (median), more than {:.1} %", 100.0 * m.force_error_median, 100.0 * task.max_force_error),
        );
    }
}

/// Loads and runs a scenario file.
pub fn run_scenario(path: impl AsRef<Path>, options: &RunOptions) -> Result<RunResult, SimError> {
    run(&Setup::load(path)?, options)
}
