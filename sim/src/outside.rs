//! Outside clients on the robot's buses (the ROBOTIS SDK, a robot's own code, or
//! `chimney control` in another process), one pseudo-terminal a bus: their bytes go
//! through the emulated bus each step and the answers back, and the goals and gains they
//! write drive the joints. With an IMU port, the body's IMU streams there in the
//! WitMotion WT901 format ([`dynamixel::witmotion`]) at [`IMU_RATE`].

use crate::hardware::RobotHardware;
use crate::physics::Physics;
use crate::servo::Servo;
use crate::SimError;
use dynamixel::pty::Pty;
use dynamixel::witmotion::{self, Reading};
use robots::RobotModel;
use worlds::Scenario;

/// Output rate of the IMU port, Hz of simulated time (the WT901's highest).
pub const IMU_RATE: f64 = 200.0;

pub struct Outside {
    pub hardware: RobotHardware,
    ptys: Vec<Pty>,
    /// Bytes a client sent before the run started, per bus, served at the first step.
    pending: Vec<Vec<u8>>,
    imu: Option<Pty>,
    /// Steps since the last IMU frame, and steps between frames.
    imu_steps: (u64, u64),
    /// Bytes carried, both ways.
    pub bytes: u64,
}

impl Outside {
    /// Opens a pseudo-terminal for each of the robot's buses, and one for the IMU.
    pub fn open(hardware: RobotHardware, robot: &RobotModel, scenario: &Scenario, imu: bool) -> Result<Self, SimError> {
        let open = || Pty::open().map_err(|e| SimError::field(scenario, "--dxl-pty", e.to_string()));
        let ptys = robot.buses.iter().map(|_| open()).collect::<Result<Vec<_>, _>>()?;
        let imu = if imu { Some(open()?) } else { None };
        let every = ((1.0 / IMU_RATE) / scenario.physics.dt).round().max(1.0) as u64;
        Ok(Outside { hardware, pending: vec![Vec::new(); ptys.len()], ptys, imu, imu_steps: (every, every), bytes: 0 })
    }

    /// The device path of each bus's terminal, and of the IMU's.
    pub fn paths(&self) -> (Vec<String>, Option<String>) {
        (self.ptys.iter().map(|p| p.path.clone()).collect(), self.imu.as_ref().map(|p| p.path.clone()))
    }

    /// Answers what a client reads (pings, reads: a controller's check of the servos)
    /// from the state at the start, and waits for its first write, which is kept for the
    /// first step: the run starts when the controller starts to drive. False if no write
    /// came within `timeout`.
    pub fn wait_for_client(&mut self, robot: &RobotModel, servos: &[Servo], timeout: std::time::Duration) -> bool {
        use dynamixel::codec::{inst, Frame, Parser};
        let writes = [inst::WRITE, inst::REG_WRITE, inst::ACTION, inst::FACTORY_RESET, inst::REBOOT, inst::CLEAR, inst::SYNC_WRITE, inst::BULK_WRITE];
        self.hardware.sense(robot, servos, 0.0);
        let until = std::time::Instant::now() + timeout;
        while std::time::Instant::now() < until {
            for (k, pty) in self.ptys.iter_mut().enumerate() {
                self.pending[k].extend(pty.read_available());
                let mut parser = Parser::new();
                let frames = parser.feed(&self.pending[k]);
                if frames.iter().any(|f| matches!(f, Frame::Packet(p) if writes.contains(&p.kind))) {
                    return true;
                }
                if !frames.is_empty() && parser.pending() == 0 {
                    let bytes = std::mem::take(&mut self.pending[k]);
                    let t = self.hardware.buses[k].transact(&bytes);
                    self.bytes += (bytes.len() + t.response.len()) as u64;
                    let _ = pty.write_all(&t.response);
                }
            }
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        false
    }

    /// One step: present values from the joints, each terminal's bytes through its bus,
    /// answers back, then goals and gains to the joints; the IMU's frames when due.
    pub fn serve(&mut self, now: f64, robot: &RobotModel, dt: f64, servos: &mut [Servo], physics: &Physics, imu_model: &mut crate::imu::Imu) {
        let hw = &mut self.hardware;
        hw.inject_due(now, 0);
        hw.sense(robot, servos, dt);
        for (k, pty) in self.ptys.iter_mut().enumerate() {
            let mut bytes = std::mem::take(&mut self.pending[k]);
            bytes.extend(pty.read_available());
            if bytes.is_empty() {
                continue;
            }
            let (t, sent) = hw.transact(k, now, &bytes);
            self.bytes += (bytes.len() + sent) as u64;
            if !t.response.is_empty() {
                let _ = pty.write_all(&t.response);
            }
        }
        hw.actuate(robot, servos);
        if let Some(imu) = self.imu.as_mut() {
            self.imu_steps.0 += 1;
            if self.imu_steps.0 >= self.imu_steps.1 {
                self.imu_steps.0 = 0;
                let q = imu_model.read();
                let w = q.inverse() * physics.body_velocity().1; // body frame, as the sensor reads it
                let mut frames = witmotion::encode(&Reading::Quaternion([q.w, q.i, q.j, q.k])).to_vec();
                frames.extend(witmotion::encode(&Reading::AngularVelocity([w.x, w.y, w.z])));
                let _ = imu.write_some(&frames);
            }
        }
    }
}
