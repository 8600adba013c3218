//! A joint's servo: the firmware law of `robots::ServoLaw` run on a rapier multibody
//! joint motor.
//!
//! Rapier's `MotorModel::ForceBased` motor is an implicit spring-damper,
//! `tau = k (target − q) − c q̇`, clamped at `max_force`: with `k` the servo stiffness,
//! `c` its back-EMF damping and `max_force` its torque limit, it is the firmware law
//! integrated implicitly (stable at any stiffness). Rapier does not report the motor
//! torque of a multibody, so the servo reports its own, from the same law and state.
//! Backlash is a dead band: inside it the motor target follows the joint.

use robots::ServoLaw;
use serde::Serialize;

/// The state of one servo-driven joint.
#[derive(Debug, Clone, Serialize)]
pub struct Servo {
    pub law: ServoLaw,
    /// Goal position, rad.
    pub goal: f64,
    /// Whether the motor is on (Torque Enable). Off: the joint is free.
    pub torque_enabled: bool,
    /// Last measured position and speed, rad and rad/s.
    pub position: f64,
    pub velocity: f64,
}

impl Servo {
    pub fn new(law: ServoLaw, goal: f64) -> Self {
        Servo { law, goal, torque_enabled: true, position: goal, velocity: 0.0 }
    }

    /// Torque the servo applies at the last measured state, N·m.
    pub fn torque(&self) -> f64 {
        if self.torque_enabled {
            self.law.torque(self.goal - self.position, self.velocity)
        } else {
            0.0
        }
    }

    /// Torque the law asks for before the clamp, N·m: above `torque_max` the servo is
    /// over-torqued (it saturates).
    pub fn demand(&self) -> f64 {
        if self.torque_enabled {
            self.law.stiffness * self.law.effective_error(self.goal - self.position) - self.law.damping * self.velocity
        } else {
            0.0
        }
    }

    /// `(target, stiffness, damping, max_torque)` for the rapier motor.
    pub fn motor_command(&self) -> (f64, f64, f64, f64) {
        if !self.torque_enabled {
            return (self.position, 0.0, 0.0, 0.0);
        }
        let e = self.goal - self.position;
        let target = self.position + self.law.effective_error(e);
        (target, self.law.stiffness, self.law.damping, self.law.torque_max)
    }
}
