//! Outside clients (the ROBOTIS SDK, a robot's own code) on the robot's buses, one
//! pseudo-terminal a bus: their bytes go through the emulated bus each step and the
//! answers back, and the goals and gains they write drive the joints.

use crate::hardware::RobotHardware;
use dynamixel::pty::Pty;
use crate::servo::Servo;
use crate::SimError;
use robots::RobotModel;
use worlds::Scenario;

pub struct Outside {
    hardware: RobotHardware,
    ptys: Vec<Pty>,
    /// Bytes carried, both ways.
    pub bytes: u64,
}

impl Outside {
    /// Opens a pseudo-terminal for each of the robot's buses.
    pub fn open(hardware: RobotHardware, robot: &RobotModel, scenario: &Scenario) -> Result<Self, SimError> {
        let ptys = robot.buses.iter().map(|_| Pty::open().map_err(|e| SimError::field(scenario, "--dxl-pty", e.to_string()))).collect::<Result<_, _>>()?;
        Ok(Outside { hardware, ptys, bytes: 0 })
    }

    /// The device path of each bus's terminal.
    pub fn paths(&self) -> Vec<String> {
        self.ptys.iter().map(|p| p.path.clone()).collect()
    }

    /// One step: present values from the joints, each terminal's bytes through its bus,
    /// answers back, then goals and gains to the joints.
    pub fn serve(&mut self, robot: &RobotModel, dt: f64, servos: &mut [Servo]) {
        let hw = &mut self.hardware;
        hw.sense(robot, servos, dt);
        for (k, pty) in self.ptys.iter_mut().enumerate() {
            let bytes = pty.read_available();
            if bytes.is_empty() {
                continue;
            }
            let t = hw.buses[k].transact(&bytes);
            self.bytes += (bytes.len() + t.response.len()) as u64;
            if !t.response.is_empty() {
                let _ = pty.write_all(&t.response);
            }
        }
        hw.actuate(robot, servos);
    }
}
