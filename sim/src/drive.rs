//! How a task's commands reach the servos: directly (no bus), through the emulated
//! Dynamixel buses each control cycle, or, with `--dxl-pty`, from outside clients over
//! pseudo-terminals while the task's controller is off.

use crate::hardware::RobotHardware;
use dynamixel::BusSettings;
use crate::imu::Imu;
use crate::physics::Physics;
use crate::servo::Servo;
use nalgebra::UnitQuaternion;
use crate::tasks::Task;
use planners::control::ServoBus;
use serde::Serialize;
use worlds::Scenario;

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
    /// Statuses built later than the step their reads were answered in (the reads took
    /// longer than the cycle before's): they report that step's joints.
    pub late_statuses: u64,
}

pub enum Drive {
    /// No bus: the task's goals set the servos at once.
    Direct,
    /// The task's controller through the emulated buses.
    Bus(BusLoop),
    /// Outside clients on the buses' pseudo-terminals.
    #[cfg(unix)]
    Outside(crate::outside::Outside),
}

/// The buses in the loop: a control cycle starts when the slowest bus is free and the
/// host has done its work. Its goals act when their packets have crossed the wire; its
/// reads begin then, and each status reports the joints as they were when its servo
/// built it (to the physics step: a sync read of SiLVIA's 18 servos a chain takes 3 ms,
/// its statuses built over its last 2.7 ms). The
/// controller gets the reads when they have crossed the wire, taken to last as long as
/// the shorter of the two cycles before's (so that a one-off long read, the power-up's
/// read-backs or a retry, does not hold up the next cycle); a longer read has its last
/// statuses report the step it is answered in (`late_statuses`: those built after that
/// step began; the first two cycles', a retry's, an uneven third of the Torque Enable
/// watch). Taking the reads later than they end delays nothing
/// while the excess stays under the host's time, as the next cycle waits for that.
pub struct BusLoop {
    hardware: RobotHardware,
    next_cycle: f64,
    last_cycle: f64,
    metrics: BusMetrics,
    /// Host-time jitter: its generator and mean, s.
    jitter: Option<(worlds::SplitMix64, f64)>,
    /// A cycle whose goals are on the wire: when it started, and when its reads begin, s.
    in_flight: Option<(f64, f64)>,
    /// A cycle whose reads are on the wire: when it started, and when its reads began, s.
    reading: Option<(f64, f64)>,
    /// How long the last two cycles' reads took on the slowest bus, s.
    read_times: [f64; 2],
    /// The joints over the last steps, for the statuses built in them.
    history: crate::hardware::SensedHistory,
    /// When the servos last sensed the joints, s.
    last_sense: f64,
}

impl Drive {
    /// The scenario's drive: its buses in the loop or not. With buses the servos power on
    /// with torque off, until the controller enables it.
    pub fn new(robot: &robots::RobotModel, scenario: &Scenario, servos: &mut [Servo]) -> Self {
        if !scenario.bus.in_loop {
            return Drive::Direct;
        }
        let f = &scenario.faults;
        let hw = hardware(robot, scenario, servos).with_faults(robot, f, scenario.seed);
        let jitter = (f.bus_jitter > 0.0).then_some((worlds::SplitMix64(scenario.seed ^ 0x0071_77E2), f.bus_jitter));
        Drive::Bus(BusLoop { hardware: hw, next_cycle: 0.0, last_cycle: 0.0, metrics: BusMetrics::default(), jitter, in_flight: None, reading: None, read_times: [0.0; 2], history: Default::default(), last_sense: 0.0 })
    }

    /// Before the physics step at run time `t`: the servos' goals for it, the task's
    /// controller reading the body's orientation from `imu`. Servo faults due now strike.
    pub fn control(&mut self, t: f64, setup: &crate::Setup, physics: &Physics, servos: &mut [Servo], task: &mut dyn Task, imu: &mut Imu) {
        let (robot, scenario) = (&setup.robot, &setup.scenario);
        match self {
            Drive::Direct => {
                let goals = task.goals(t, imu.read());
                for (servo, goal) in servos.iter_mut().zip(goals) {
                    servo.goal = goal;
                }
            }
            Drive::Bus(b) => {
                if b.hardware.inject_due(t, b.metrics.cycles) {
                    b.hardware.actuate(robot, servos);
                }
                // The goals act, and the reads start, in the first step after the goals
                // have crossed the wire.
                if let Some((t0, _)) = b.in_flight.filter(|&(_, r)| t >= r - 1e-9) {
                    b.hardware.actuate(robot, servos);
                    b.in_flight = None;
                    b.reading = Some((t0, t));
                    b.history.forget_before(t);
                }
                // The joints of each step the reads span, for the statuses built in it.
                if b.reading.is_some() {
                    b.history.record(t, servos);
                }
                if let Some((t0, begun)) = b.reading.filter(|&(_, begun)| t >= begun + b.read_times[0].min(b.read_times[1]) - 1e-9) {
                    b.receive(t0, begun, t, robot, scenario, servos, task);
                }
                if b.in_flight.is_none() && b.reading.is_none() && t >= b.next_cycle - 1e-9 {
                    b.send(t, task, imu.read());
                }
            }
            #[cfg(unix)]
            Drive::Outside(o) => o.serve(t, robot, scenario.physics.dt, servos, physics, imu),
        }
    }

    /// The controller found servo `id` of bus `bus` at fault at run time `t`, seeing
    /// `seen`: whether it is a fault that was injected.
    pub fn alarm(&mut self, bus: usize, id: u8, t: f64, seen: String) -> bool {
        match self {
            Drive::Bus(b) => b.hardware.failures.detected(bus, id, t, b.metrics.cycles, seen),
            _ => false,
        }
    }

    /// The servo faults scheduled in the run.
    pub fn servo_failures(&self) -> &[crate::faults::ServoFailure] {
        match self {
            Drive::Bus(b) => &b.hardware.failures.list,
            #[cfg(unix)]
            Drive::Outside(o) => &o.hardware.failures.list,
            Drive::Direct => &[],
        }
    }

    /// The faults injected on the buses so far, when there are any.
    pub fn injected(&self) -> Option<crate::faults::InjectedFaults> {
        match self {
            Drive::Bus(b) => b.hardware.injected(),
            #[cfg(unix)]
            Drive::Outside(o) => o.hardware.injected(),
            Drive::Direct => None,
        }
    }

    /// The buses' metrics, when there are buses.
    pub fn metrics(&self) -> Option<BusMetrics> {
        match self {
            Drive::Direct => None,
            Drive::Bus(b) => {
                let mut m = b.metrics.clone();
                if m.cycles > 1 {
                    m.mean_period = b.last_cycle / (m.cycles - 1) as f64;
                    m.rate = 1.0 / m.mean_period;
                }
                Some(m)
            }
            #[cfg(unix)]
            Drive::Outside(o) => Some(BusMetrics { bytes: o.bytes, ..Default::default() }),
        }
    }

    /// Hands the buses over to outside clients (the scenario's controller goes quiet),
    /// with an IMU port if `imu`; returns the buses' terminals and the IMU's.
    #[cfg(unix)]
    pub fn outside(&mut self, robot: &robots::RobotModel, scenario: &Scenario, servos: &mut [Servo], imu: bool) -> Result<(Vec<String>, Option<String>), crate::SimError> {
        let hw = match std::mem::replace(self, Drive::Direct) {
            Drive::Bus(b) => b.hardware,
            _ => hardware(robot, scenario, servos).with_faults(robot, &scenario.faults, scenario.seed),
        };
        let outside = crate::outside::Outside::open(hw, robot, scenario, imu)?;
        let paths = outside.paths();
        *self = Drive::Outside(outside);
        Ok(paths)
    }

    /// Waits for an outside client's first write (true), or `timeout` (false).
    pub fn wait_for_client(&mut self, robot: &robots::RobotModel, servos: &[Servo], timeout: std::time::Duration) -> bool {
        match self {
            #[cfg(unix)]
            Drive::Outside(o) => o.wait_for_client(robot, servos, timeout),
            _ => true,
        }
    }
}

/// The robot's servos as Dynamixels on their buses; the joints' torque off.
fn hardware(robot: &robots::RobotModel, scenario: &Scenario, servos: &mut [Servo]) -> RobotHardware {
    for s in servos.iter_mut() {
        s.torque_enabled = false;
    }
    let mut hw = RobotHardware::new(robot, BusSettings { answer_errors: scenario.bus.answer_errors });
    hw.read_timeout = scenario.bus.read_timeout;
    hw
}

impl BusLoop {
    /// Starts a control cycle at `t`: the controller's goals (and power-up writes) go out
    /// on the wire; its reads begin when they have crossed it.
    fn send(&mut self, t: f64, task: &mut dyn Task, imu: UnitQuaternion<f64>) {
        let hw = &mut self.hardware;
        hw.begin_cycle(t);
        let mut ports = hw.ports();
        let mut buses: Vec<&mut dyn ServoBus> = ports.iter_mut().map(|p| p as &mut dyn ServoBus).collect();
        // The emulated bus cannot fail to carry a packet; a controller error is a bug.
        task.send(t, imu, &mut buses).expect("the controller's packets are well formed");
        drop(buses);
        self.metrics.bytes += ports.iter().map(|p| p.bytes).sum::<u64>();
        drop(ports);
        let sent = hw.busy.iter().copied().fold(0.0, f64::max);
        self.in_flight = Some((t, t + sent));
    }

    /// The second half of the cycle started at `t0`, at `t`: the reads begun at `begun`
    /// (when the goals had crossed the wire) reach the controller, each status with the
    /// joints as they were when its servo built it.
    #[allow(clippy::too_many_arguments)]
    fn receive(&mut self, t0: f64, begun: f64, t: f64, robot: &robots::RobotModel, scenario: &Scenario, servos: &mut [Servo], task: &mut dyn Task) {
        let hw = &mut self.hardware;
        hw.sense_overload(robot, servos, t - self.last_sense);
        self.last_sense = t;
        let before = hw.busy.clone();
        let sensing = crate::hardware::Sensing { history: &self.history, robot, start: begun, late: Default::default() };
        let mut ports = hw.ports_sensing(Some(&sensing));
        let mut buses: Vec<&mut dyn ServoBus> = ports.iter_mut().map(|p| p as &mut dyn ServoBus).collect();
        task.receive(t, &mut buses).expect("the controller's packets are well formed");
        drop(buses);
        self.metrics.bytes += ports.iter().map(|p| p.bytes).sum::<u64>();
        drop(ports);
        self.metrics.late_statuses += sensing.late.get();
        self.read_times = [hw.busy.iter().zip(&before).map(|(a, b)| a - b).fold(0.0, f64::max), self.read_times[0]];
        let wire = hw.busy.iter().copied().fold(0.0, f64::max);
        let jitter = self.jitter.as_mut().map_or(0.0, |(rng, mean)| *mean * rng.exponential());
        let period = wire + scenario.bus.host_overhead + jitter;
        let m = &mut self.metrics;
        m.cycles += 1;
        m.max_wire_time = m.max_wire_time.max(wire);
        self.last_cycle = t0;
        self.next_cycle = t0 + period.max(scenario.physics.dt);
        self.reading = None;
    }
}
