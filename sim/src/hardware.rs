//! The robot's servos as Dynamixels on its buses, bound to the simulated joints:
//! present values come from the physics, goals and gains go back to the joint servos.

use dynamixel::table::{self, Model};
use dynamixel::{instructions, Bus, BusSettings, Device};
use crate::servo::Servo;
use planners::control::{radians_to_ticks, ticks_to_radians, ServoBus};
use planners::PlannerError;
use robots::{RobotModel, ServoLaw, KP_PER_REGISTER_PER_STALL};

/// How long a servo may be asked for more than its torque limit before it latches the
/// overload bit of Hardware Error Status and its shutdown turns the torque off, s
/// (POLICY: the firmware integrates current; the e-Manual gives no time).
pub const OVERLOAD_AFTER: f64 = 5.0;

/// The buses of a robot and which servo drives which joint.
#[derive(Debug, Clone)]
pub struct RobotHardware {
    pub buses: Vec<Bus>,
    /// Per joint: (bus, id) of each servo.
    joints: Vec<Vec<(usize, u8)>>,
    /// Per joint: how long it has been saturated, s.
    saturated_for: Vec<f64>,
    /// Wire time of the current cycle on each bus, s.
    pub busy: Vec<f64>,
    /// Injected faults, per bus (none by default), and the run time they act at.
    faults: Vec<Option<crate::faults::BusFaults>>,
    time: f64,
    /// Servos scheduled to fail.
    pub failures: crate::faults::ServoFailures,
    /// Encoder noise: its generator and standard deviation, rad.
    encoder: Option<(worlds::SplitMix64, f64)>,
}

impl RobotHardware {
    /// Every servo of `robot` at power-on, with the EEPROM settings the robot was
    /// configured with (ID, baud, Return Delay Time).
    pub fn new(robot: &RobotModel, settings: BusSettings) -> Self {
        let mut buses: Vec<Bus> = robot.buses.iter().map(|b| Bus::new(b.baud, settings)).collect();
        let mut joints = Vec::new();
        for j in &robot.joints {
            let model = Model::from_number(j.model_number).expect("model numbers are checked when the robot is loaded (sim::Loaded)");
            let mut list = Vec::new();
            for &id in &j.ids {
                let mut d = Device::new(model, id);
                d.ideal = false;
                d.table.set(table::RETURN_DELAY_TIME, robot.buses[j.bus].return_delay_time as i64);
                buses[j.bus].add(d);
                list.push((j.bus, id));
            }
            joints.push(list);
        }
        let n = buses.len();
        RobotHardware { buses, saturated_for: vec![0.0; joints.len()], joints, busy: vec![0.0; n], faults: vec![None; n], time: 0.0, failures: Default::default(), encoder: None }
    }

    /// Injects `faults` on every bus and servo of `robot`, seeded by `seed`.
    pub fn with_faults(mut self, robot: &RobotModel, faults: &worlds::Faults, seed: u64) -> Self {
        self.faults = (0..self.buses.len()).map(|b| crate::faults::BusFaults::new(faults, seed, b)).collect();
        self.failures = crate::faults::ServoFailures::new(robot, &faults.servos);
        self.encoder = (faults.encoder_noise > 0.0).then_some((worlds::SplitMix64(seed ^ 0xE2C0_DE25), faults.encoder_noise));
        self
    }

    /// Applies the servo faults due at run time `t`, `cycles` bus cycles into the run;
    /// true if one was (the joints then follow their servos' new state).
    pub fn inject_due(&mut self, t: f64, cycles: u64) -> bool {
        self.failures.inject(t, cycles, &mut self.buses)
    }

    /// What was injected so far, over all buses (`None`: no faults).
    pub fn injected(&self) -> Option<crate::faults::InjectedFaults> {
        let mut sum = crate::faults::InjectedFaults::default();
        let mut any = false;
        for f in self.faults.iter().flatten() {
            sum += f.injected;
            any = true;
        }
        any.then_some(sum)
    }

    /// Present values from the joints: position, velocity, current (each servo of a
    /// joint carries its share of the torque), PWM; overload after saturating too long.
    pub fn sense(&mut self, robot: &RobotModel, servos: &[Servo], dt: f64) {
        for (j, servo) in servos.iter().enumerate() {
            let joint = &robot.joints[j];
            let share = servo.torque() / joint.ids.len() as f64;
            let saturated = servo.torque_enabled && servo.demand().abs() > servo.law.torque_max * 1.0001;
            self.saturated_for[j] = if saturated { self.saturated_for[j] + dt } else { 0.0 };
            let overloaded = self.saturated_for[j] >= OVERLOAD_AFTER;
            for &(b, id) in &self.joints[j] {
                // The encoder reads the joint with its noise, in whole ticks.
                let noise = self.encoder.as_mut().map_or(0.0, |(rng, sd)| *sd * rng.normal());
                let d = self.buses[b].device_mut(id).expect("added");
                let t = &mut d.table;
                let unit = t.model.current_unit();
                t.set(table::PRESENT_POSITION, radians_to_ticks(servo.position + noise) as i64);
                t.set(table::PRESENT_VELOCITY, (servo.velocity * 60.0 / (2.0 * std::f64::consts::PI) / 0.229).round() as i64);
                t.set(table::PRESENT_CURRENT, (share / joint.stall_torque * joint.stall_current / unit).round() as i64);
                t.set(table::PRESENT_PWM, (share / joint.stall_torque * 885.0).round().clamp(-885.0, 885.0) as i64);
                t.set(table::MOVING, (servo.velocity.abs() > 0.01) as i64);
                if overloaded {
                    t.set(table::HARDWARE_ERROR_STATUS, t.get(table::HARDWARE_ERROR_STATUS) | 0x20);
                    t.set(table::TORQUE_ENABLE, 0); // Shutdown (63) holds the overload bit
                }
            }
        }
    }

    /// The joint servo laws from the control tables: each servo with torque on adds
    /// `Kp_eff = 0.0057548 · P · tau_stall`, its back-EMF damping and its torque
    /// (`tau_stall · GoalPWM / 885`); the goal is their stiffness-weighted mean.
    pub fn actuate(&self, robot: &RobotModel, servos: &mut [Servo]) {
        for (j, servo) in servos.iter_mut().enumerate() {
            let joint = &robot.joints[j];
            let (mut k, mut b, mut tmax, mut kg, mut on) = (0.0, 0.0, 0.0, 0.0, false);
            for &(bus, id) in &self.joints[j] {
                let t = &self.buses[bus].device(id).expect("added").table;
                if t.get(table::TORQUE_ENABLE) == 0 {
                    continue;
                }
                on = true;
                let p = t.get(table::POSITION_P_GAIN) as f64;
                let pwm = (t.get(table::GOAL_PWM).unsigned_abs() as f64).min(t.get(36) as f64);
                let ki = KP_PER_REGISTER_PER_STALL * p * joint.stall_torque;
                k += ki;
                b += joint.stall_torque / joint.no_load_speed;
                tmax += joint.stall_torque * pwm / 885.0;
                kg += ki * ticks_to_radians(t.get(table::GOAL_POSITION) as i32);
            }
            servo.torque_enabled = on;
            if on {
                servo.law = ServoLaw { stiffness: k, damping: b, torque_max: tmax.min(joint.torque_limit), backlash: joint.law.backlash };
                if k > 0.0 {
                    servo.goal = kg / k;
                }
            }
        }
    }

    /// A port onto every bus, in order, for a controller; wire time adds to `busy`.
    pub fn ports(&mut self) -> Vec<Port<'_>> {
        let time = self.time;
        self.buses.iter_mut().zip(self.busy.iter_mut()).zip(self.faults.iter_mut()).map(|((bus, busy), faults)| Port { bus, busy, faults: faults.as_mut(), time, bytes: 0 }).collect()
    }

    /// Starts a control cycle at run time `t`: clears the wire time. The line has been
    /// quiet for the host's time since the last cycle: the servos dropped any packet cut
    /// short (a corrupted length field would otherwise swallow the next packets).
    pub fn begin_cycle(&mut self, t: f64) {
        self.busy.iter_mut().for_each(|b| *b = 0.0);
        self.buses.iter_mut().for_each(Bus::silence);
        self.time = t;
    }
}

/// One bus as a controller sees it: instructions become packets on the emulated wire.
pub struct Port<'a> {
    bus: &'a mut Bus,
    busy: &'a mut f64,
    faults: Option<&'a mut crate::faults::BusFaults>,
    time: f64,
    /// Bytes sent and received through this port.
    pub bytes: u64,
}

/// `request` through `bus` at run time `t`, with the bus's injected faults: the request
/// as the servos get it, and the statuses as they reach the controller; with the bytes
/// the servos put on the wire (lost ones included).
pub fn transact(bus: &mut Bus, faults: Option<&mut crate::faults::BusFaults>, t: f64, request: &[u8]) -> (dynamixel::Transaction, usize) {
    match faults {
        Some(f) => {
            let mut x = bus.transact(&f.instruction(t, request));
            let sent = x.response.len();
            x.response = f.statuses(t, x.response);
            (x, sent)
        }
        None => {
            let x = bus.transact(request);
            let sent = x.response.len();
            (x, sent)
        }
    }
}

impl RobotHardware {
    /// `request` (a client's bytes) through bus `k` at run time `t`, with its faults.
    pub fn transact(&mut self, k: usize, t: f64, request: &[u8]) -> (dynamixel::Transaction, usize) {
        transact(&mut self.buses[k], self.faults[k].as_mut(), t, request)
    }
}

impl Port<'_> {
    fn send(&mut self, packet: &[u8]) -> Vec<u8> {
        let (t, sent) = transact(self.bus, self.faults.as_deref_mut(), self.time, packet);
        // Lost and corrupted bytes took their time on the wire all the same.
        *self.busy += t.duration;
        self.bytes += (packet.len() + sent) as u64;
        t.response
    }
}

impl ServoBus for Port<'_> {
    fn sync_write(&mut self, addr: u16, len: u16, data: &[(u8, Vec<u8>)]) -> Result<(), PlannerError> {
        let packet = instructions::sync_write(addr, len, data).map_err(|(id, n)| PlannerError::Bus(format!("sync write to ID {id}: {n} bytes for a {len}-byte item")))?;
        self.send(&packet);
        Ok(())
    }

    fn sync_read(&mut self, addr: u16, len: u16, ids: &[u8]) -> Result<Vec<Option<planners::control::Reading>>, PlannerError> {
        let response = self.send(&instructions::sync_read(addr, len, ids));
        // Status: error byte then data; accepted unless it reports an error (the alert bit is not one).
        let readings = instructions::readings(&response, ids);
        if readings.iter().any(Option::is_none) {
            // The controller waited out its timeout for the missing statuses: the line
            // was quiet that long, and the servos dropped any partial packet.
            self.bus.silence();
        }
        Ok(readings)
    }
}
