//! The servos of a robot as a controller addresses them: per bus, which id drives which
//! joint; power-up (P gain, goal PWM, goal, torque on); and one exchange per cycle
//! (goal sync write, present position sync read).

use super::{addr, radians_to_ticks, ticks_to_radians, ServoBus};
use crate::PlannerError;
use robots::RobotModel;

/// What a controller saw of its position reads: reads asked again in the same cycle
/// (a status lost or corrupted), and servo reads still missing after the retries.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct ReadStats {
    pub retries: u64,
    pub missing: u64,
}

impl std::ops::Add for ReadStats {
    type Output = ReadStats;
    fn add(self, o: ReadStats) -> ReadStats {
        ReadStats { retries: self.retries + o.retries, missing: self.missing + o.missing }
    }
}

/// How a controller keeps watch over its servos beyond the position reads, which carry
/// each status's alert bit: a servo whose hardware error is latched (alert) has its
/// Hardware Error Status read in the same cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Watch {
    /// Read every servo's Torque Enable once in this many cycles, a share of the servos
    /// each cycle (one sync read); 0 = never. A servo whose torque went off without a
    /// hardware error is found only this way.
    pub torque_every: u32,
    /// Cycles in a row without a status (after the same-cycle retry) before a servo is
    /// declared silent.
    pub silent_after: u32,
}

impl Default for Watch {
    fn default() -> Self {
        Watch { torque_every: 3, silent_after: 3 }
    }
}

/// What a controller found wrong with a servo, from what the bus showed it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AlarmKind {
    /// No status came back for [`Watch::silent_after`] cycles.
    Silent,
    /// Torque Enable read 0 without a hardware error.
    TorqueOff,
    /// The alert bit, and the Hardware Error Status bits (0: they could not be read).
    HardwareError(u8),
    /// Its power-up settings never read back (within [`MAX_POWER_UP_CYCLES`]).
    PowerUp,
}

/// A servo the controller found at fault.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ServoAlarm {
    /// Joint index, bus index and servo ID.
    pub joint: usize,
    pub bus: usize,
    pub id: u8,
    pub kind: AlarmKind,
    /// The controller cycle that found it, and its run time, s.
    pub cycle: u64,
    pub time: f64,
}

impl AlarmKind {
    /// What the controller saw, in words.
    pub fn describe(&self) -> String {
        match *self {
            AlarmKind::Silent => "no status packet came back".into(),
            AlarmKind::TorqueOff => "Torque Enable read 0".into(),
            AlarmKind::HardwareError(0) => "alert bit set (Hardware Error Status not read)".into(),
            AlarmKind::PowerUp => format!("its power-up settings did not read back in {MAX_POWER_UP_CYCLES} cycles"),
            AlarmKind::HardwareError(bits) => {
                let names = [(0x01, "input voltage"), (0x04, "overheating"), (0x08, "motor encoder"), (0x10, "electrical shock"), (0x20, "overload")];
                let said: Vec<&str> = names.iter().filter(|(b, _)| bits & b != 0).map(|(_, n)| *n).collect();
                format!("Hardware Error Status 0x{bits:02X} ({})", said.join(", "))
            }
        }
    }
}

#[derive(Debug, Clone)]
pub struct ServoGroup {
    /// Per bus: the servos on it as (joint index, id), by id.
    servos: Vec<Vec<(usize, u8)>>,
    p_gain: Vec<u16>,
    goal_pwm: Vec<u16>,
    /// Per joint: its wire angle per joint unit (`robots::Joint::wire_scale`).
    wire_scale: Vec<f64>,
    /// Whether the servos have been powered up.
    pub started: bool,
    /// Joint angles read back in the last cycle (mean of each joint's servos), rad.
    pub present: Vec<Option<f64>>,
    /// Cycles run.
    pub cycles: u64,
    pub stats: ReadStats,
    pub watch: Watch,
    /// Per bus, per servo (in `servos` order): cycles in a row without a status.
    unanswered: Vec<Vec<u32>>,
    /// Servos found at fault, in the order found (each once).
    pub alarms: Vec<ServoAlarm>,
    /// Cycles spent powering up so far, and per bus, per servo which of its settings
    /// (Torque Enable, P gain, Goal PWM) it has read back.
    pub power_up_cycles: u32,
    confirmed: Vec<Vec<[bool; 3]>>,
}

/// Position reads asked again in one cycle for servos whose status did not come back
/// (as the SDK client's default retries).
pub const READ_RETRIES: u32 = 2;

/// Cycles the power-up is repeated for servos that do not read back their settings.
pub const MAX_POWER_UP_CYCLES: u32 = 10;

impl ServoGroup {
    pub fn new(robot: &RobotModel) -> Self {
        let mut servos = vec![Vec::new(); robot.buses.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            for &id in &joint.ids {
                servos[joint.bus].push((j, id));
            }
        }
        for s in &mut servos {
            s.sort_by_key(|&(_, id)| id);
        }
        ServoGroup {
            unanswered: servos.iter().map(|s| vec![0; s.len()]).collect(),
            confirmed: servos.iter().map(|s| vec![[false; 3]; s.len()]).collect(),
            servos,
            // An actuator given by its law is behind a law bridge, whose P gain of 800
            // gives the law as robot.toml states it.
            p_gain: robot.joints.iter().map(|j| if j.model_number.is_none() { dynamixel::table::LAW_BRIDGE_UNITY_P_GAIN } else { j.p_gain }).collect(),
            wire_scale: robot.joints.iter().map(|j| j.wire_scale).collect(),
            goal_pwm: robot.joints.iter().map(|j| j.goal_pwm).collect(),
            started: false,
            present: vec![None; robot.joints.len()],
            cycles: 0,
            stats: ReadStats::default(),
            watch: Watch::default(),
            alarms: Vec::new(),
            power_up_cycles: 0,
        }
    }

    pub fn with_watch(mut self, watch: Watch) -> Self {
        self.watch = watch;
        self
    }

    /// Whether any servo has been found at fault.
    pub fn faulted(&self) -> bool {
        !self.alarms.is_empty()
    }

    fn alarm(&mut self, t: f64, bus: usize, k: usize, kind: AlarmKind) {
        let (joint, id) = self.servos[bus][k];
        if !self.alarms.iter().any(|a| a.bus == bus && a.id == id) {
            self.alarms.push(ServoAlarm { joint, bus, id, kind, cycle: self.cycles, time: t });
        }
    }

    /// One cycle at run time `t` on every bus (`buses[k]` is bus k of the robot):
    /// [`ServoGroup::send`] then [`ServoGroup::receive`], back to back (on a real wire;
    /// the simulator runs the halves when their packets are on its emulated wire).
    pub fn exchange(&mut self, t: f64, goals: &[f64], buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        self.send(goals, buses)?;
        self.receive(t, buses)
    }

    /// The power-up settings each servo is to show: (address, length, per servo data).
    fn power_up(&self, k: usize) -> [(u16, u16, Vec<(u8, Vec<u8>)>); 3] {
        let each = |f: &dyn Fn(usize) -> Vec<u8>| -> Vec<(u8, Vec<u8>)> { self.servos[k].iter().map(|&(j, id)| (id, f(j))).collect() };
        [
            (addr::TORQUE_ENABLE, 1, each(&|_| vec![1])),
            (addr::POSITION_P_GAIN, 2, each(&|j| self.p_gain[j].to_le_bytes().to_vec())),
            (addr::GOAL_PWM, 2, each(&|j| self.goal_pwm[j].to_le_bytes().to_vec())),
        ]
    }

    /// The first half of a cycle: `goals` (rad, per joint) out on every bus, after the
    /// power-up writes until they are confirmed.
    pub fn send(&mut self, goals: &[f64], buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        for (k, bus) in buses.iter_mut().enumerate() {
            let goal: Vec<(u8, Vec<u8>)> = self.servos[k].iter().map(|&(j, id)| (id, radians_to_ticks(goals[j] * self.wire_scale[j]).to_le_bytes().to_vec())).collect();
            // Power-up (gains and PWM, the goal, then torque on) to the servos that have
            // not confirmed it yet: one confirmed keeps what it showed, and a fault that
            // strikes it later is not written over.
            let pending: Vec<usize> = (0..self.servos[k].len()).filter(|&i| self.confirmed[k][i].contains(&false)).collect();
            if !self.started && !pending.is_empty() {
                let only = |items: &[(u8, Vec<u8>)]| -> Vec<(u8, Vec<u8>)> { pending.iter().map(|&i| items[i].clone()).collect() };
                let [on, p_gain, pwm] = self.power_up(k);
                bus.sync_write(p_gain.0, p_gain.1, &only(&p_gain.2))?;
                bus.sync_write(pwm.0, pwm.1, &only(&pwm.2))?;
                bus.sync_write(addr::GOAL_POSITION, 4, &only(&goal))?;
                bus.sync_write(on.0, on.1, &only(&on.2))?;
            }
            bus.sync_write(addr::GOAL_POSITION, 4, &goal)?;
        }
        Ok(())
    }

    /// The second half of a cycle at run time `t`: present positions in on every bus,
    /// keeping watch (see [`Watch`]); during power-up, its settings read back.
    pub fn receive(&mut self, t: f64, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        for (k, bus) in buses.iter_mut().enumerate() {
            let servos = self.servos[k].clone();
            let ids: Vec<u8> = servos.iter().map(|&(_, id)| id).collect();
            if !self.started {
                // A sync write gets no status, so a corrupted one would go unnoticed:
                // each setting is read back from the servos that have not shown it yet
                // (a corrupted write is ignored, so a shown value stays), and the
                // power-up repeated until every servo has.
                for (n, (a, len, want)) in self.power_up(k).into_iter().enumerate() {
                    let ask: Vec<usize> = (0..ids.len()).filter(|&i| !self.confirmed[k][i][n]).collect();
                    if ask.is_empty() {
                        continue;
                    }
                    let got = bus.sync_read(a, len, &ask.iter().map(|&i| ids[i]).collect::<Vec<u8>>())?;
                    for (&i, r) in ask.iter().zip(got) {
                        self.confirmed[k][i][n] = r.is_some_and(|r| r.data == want[i].1);
                    }
                }
            }
            let mut read = bus.sync_read(addr::PRESENT_POSITION, 4, &ids)?;
            let valid = |r: &Option<super::Reading>| r.as_ref().is_some_and(|r| r.data.len() == 4);
            // Servos whose status did not come back (lost, or failed its CRC) are asked
            // again, up to READ_RETRIES times in the cycle; a joint with no reading keeps
            // none this cycle.
            let mut tries = 0;
            loop {
                let missing: Vec<usize> = (0..ids.len()).filter(|&i| !valid(&read[i])).collect();
                if missing.is_empty() {
                    break;
                }
                if tries == READ_RETRIES {
                    self.stats.missing += missing.len() as u64;
                    break;
                }
                tries += 1;
                self.stats.retries += 1;
                let again = bus.sync_read(addr::PRESENT_POSITION, 4, &missing.iter().map(|&i| ids[i]).collect::<Vec<u8>>())?;
                for (&i, r) in missing.iter().zip(again) {
                    if r.is_some() {
                        read[i] = r;
                    }
                }
            }
            let mut sum = vec![(0.0, 0usize); self.present.len()];
            for (i, (&(j, _), r)) in servos.iter().zip(&read).enumerate() {
                match r.as_ref().filter(|r| r.data.len() == 4) {
                    Some(r) => {
                        let d = &r.data;
                        sum[j].0 += ticks_to_radians(i32::from_le_bytes([d[0], d[1], d[2], d[3]])) / self.wire_scale[j];
                        sum[j].1 += 1;
                        self.unanswered[k][i] = 0;
                    }
                    None => {
                        self.unanswered[k][i] += 1;
                        if self.unanswered[k][i] >= self.watch.silent_after.max(1) {
                            self.alarm(t, k, i, AlarmKind::Silent);
                        }
                    }
                }
            }
            for &(j, _) in &servos {
                self.present[j] = (sum[j].1 > 0).then(|| sum[j].0 / sum[j].1 as f64);
            }
            // A newly latched hardware error: which one (asked once; the alert bit stays
            // set in every status until the servo is rebooted).
            let known = |id: u8| self.alarms.iter().any(|a| a.bus == k && a.id == id);
            let alerting: Vec<usize> = (0..ids.len()).filter(|&i| read[i].as_ref().is_some_and(|r| r.alert) && !known(ids[i])).collect();
            if !alerting.is_empty() {
                let status = bus.sync_read(addr::HARDWARE_ERROR_STATUS, 1, &alerting.iter().map(|&i| ids[i]).collect::<Vec<u8>>())?;
                for (&i, r) in alerting.iter().zip(status) {
                    let bits = r.and_then(|r| r.data.first().copied()).unwrap_or(0);
                    self.alarm(t, k, i, AlarmKind::HardwareError(bits));
                }
            }
            // This cycle's share of the Torque Enable watch.
            let every = self.watch.torque_every as u64;
            if every > 0 && self.started {
                let share: Vec<usize> = (0..ids.len()).filter(|&i| i as u64 % every == self.cycles % every).collect();
                if !share.is_empty() {
                    let enabled = bus.sync_read(addr::TORQUE_ENABLE, 1, &share.iter().map(|&i| ids[i]).collect::<Vec<u8>>())?;
                    for (&i, r) in share.iter().zip(enabled) {
                        if r.as_ref().is_some_and(|r| r.data == [0]) {
                            self.alarm(t, k, i, AlarmKind::TorqueOff);
                        }
                    }
                }
            }
        }
        if !self.started {
            self.power_up_cycles += 1;
            let unconfirmed: Vec<(usize, usize)> = (0..self.servos.len()).flat_map(|k| (0..self.servos[k].len()).map(move |i| (k, i))).filter(|&(k, i)| self.confirmed[k][i].contains(&false)).collect();
            if unconfirmed.is_empty() {
                self.started = true;
            } else if self.power_up_cycles >= MAX_POWER_UP_CYCLES {
                // Servos that never confirmed their settings.
                for (k, i) in unconfirmed {
                    self.alarm(t, k, i, AlarmKind::PowerUp);
                }
                self.started = true;
            }
        }
        self.cycles += 1;
        Ok(())
    }
}
