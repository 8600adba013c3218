//! `chimney control`: the scenario's controller (its task: stance or climb, with the
//! plans of its setup) alone, driving servos on serial ports — the robot's own (through
//! a U2D2 or any USB-RS485 adapter), or the simulator's (`chimney run --dxl-pty
//! --free`) — paced in real time. Before it writes anything it checks every servo of
//! robot.toml (ping, model number, firmware, operating mode, position limits) and
//! refuses to drive a robot that does not match.

use crate::Setup;
use dynamixel::client::Inspection;
use dynamixel::witmotion::ImuPort;
use dynamixel::{table, Client, Serial};
use nalgebra::{Quaternion, UnitQuaternion};
use planners::control::ServoBus;
use std::time::{Duration, Instant};

/// Operating mode the controllers drive in: position control (Goal Position).
pub const POSITION_MODE: u8 = 3;

/// What to do when a port is lost mid-run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OnLoss {
    /// Leave the servos as they are: torque on, holding their last goal.
    Hold,
    /// Switch the torque off on every bus still reachable.
    TorqueOff,
}

#[derive(Debug, Clone)]
pub struct ControlOptions {
    /// Per robot bus (by name) its port.
    pub buses: Vec<(String, String)>,
    pub imu: Option<String>,
    /// Only check the servos; write nothing.
    pub check_only: bool,
    /// Seconds to drive (default: until the task is done, or the scenario's duration).
    pub duration: Option<f64>,
    pub on_loss: OnLoss,
}

#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    /// The command line, a port or the servos do not match the scenario (exit 2).
    #[error("{0}")]
    Input(String),
    /// A port was lost or a servo stopped answering mid-run (exit 1).
    #[error("{0}")]
    Lost(String),
}

/// One servo as found, against robot.toml.
#[derive(Debug, Clone)]
pub struct ServoCheck {
    pub bus: String,
    pub port: String,
    pub id: u8,
    pub joint: String,
    pub found: Option<Inspection>,
    /// What does not match (empty: fine).
    pub problems: Vec<String>,
}

/// What a control run did.
#[derive(Debug, Clone, Default)]
pub struct ControlSummary {
    pub cycles: u64,
    /// Wall time driven, s, and the mean cycle period, s.
    pub time: f64,
    pub mean_period: f64,
    pub retries: u64,
    pub timeouts: u64,
    pub corrupt: u64,
    pub imu_bad_checksums: u64,
    /// Servos the controller found at fault, in words ("joint X (bus b, ID n): what it
    /// saw, at t s"); its gait halted at the first.
    pub alarms: Vec<String>,
}

fn input(e: impl std::fmt::Display) -> ControlError {
    ControlError::Input(e.to_string())
}

/// The ports of the robot's buses, in robot.toml order.
fn open_buses(setup: &Setup, opts: &ControlOptions) -> Result<Vec<Client<Serial>>, ControlError> {
    let robot = &setup.robot;
    let names: Vec<&str> = robot.buses.iter().map(|b| b.name.as_str()).collect();
    for (name, _) in &opts.buses {
        if !names.contains(&name.as_str()) {
            return Err(input(format!("--bus {name}=…: {} has no bus `{name}`; its buses are {names:?}", robot.name)));
        }
    }
    robot
        .buses
        .iter()
        .map(|b| {
            let given: Vec<&String> = opts.buses.iter().filter(|(n, _)| *n == b.name).map(|(_, p)| p).collect();
            match given.as_slice() {
                [path] => Serial::open(path, b.baud)
                    .map(|port| {
                        let mut c = Client::new(port);
                        c.timeout = std::time::Duration::from_secs_f64(setup.scenario.bus.read_timeout);
                        c
                    })
                    .map_err(input),
                [] => Err(input(format!("--bus: no port for bus `{}` (give --bus {}=PATH)", b.name, b.name))),
                _ => Err(input(format!("--bus: bus `{}` is given {} times", b.name, given.len()))),
            }
        })
        .collect()
}

/// Checks every servo of robot.toml on its bus: it answers, its model number is the one
/// robot.toml names, it is in position mode, and its position limits hold the joint's.
pub fn check_servos(setup: &Setup, clients: &mut [Client<Serial>]) -> Vec<ServoCheck> {
    let robot = &setup.robot;
    let mut out = Vec::new();
    for joint in &robot.joints {
        for &id in &joint.ids {
            let client = &mut clients[joint.bus];
            let mut check = ServoCheck { bus: robot.buses[joint.bus].name.clone(), port: client.port().to_owned(), id, joint: joint.name.clone(), found: None, problems: Vec::new() };
            match client.inspect(id) {
                Err(e) => check.problems.push(format!("no valid answer ({e})")),
                Ok(i) => {
                    // An actuator given by its law answers as its law bridge.
                    let expected = joint.model_number.unwrap_or(dynamixel::table::LAW_BRIDGE_MODEL_NUMBER);
                    if i.identity.model_number != expected {
                        let name = dynamixel::Model::from_number(i.identity.model_number).map_or("unknown".to_string(), |m| format!("{m:?}"));
                        let says = joint.model_number.map_or(format!("{expected}, a law bridge"), |n| n.to_string());
                        check.problems.push(format!("model number {} ({name}), robot.toml says {says} ({})", i.identity.model_number, joint.servo));
                    }
                    if i.operating_mode != POSITION_MODE {
                        check.problems.push(format!("operating mode {}, the controller drives position mode ({POSITION_MODE})", i.operating_mode));
                    }
                    let (lo, hi) = (joint.ticks(joint.limits[0]) as i64, joint.ticks(joint.limits[1]) as i64);
                    if lo < i.min_position || hi > i.max_position {
                        check.problems.push(format!("position limits {}..{} ticks do not hold the joint's {lo}..{hi}", i.min_position, i.max_position));
                    }
                    if i.hardware_error != 0 {
                        check.problems.push(format!("hardware error status 0x{:02X}", i.hardware_error));
                    }
                    check.found = Some(i);
                }
            }
            out.push(check);
        }
    }
    out
}

/// The report of a check, a line a servo.
pub fn report(checks: &[ServoCheck]) -> String {
    let mut s = String::new();
    for c in checks {
        let found = c.found.map_or("-".to_string(), |i| {
            format!("model {} fw {} mode {} limits {}..{}", i.identity.model_number, i.identity.firmware, i.operating_mode, i.min_position, i.max_position)
        });
        let verdict = if c.problems.is_empty() { "ok".to_string() } else { c.problems.join("; ") };
        s += &format!("  bus {} ({}) ID {:3} {:<12} {found}: {verdict}\n", c.bus, c.port, c.id, c.joint);
    }
    s
}

/// Time between control cycles, s: the wire time of one controller cycle on the slowest
/// bus plus the host's, on the scenario's step grid — the in-process bus loop's period,
/// measured the same way: one cycle of the controllers' servo exchange on the robot's
/// emulated buses.
pub fn cycle_period(setup: &Setup) -> f64 {
    let (robot, sc) = (&setup.robot, &setup.scenario);
    let mut hw = crate::hardware::RobotHardware::new(robot, dynamixel::BusSettings::default());
    let mut group = planners::control::servos::ServoGroup::new(robot).with_watch(crate::tasks::hold::watch(sc));
    group.started = true;
    hw.begin_cycle(0.0);
    {
        let mut ports = hw.ports();
        let mut buses: Vec<&mut dyn ServoBus> = ports.iter_mut().map(|p| p as &mut dyn ServoBus).collect();
        let _ = group.exchange(0.0, &vec![0.0; robot.joints.len()], &mut buses);
    }
    let wire = hw.busy.iter().copied().fold(0.0, f64::max);
    let dt = sc.physics.dt;
    ((wire + sc.bus.host_overhead) / dt - 1e-9).ceil() * dt
}

/// Checks the servos, then drives the scenario's task until it is done.
pub fn control(setup: &Setup, opts: &ControlOptions) -> Result<ControlSummary, ControlError> {
    let sc = &setup.scenario;
    let climbing = matches!(setup.task, crate::tasks::TaskPlan::Climb(_));
    if climbing && opts.imu.is_none() && !opts.check_only {
        return Err(input("--imu: a climb regulates the body's orientation: give the IMU's port"));
    }
    let mut clients = open_buses(setup, opts)?;
    let mut imu = opts.imu.as_deref().map(ImuPort::open).transpose().map_err(input)?;
    let checks = check_servos(setup, &mut clients);
    let bad = checks.iter().filter(|c| !c.problems.is_empty()).count();
    println!("servo check, {} servos on {} buses:\n{}", checks.len(), clients.len(), report(&checks));
    if bad > 0 {
        return Err(input(format!("servo check failed for {bad} of {} servos (see above); nothing was written", checks.len())));
    }
    if opts.check_only {
        return Ok(ControlSummary::default());
    }
    let mut task = setup.task.start(&setup.robot, &setup.world, sc, &setup.stance);
    let end = opts.duration.or(task.end_time()).unwrap_or(sc.duration);
    let period = cycle_period(setup);
    println!("driving {} for {end:.1} s, a cycle every {:.1} ms", sc.name, period * 1e3);
    let start = Instant::now();
    let mut summary = ControlSummary::default();
    let mut orientation = UnitQuaternion::identity();
    loop {
        let t = start.elapsed().as_secs_f64();
        if t >= end {
            break;
        }
        if let Some(port) = imu.as_mut() {
            port.poll().map_err(|e| lost(setup, &mut clients, opts.on_loss, e))?;
            if let Some([w, x, y, z]) = port.quaternion {
                orientation = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
            }
        }
        {
            let mut buses: Vec<&mut dyn ServoBus> = clients.iter_mut().map(|c| c as &mut dyn ServoBus).collect();
            if let Err(e) = task.cycle(t, orientation, &mut buses) {
                drop(buses);
                return Err(lost(setup, &mut clients, opts.on_loss, e));
            }
        }
        summary.cycles += 1;
        let next = period * summary.cycles as f64;
        let now = start.elapsed().as_secs_f64();
        if next > now {
            std::thread::sleep(Duration::from_secs_f64(next - now));
        }
    }
    summary.time = start.elapsed().as_secs_f64();
    summary.mean_period = summary.time / summary.cycles.max(1) as f64;
    for c in &clients {
        summary.retries += c.stats.retries;
        summary.timeouts += c.stats.timeouts;
        summary.corrupt += c.stats.corrupt;
    }
    summary.imu_bad_checksums = imu.as_ref().map_or(0, |i| i.bad_checksums());
    summary.alarms = task
        .servos()
        .alarms
        .iter()
        .map(|a| format!("joint {} (bus {}, ID {}): {}, at {:.3} s", setup.robot.joints[a.joint].name, setup.robot.buses[a.bus].name, a.id, a.kind.describe(), a.time))
        .collect();
    Ok(summary)
}

/// A lost port: what happened, and what was done about the servos.
fn lost(setup: &Setup, clients: &mut [Client<Serial>], on_loss: OnLoss, e: impl std::fmt::Display) -> ControlError {
    let action = match on_loss {
        OnLoss::Hold => "the servos were left holding their last goals (--on-loss hold)".to_string(),
        OnLoss::TorqueOff => {
            let off: Vec<String> = clients
                .iter_mut()
                .enumerate()
                .filter_map(|(k, c)| {
                    let ids: Vec<(u8, Vec<u8>)> = setup.robot.joints.iter().filter(|j| j.bus == k).flat_map(|j| j.ids.iter().map(|&id| (id, vec![0]))).collect();
                    dynamixel::Client::sync_write(c, table::TORQUE_ENABLE, 1, &ids).ok().map(|_| c.port().to_owned())
                })
                .collect();
            format!("torque switched off on {off:?} (--on-loss torque-off)")
        }
    };
    ControlError::Lost(format!("lost the robot: {e}; {action}"))
}
