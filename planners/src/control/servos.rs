//! The servos of a robot as a controller addresses them: per bus, which id drives which
//! joint; power-up (P gain, goal PWM, goal, torque on); and one exchange per cycle
//! (goal sync write, present position sync read).

use super::{addr, radians_to_ticks, ticks_to_radians, ServoBus};
use crate::PlannerError;
use robots::RobotModel;

/// What a controller saw of its position reads: servos asked again in the same cycle
/// (a status lost or corrupted), and reads still missing after that.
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

#[derive(Debug, Clone)]
pub struct ServoGroup {
    /// Per bus: the servos on it as (joint index, id), by id.
    servos: Vec<Vec<(usize, u8)>>,
    p_gain: Vec<u16>,
    goal_pwm: Vec<u16>,
    /// Whether the servos have been powered up.
    pub started: bool,
    /// Joint angles read back in the last cycle (mean of each joint's servos), rad.
    pub present: Vec<Option<f64>>,
    /// Cycles run.
    pub cycles: u64,
    pub stats: ReadStats,
}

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
            servos,
            p_gain: robot.joints.iter().map(|j| j.p_gain).collect(),
            goal_pwm: robot.joints.iter().map(|j| j.goal_pwm).collect(),
            started: false,
            present: vec![None; robot.joints.len()],
            cycles: 0,
            stats: ReadStats::default(),
        }
    }

    /// One cycle on every bus (`buses[k]` is bus k of the robot): power-up the first
    /// time, then `goals` (rad, per joint) out and present positions in.
    pub fn exchange(&mut self, goals: &[f64], buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        for (k, bus) in buses.iter_mut().enumerate() {
            let servos = &self.servos[k];
            let each = |f: &dyn Fn(usize) -> Vec<u8>| -> Vec<(u8, Vec<u8>)> { servos.iter().map(|&(j, id)| (id, f(j))).collect() };
            let goal = |j: usize| radians_to_ticks(goals[j]).to_le_bytes().to_vec();
            if !self.started {
                bus.sync_write(addr::POSITION_P_GAIN, 2, &each(&|j| self.p_gain[j].to_le_bytes().to_vec()))?;
                bus.sync_write(addr::GOAL_PWM, 2, &each(&|j| self.goal_pwm[j].to_le_bytes().to_vec()))?;
                bus.sync_write(addr::GOAL_POSITION, 4, &each(&goal))?;
                bus.sync_write(addr::TORQUE_ENABLE, 1, &each(&|_| vec![1]))?;
            }
            bus.sync_write(addr::GOAL_POSITION, 4, &each(&goal))?;
            let ids: Vec<u8> = servos.iter().map(|&(_, id)| id).collect();
            let mut read = bus.sync_read(addr::PRESENT_POSITION, 4, &ids)?;
            // Servos whose status did not come back (lost, or failed its CRC) are asked
            // once more; a joint with no reading keeps none this cycle.
            let missing: Vec<usize> = (0..ids.len()).filter(|&k| read[k].as_ref().is_none_or(|d| d.len() != 4)).collect();
            if !missing.is_empty() {
                self.stats.retries += 1;
                let again = bus.sync_read(addr::PRESENT_POSITION, 4, &missing.iter().map(|&k| ids[k]).collect::<Vec<u8>>())?;
                for (&k, d) in missing.iter().zip(again) {
                    if d.is_some() {
                        read[k] = d;
                    }
                }
                self.stats.missing += missing.iter().filter(|&&k| read[k].is_none()).count() as u64;
            }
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
