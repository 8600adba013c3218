//! The stance controller: brings the servos up (gains, goal PWM, torque on) and ramps
//! every joint from its start goal to its stance goal, through the bus only.

use super::{addr, radians_to_ticks, ticks_to_radians, BusError, ServoBus};
use robots::RobotModel;

/// Ramps joint goals from `start` to `target` (rad, per `RobotModel::joints`) over `ramp` s.
#[derive(Debug, Clone)]
pub struct StanceController {
    start: Vec<f64>,
    target: Vec<f64>,
    ramp: f64,
    /// Per bus: the servos on it as (joint index, id).
    servos: Vec<Vec<(usize, u8)>>,
    p_gain: Vec<u16>,
    goal_pwm: Vec<u16>,
    started: bool,
    /// Joint angles read back in the last cycle (mean of each joint's servos), rad.
    pub present: Vec<Option<f64>>,
    /// Cycles run.
    pub cycles: u64,
}

/// A smooth 0→1 ramp over `[0, 1]`.
pub fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

impl StanceController {
    pub fn new(robot: &RobotModel, start: Vec<f64>, target: Vec<f64>, ramp: f64) -> Self {
        let mut servos = vec![Vec::new(); robot.buses.len()];
        for (j, joint) in robot.joints.iter().enumerate() {
            for &id in &joint.ids {
                servos[joint.bus].push((j, id));
            }
        }
        for s in &mut servos {
            s.sort_by_key(|&(_, id)| id);
        }
        StanceController {
            start,
            target,
            ramp,
            servos,
            p_gain: robot.joints.iter().map(|j| j.p_gain).collect(),
            goal_pwm: robot.joints.iter().map(|j| j.goal_pwm).collect(),
            started: false,
            present: vec![None; robot.joints.len()],
            cycles: 0,
        }
    }

    /// The goal of every joint at time `t`, rad.
    pub fn goals(&self, t: f64) -> Vec<f64> {
        let s = if self.ramp > 0.0 { smoothstep(t / self.ramp) } else { 1.0 };
        self.start.iter().zip(&self.target).map(|(a, b)| a + s * (b - a)).collect()
    }

    /// One control cycle at time `t` on every bus (`buses[k]` is bus k of the robot).
    pub fn cycle(&mut self, t: f64, buses: &mut [&mut dyn ServoBus]) -> Result<(), BusError> {
        let goals = self.goals(t);
        for (k, bus) in buses.iter_mut().enumerate() {
            let servos = &self.servos[k];
            let each = |f: &dyn Fn(usize) -> Vec<u8>| -> Vec<(u8, Vec<u8>)> { servos.iter().map(|&(j, id)| (id, f(j))).collect() };
            if !self.started {
                bus.sync_write(addr::POSITION_P_GAIN, 2, &each(&|j| self.p_gain[j].to_le_bytes().to_vec()))?;
                bus.sync_write(addr::GOAL_PWM, 2, &each(&|j| self.goal_pwm[j].to_le_bytes().to_vec()))?;
                bus.sync_write(addr::GOAL_POSITION, 4, &each(&|j| radians_to_ticks(goals[j]).to_le_bytes().to_vec()))?;
                bus.sync_write(addr::TORQUE_ENABLE, 1, &each(&|_| vec![1]))?;
            }
            bus.sync_write(addr::GOAL_POSITION, 4, &each(&|j| radians_to_ticks(goals[j]).to_le_bytes().to_vec()))?;
            let ids: Vec<u8> = servos.iter().map(|&(_, id)| id).collect();
            let read = bus.sync_read(addr::PRESENT_POSITION, 4, &ids)?;
            let mut sum = vec![(0.0, 0usize); self.present.len()];
            for (&(j, _), data) in servos.iter().zip(&read) {
                if let Some(d) = data.as_ref().filter(|d| d.len() == 4) {
                    sum[j].0 += ticks_to_radians(i32::from_le_bytes([d[0], d[1], d[2], d[3]]));
                    sum[j].1 += 1;
                }
            }
            for &(j, _) in servos {
                self.present[j] = (sum[j].1 > 0).then(|| sum[j].0 / sum[j].1 as f64);
            }
        }
        self.started = true;
        self.cycles += 1;
        Ok(())
    }
}
