//! The stance controller: brings the servos up (gains, goal PWM, torque on) and ramps
//! every joint from its start goal to its stance goal, through the bus only.

use super::servos::ServoGroup;
use super::ServoBus;
use crate::PlannerError;
use robots::RobotModel;

/// Ramps joint goals from `start` to `target` (rad, per `RobotModel::joints`) over `ramp` s.
#[derive(Debug, Clone)]
pub struct StanceController {
    start: Vec<f64>,
    target: Vec<f64>,
    ramp: f64,
    pub servos: ServoGroup,
    /// The goals kept since a servo was found at fault: the ramp stops there.
    pub held: Option<Vec<f64>>,
    /// The goals last sent.
    sent: Vec<f64>,
}

/// A smooth 0→1 ramp over `[0, 1]`.
pub fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

impl StanceController {
    pub fn new(robot: &RobotModel, start: Vec<f64>, target: Vec<f64>, ramp: f64) -> Self {
        StanceController { sent: start.clone(), start, target, ramp, servos: ServoGroup::new(robot), held: None }
    }

    /// The goal of every joint at time `t`, rad.
    pub fn goals(&self, t: f64) -> Vec<f64> {
        let s = if self.ramp > 0.0 { smoothstep(t / self.ramp) } else { 1.0 };
        self.start.iter().zip(&self.target).map(|(a, b)| a + s * (b - a)).collect()
    }

    /// One control cycle at time `t` on every bus (`buses[k]` is bus k of the robot).
    /// Once a servo is found at fault the ramp stops: every servo keeps its goal.
    pub fn cycle(&mut self, t: f64, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        self.send(t, buses)?;
        self.receive(t, buses)
    }

    /// The goals of time `t` out (the first half of a cycle).
    pub fn send(&mut self, t: f64, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        let goals = self.held.clone().unwrap_or_else(|| self.goals(t));
        self.servos.send(&goals, buses)?;
        self.sent = goals;
        Ok(())
    }

    /// Present positions in at time `t` (the second half); a fault found holds the goals.
    pub fn receive(&mut self, t: f64, buses: &mut [&mut dyn ServoBus]) -> Result<(), PlannerError> {
        self.servos.receive(t, buses)?;
        if self.servos.faulted() && self.held.is_none() {
            self.held = Some(self.sent.clone());
        }
        Ok(())
    }
}
