//! Servos that fail at a time (`[[faults.servos]]`): torque off (Torque Enable cleared,
//! as after a brown-out reset), silent (cut off the data line, holding its last goal),
//! or the firmware's overload shutdown (Hardware Error Status bit 5, the alert bit in
//! every status after, torque off). Applied to the emulated servos' control tables, so
//! the controller sees them only as a real one would: through the bus.

use dynamixel::table::{HARDWARE_ERROR_STATUS, TORQUE_ENABLE};
use dynamixel::Bus;
use robots::RobotModel;
use worlds::{ServoFault, ServoFaultKind};

/// Overload bit of Hardware Error Status (e-Manual, MX-106 2.0 and X series).
pub const OVERLOAD_BIT: i64 = 0x20;

/// One scheduled servo fault.
#[derive(Debug, Clone)]
pub struct ServoFailure {
    pub spec: ServoFault,
    pub joint: usize,
    /// The servos it strikes: (bus, id).
    pub servos: Vec<(usize, u8)>,
    /// When it was applied: run time, s, and bus cycles run before it.
    pub injected: Option<(f64, u64)>,
    /// When the controller found it: run time, s, and bus cycles run by then, and what
    /// it saw.
    pub detected: Option<(f64, u64, String)>,
}

#[derive(Debug, Clone, Default)]
pub struct ServoFailures {
    pub list: Vec<ServoFailure>,
}

impl ServoFailures {
    /// The scheduled faults of `faults` on `robot` (joints and IDs checked by `Loaded`).
    pub fn new(robot: &RobotModel, faults: &[ServoFault]) -> Self {
        let list = faults
            .iter()
            .filter_map(|f| {
                let joint = robot.joints.iter().position(|j| j.name == f.joint)?;
                let j = &robot.joints[joint];
                let servos = j.ids.iter().filter(|id| f.id.is_none_or(|x| x == **id)).map(|&id| (j.bus, id)).collect();
                Some(ServoFailure { spec: f.clone(), joint, servos, injected: None, detected: None })
            })
            .collect();
        ServoFailures { list }
    }

    /// Applies the faults due at run time `t` (`cycles` bus cycles run so far) to the
    /// servos on `buses`; true if any was applied.
    pub fn inject(&mut self, t: f64, cycles: u64, buses: &mut [Bus]) -> bool {
        let mut any = false;
        for f in self.list.iter_mut().filter(|f| f.injected.is_none() && t + 1e-9 >= f.spec.at) {
            for &(b, id) in &f.servos {
                let bus = &mut buses[b];
                match f.spec.kind {
                    ServoFaultKind::Silent => bus.unplug(id),
                    kind => {
                        let table = &mut bus.device_mut(id).expect("the robot's servos are on its buses").table;
                        if kind == ServoFaultKind::Overload {
                            table.set(HARDWARE_ERROR_STATUS, table.get(HARDWARE_ERROR_STATUS) | OVERLOAD_BIT);
                        }
                        table.set(TORQUE_ENABLE, 0);
                    }
                }
            }
            f.injected = Some((t, cycles));
            any = true;
        }
        any
    }

    /// The controller found servo `id` of bus `bus` at fault at `t`, `cycles` bus cycles
    /// into the run, seeing `seen`: the fault it belongs to, if one was injected there.
    pub fn detected(&mut self, bus: usize, id: u8, t: f64, cycles: u64, seen: String) -> bool {
        match self.list.iter_mut().find(|f| f.injected.is_some() && f.servos.contains(&(bus, id))) {
            Some(f) => {
                if f.detected.is_none() {
                    f.detected = Some((t, cycles, seen));
                }
                true
            }
            None => false,
        }
    }
}
