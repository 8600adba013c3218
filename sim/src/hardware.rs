//! The robot's servos as Dynamixels on its buses, bound to the simulated joints:
//! present values come from the physics, goals and gains go back to the joint servos.

use dynamixel::table::{self, Model};
use dynamixel::{instructions, Bus, BusSettings, Device};
use crate::servo::Servo;
use planners::control::ServoBus;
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
    /// Encoder noise: per bus, its generator and standard deviation, rad.
    encoder: Vec<Option<(worlds::SplitMix64, f64)>>,
    /// Per bus, servo ID to joint index.
    joint_of: Vec<std::collections::BTreeMap<u8, usize>>,
    /// How long a controller waits for missing statuses, s (`[bus] read_timeout`).
    pub read_timeout: f64,
}

/// The joints' states over the last physics steps: what the servos sensed when.
#[derive(Debug, Clone, Default)]
pub struct SensedHistory {
    /// `(run time, the joints' servos then)`, oldest first.
    states: std::collections::VecDeque<(f64, Vec<Servo>)>,
    /// Forgotten records' buffers, reused (a record is taken every physics step).
    spare: Vec<Vec<Servo>>,
}

impl SensedHistory {
    /// Records the joints as they are at the start of the step at `t`.
    pub fn record(&mut self, t: f64, servos: &[Servo]) {
        let mut buffer = self.spare.pop().unwrap_or_default();
        buffer.clear();
        buffer.extend_from_slice(servos);
        self.states.push_back((t, buffer));
    }

    /// Forgets the steps before the one at `t` (reads begun at `t` need none older),
    /// however long the reads then take (timeouts included).
    pub fn forget_before(&mut self, t: f64) {
        while self.states.len() > 1 && self.states[1].0 <= t + 1e-9 {
            if let Some((_, buffer)) = self.states.pop_front() {
                self.spare.push(buffer);
            }
        }
    }

    /// The joints as of run time `t` (the last step begun by then), and whether `t` is
    /// later than the newest record (the newest is given).
    fn at(&self, t: f64) -> Option<(&[Servo], bool)> {
        let (newest_t, newest) = self.states.back()?;
        if t > *newest_t + 1e-9 {
            return Some((newest, true));
        }
        let i = self.states.partition_point(|(ti, _)| *ti <= t + 1e-9);
        Some((&self.states[i.saturating_sub(1)].1, false))
    }
}

/// What a port's reads report: the joints as each servo sensed them when it built its
/// status, from the history, for reads begun at `start` (run time, s).
pub struct Sensing<'a> {
    pub history: &'a SensedHistory,
    pub robot: &'a RobotModel,
    pub start: f64,
    /// Statuses built after the newest step recorded (they report that step).
    pub late: std::cell::Cell<u64>,
}

impl RobotHardware {
    /// Every servo of `robot` at power-on, with the EEPROM settings the robot was
    /// configured with (ID, baud, Return Delay Time).
    pub fn new(robot: &RobotModel, settings: BusSettings) -> Self {
        let mut buses: Vec<Bus> = robot.buses.iter().map(|b| Bus::new(b.baud, settings)).collect();
        let mut joints = Vec::new();
        for j in &robot.joints {
            // An actuator given by its law sits behind a law bridge.
            let model = j.model_number.map_or(Some(Model::LawBridge), Model::from_number).expect("a bus carries known Dynamixels only (checked by sim::Loaded)");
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
        let mut joint_of = vec![std::collections::BTreeMap::new(); n];
        for (j, list) in joints.iter().enumerate() {
            for &(b, id) in list {
                joint_of[b].insert(id, j);
            }
        }
        RobotHardware { buses, saturated_for: vec![0.0; joints.len()], joints, busy: vec![0.0; n], faults: vec![None; n], time: 0.0, failures: Default::default(), encoder: vec![None; n], joint_of, read_timeout: 0.02 }
    }

    /// Injects `faults` on every bus and servo of `robot`, seeded by `seed`.
    pub fn with_faults(mut self, robot: &RobotModel, faults: &worlds::Faults, seed: u64) -> Self {
        self.faults = (0..self.buses.len()).map(|b| crate::faults::BusFaults::new(faults, seed, b)).collect();
        self.failures = crate::faults::ServoFailures::new(robot, &faults.servos);
        let n = self.buses.len();
        self.encoder = (0..n).map(|b| (faults.encoder_noise > 0.0).then_some((worlds::SplitMix64(seed ^ 0xE2C0_DE25 ^ ((b as u64) << 40)), faults.encoder_noise))).collect();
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

    /// Present values from the joints, all from the same moment: position, velocity,
    /// current, PWM; overload after saturating too long. (The emulated buses in the loop
    /// use [`Self::sense_overload`] and give each status its own moment, see [`Sensing`].)
    pub fn sense(&mut self, robot: &RobotModel, servos: &[Servo], dt: f64) {
        self.sense_overload(robot, servos, dt);
        for (j, servo) in servos.iter().enumerate() {
            for &(b, id) in &self.joints[j] {
                let noise = self.encoder[b].as_mut().map_or(0.0, |(rng, sd)| *sd * rng.normal());
                let d = self.buses[b].device_mut(id).expect("added");
                write_present(&mut d.table, &robot.joints[j], servo, noise);
            }
        }
    }

    /// Overload: a joint asked for more than its torque limit for [`OVERLOAD_AFTER`]
    /// latches the overload bit of Hardware Error Status and its servos shut down.
    pub fn sense_overload(&mut self, _robot: &RobotModel, servos: &[Servo], dt: f64) {
        for (j, servo) in servos.iter().enumerate() {
            let saturated = servo.torque_enabled && servo.demand().abs() > servo.law.torque_max * 1.0001;
            self.saturated_for[j] = if saturated { self.saturated_for[j] + dt } else { 0.0 };
            if self.saturated_for[j] < OVERLOAD_AFTER {
                continue;
            }
            for &(b, id) in &self.joints[j] {
                let t = &mut self.buses[b].device_mut(id).expect("added").table;
                t.set(table::HARDWARE_ERROR_STATUS, t.get(table::HARDWARE_ERROR_STATUS) | 0x20);
                t.set(table::TORQUE_ENABLE, 0); // Shutdown (63) holds the overload bit
            }
        }
    }

    /// The joint servo laws from the control tables: each servo with torque on adds
    /// its law to its joint's (stiffness, damping and torque add; the goal is the
    /// stiffness-weighted mean of the servos' goals). By Operating Mode:
    /// - 3, 4 (position, extended position): `Kp_eff = 0.0057548 · P · tau_stall`, its
    ///   back-EMF damping `tau_stall / ω_0`, torque up to `tau_stall · GoalPWM / 885`;
    /// - 5 (current-based position): the same, its torque also capped by Goal Current
    ///   (`|I_goal| / I_stall · tau_stall`: the current loop holds the torque whatever
    ///   the speed);
    /// - 1 (velocity): the firmware's PI velocity loop on Goal Velocity (0.229 rpm
    ///   units), duty `KVP/128 · e + KVI/65536 · Σe` per 1 kHz firmware tick (an
    ///   assumption: the e-Manual gives the gains' scales, not the loop's rate), so a
    ///   damper `tau_stall · KVP/128 / 885 / u` toward the goal velocity and a spring
    ///   `tau_stall · 1000 · KVI/65536 / 885 / u` on its integral (`Servo::velocity_loop`).
    ///
    /// A law bridge (an actuator given by its law, `dynamixel::Model::LawBridge`) gives
    /// its share of the law, the stiffness scaled by `P / 800`, its torque limit by
    /// `GoalPWM / 885`.
    pub fn actuate(&self, robot: &RobotModel, servos: &mut [Servo]) {
        const FIRMWARE_RATE: f64 = 1000.0;
        let unit_velocity = 0.229 * 2.0 * std::f64::consts::PI / 60.0;
        for (j, servo) in servos.iter_mut().enumerate() {
            let joint = &robot.joints[j];
            let (mut k, mut b, mut tmax, mut kg, mut on) = (0.0, 0.0, 0.0, 0.0, false);
            // Velocity servos: their stiffness, their proportional terms (N·m), and the
            // stiffness-weighted goal velocity.
            let (mut kv, mut push, mut kw) = (0.0, 0.0, 0.0);
            for &(bus, id) in &self.joints[j] {
                let device = self.buses[bus].device(id).expect("added");
                let t = &device.table;
                if t.get(table::TORQUE_ENABLE) == 0 {
                    continue;
                }
                on = true;
                let pwm = (t.get(table::GOAL_PWM).unsigned_abs() as f64).min(t.get(36) as f64);
                let mut cap = joint.stall_torque * pwm / 885.0;
                b += joint.stall_torque / joint.no_load_speed;
                match t.get(table::OPERATING_MODE) {
                    1 => {
                        let per_duty = joint.stall_torque / 885.0 / unit_velocity;
                        let c = per_duty * t.get(table::VELOCITY_P_GAIN) as f64 / 128.0;
                        let ki = per_duty * FIRMWARE_RATE * t.get(table::VELOCITY_I_GAIN) as f64 / 65536.0;
                        let w = t.get(table::GOAL_VELOCITY) as f64 * unit_velocity;
                        b += c;
                        k += ki;
                        kv += ki;
                        push += c * w;
                        kw += ki * w;
                    }
                    mode => {
                        if mode == 5 {
                            let current = t.get(table::GOAL_CURRENT).unsigned_abs() as f64 * device.table.model.current_unit();
                            cap = cap.min(current / joint.stall_current * joint.stall_torque);
                        }
                        let p = t.get(table::POSITION_P_GAIN) as f64;
                        let ki = if device.table.model == Model::LawBridge {
                            joint.law.stiffness / joint.ids.len() as f64 * p / table::LAW_BRIDGE_UNITY_P_GAIN as f64
                        } else {
                            KP_PER_REGISTER_PER_STALL * p * joint.stall_torque
                        };
                        k += ki;
                        kg += ki * joint.from_ticks(t.get(table::GOAL_POSITION) as i32);
                    }
                }
                tmax += cap;
            }
            servo.torque_enabled = on;
            if !on {
                servo.velocity_loop = None;
                continue;
            }
            servo.law = ServoLaw { stiffness: k, damping: b, torque_max: tmax.min(joint.torque_limit), backlash: joint.law.backlash };
            if kv > 0.0 {
                // Entering the velocity mode, the integral starts at the joint.
                let reference = servo.velocity_loop.map_or(servo.position, |v| v.reference);
                let v = crate::servo::VelocityLoop { reference, velocity: kw / kv, scale: kv / k, offset: (kg + push) / k, windup: servo.law.torque_max / kv };
                servo.goal = v.scale * v.reference + v.offset;
                servo.velocity_loop = Some(v);
            } else {
                servo.velocity_loop = None;
                if k > 0.0 {
                    servo.goal = kg / k;
                }
            }
        }
    }

    /// A port onto every bus, in order, for a controller; wire time adds to `busy`. The
    /// servos report the present values they hold.
    pub fn ports(&mut self) -> Vec<Port<'_>> {
        self.ports_sensing(None)
    }

    /// As [`Self::ports`], the servos reporting the joints from `sensing`'s history as
    /// they were when each built its status.
    pub fn ports_sensing<'a>(&'a mut self, sensing: Option<&'a Sensing<'a>>) -> Vec<Port<'a>> {
        let (time, read_timeout) = (self.time, self.read_timeout);
        let mut out = Vec::new();
        let parts = self.buses.iter_mut().zip(self.busy.iter_mut()).zip(self.faults.iter_mut()).zip(self.encoder.iter_mut()).zip(&self.joint_of);
        for ((((bus, busy), faults), encoder), joint_of) in parts {
            let read_start = *busy;
            out.push(Port { bus, busy, faults: faults.as_mut(), time, bytes: 0, sensing, encoder, joint_of, read_start, read_timeout });
        }
        out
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

/// A servo's present values from its joint's state: the encoder reads the joint with
/// its `noise` (rad), in whole ticks; each servo of a joint carries its share of the torque.
fn write_present(t: &mut dynamixel::table::ControlTable, joint: &robots::Joint, servo: &Servo, noise: f64) {
    let share = servo.torque() / joint.ids.len() as f64;
    let unit = t.model.current_unit();
    t.set(table::PRESENT_POSITION, joint.ticks(servo.position + noise) as i64);
    t.set(table::PRESENT_VELOCITY, (servo.velocity * joint.wire_scale * 60.0 / (2.0 * std::f64::consts::PI) / 0.229).round() as i64);
    t.set(table::PRESENT_CURRENT, (share / joint.stall_torque * joint.stall_current / unit).round() as i64);
    t.set(table::PRESENT_PWM, (share / joint.stall_torque * 885.0).round().clamp(-885.0, 885.0) as i64);
    t.set(table::MOVING, (servo.velocity.abs() > 0.01) as i64);
}

/// One bus as a controller sees it: instructions become packets on the emulated wire.
pub struct Port<'a> {
    bus: &'a mut Bus,
    busy: &'a mut f64,
    faults: Option<&'a mut crate::faults::BusFaults>,
    time: f64,
    /// Bytes sent and received through this port.
    pub bytes: u64,
    sensing: Option<&'a Sensing<'a>>,
    encoder: &'a mut Option<(worlds::SplitMix64, f64)>,
    joint_of: &'a std::collections::BTreeMap<u8, usize>,
    /// Wire time of the bus when the port was opened, s.
    read_start: f64,
    read_timeout: f64,
}

/// `request` through `bus` at run time `t`, with the bus's injected faults: the request
/// as the servos get it, and the statuses as they reach the controller; with the bytes
/// the servos put on the wire (lost ones included).
pub fn transact(bus: &mut Bus, faults: Option<&mut crate::faults::BusFaults>, t: f64, request: &[u8]) -> (dynamixel::Transaction, usize) {
    transact_sensing(bus, faults, t, request, &mut |_, _, _| {})
}

/// As [`transact`], `sense` setting each answering servo's present values (see
/// [`Bus::transact_sensing`]).
pub fn transact_sensing(bus: &mut Bus, faults: Option<&mut crate::faults::BusFaults>, t: f64, request: &[u8], sense: &mut dyn FnMut(u8, f64, &mut Device)) -> (dynamixel::Transaction, usize) {
    match faults {
        Some(f) => {
            let mut x = bus.transact_sensing(&f.instruction(t, request), sense);
            let sent = x.response.len();
            x.response = f.statuses(t, x.response);
            (x, sent)
        }
        None => {
            let x = bus.transact_sensing(request, sense);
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
    /// `packet` on the wire: the statuses that came back, and the transaction's wire time.
    fn send(&mut self, packet: &[u8]) -> (Vec<u8>, f64) {
        let (t, sent) = match self.sensing {
            None => transact(self.bus, self.faults.as_deref_mut(), self.time, packet),
            Some(sensing) => {
                let (encoder, joint_of) = (&mut *self.encoder, self.joint_of);
                let begun = sensing.start + (*self.busy - self.read_start);
                let mut sense = |id: u8, at: f64, d: &mut Device| {
                    let Some(&j) = joint_of.get(&id) else { return };
                    let Some((servos, late)) = sensing.history.at(begun + at) else { return };
                    if late {
                        sensing.late.set(sensing.late.get() + 1);
                    }
                    let noise = encoder.as_mut().map_or(0.0, |(rng, sd)| *sd * rng.normal());
                    write_present(&mut d.table, &sensing.robot.joints[j], &servos[j], noise);
                };
                transact_sensing(self.bus, self.faults.as_deref_mut(), self.time, packet, &mut sense)
            }
        };
        // Lost and corrupted bytes took their time on the wire all the same.
        *self.busy += t.duration;
        self.bytes += (packet.len() + sent) as u64;
        (t.response, t.duration)
    }
}

impl ServoBus for Port<'_> {
    fn sync_write(&mut self, addr: u16, len: u16, data: &[(u8, Vec<u8>)]) -> Result<(), PlannerError> {
        let packet = instructions::sync_write(addr, len, data).map_err(|(id, n)| PlannerError::Bus(format!("sync write to ID {id}: {n} bytes for a {len}-byte item")))?;
        self.send(&packet);
        Ok(())
    }

    fn sync_read(&mut self, addr: u16, len: u16, ids: &[u8]) -> Result<Vec<Option<planners::control::Reading>>, PlannerError> {
        let (response, wire) = self.send(&instructions::sync_read(addr, len, ids));
        // Status: error byte then data; accepted unless it reports an error (the alert bit is not one).
        let readings = instructions::readings(&response, ids);
        if readings.iter().any(Option::is_none) {
            // Fewer frames than statuses asked for (a status lost, or a header or length
            // hit so that no frame parses): the controller waited out its timeout, as
            // `chimney control`'s client does (a frame failing its CRC counts as arrived).
            // The line was quiet that long, and the servos dropped any partial packet.
            let frames = dynamixel::codec::Parser::new().feed(&response).len();
            if frames < ids.len() {
                *self.busy += (self.read_timeout - wire).max(0.0);
            }
            self.bus.silence();
        }
        Ok(readings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sync read of SiLVIA's left chain (18 servos, 1 Mbps, RDT 0) begun at 10 ms, with
    /// the joints turning 0.01 rad every 1 ms step: each status reports the joint at the
    /// step in which its servo built it, `(14 + 18) + k · 15` bytes of 10 µs into the read.
    #[test]
    fn each_status_reports_the_joint_when_its_servo_built_it() {
        let path = robots::find_robot("silvia", std::path::Path::new(".")).unwrap();
        let robot = RobotModel::load(path).unwrap();
        let mut hw = RobotHardware::new(&robot, BusSettings::default());
        let mut history = SensedHistory::default();
        let dt = 1e-3;
        for step in 0..16 {
            let t = step as f64 * dt;
            let servos: Vec<Servo> = robot.joints.iter().map(|j| {
                let mut s = Servo::new(j.law, 0.0);
                s.position = 0.01 * step as f64;
                s
            }).collect();
            history.record(t, &servos);
        }
        let start = 0.010;
        let sensing = Sensing { history: &history, robot: &robot, start, late: Default::default() };
        let mut ports = hw.ports_sensing(Some(&sensing));
        let ids: Vec<u8> = ports[0].bus.devices.keys().copied().collect();
        assert_eq!(ids.len(), 18);
        let readings = ports[0].sync_read(table::PRESENT_POSITION, 4, &ids).unwrap();
        for (k, r) in readings.iter().enumerate() {
            let built = start + (14 + 18 + 15 * k) as f64 * 10e-6;
            let step = ((built + 1e-9) / dt).floor();
            let ticks = i32::from_le_bytes(r.as_ref().unwrap().data[..4].try_into().unwrap());
            assert_eq!(ticks, robots::radians_to_ticks(0.01 * step), "servo {} built its status at {:.3} ms", ids[k], built * 1e3);
        }
        // The read spans 3.02 ms: its statuses come from three steps, none late.
        let steps: std::collections::BTreeSet<i32> = readings.iter().map(|r| i32::from_le_bytes(r.as_ref().unwrap().data[..4].try_into().unwrap())).collect();
        assert_eq!(steps.len(), 3, "{steps:?}");
        drop(ports);
        assert_eq!(sensing.late.get(), 0);
        // Begun at the newest step, every status is built after it: late, reporting it.
        let sensing = Sensing { history: &history, robot: &robot, start: 0.015, late: Default::default() };
        let mut ports = hw.ports_sensing(Some(&sensing));
        ports[0].sync_read(table::PRESENT_POSITION, 4, &ids).unwrap();
        drop(ports);
        assert_eq!(sensing.late.get(), 18);
    }
}
