//! A joint's servo: the firmware law of `robots::ServoLaw` on a rapier multibody joint.
//!
//! The law `tau = clamp(k (goal − q) − b q̇, ±tau_max)` runs as the joint's own implicit
//! spring (`MultibodyJoint::set_spring`) and damping (`Multibody::damping_mut`), which
//! rapier integrates in the generalized dynamics (backward Euler, as MuJoCo does): stable
//! at any stiffness and exact at rest. A `ForceBased` motor was tried first: it is a
//! velocity constraint without warm start, and one solver iteration left the delivered
//! torque 3-5 % off the law in a static push (see the single-leg test). When the law
//! saturates, the spring's rest point is moved so that it gives exactly `±tau_max` at the
//! current state, leading by the joint's motion over the step so that the clamped torque
//! carries no spurious damping. Rapier does not report these torques, so the servo
//! reports its own, from the same law and state. Backlash is a dead band of the position error.

use robots::ServoLaw;
use serde::Serialize;

/// A joint some of whose servos run the velocity mode (Operating Mode 1): the firmware's
/// velocity loop, PI on the velocity error, is a spring on the integral of the goal
/// velocity (`reference`, rad) plus a damper toward the goal velocity. The joint's goal
/// is `scale · reference + offset` (the velocity servos' share of the stiffness, and the
/// position servos' goals with the velocity loops' proportional terms).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct VelocityLoop {
    pub reference: f64,
    /// The goal velocity the reference moves at, rad/s.
    pub velocity: f64,
    pub scale: f64,
    pub offset: f64,
    /// How far the reference may run ahead of the joint, rad (the integral held where it
    /// alone would saturate the servos: anti-windup).
    pub windup: f64,
}

/// The state of one servo-driven joint.
#[derive(Debug, Clone, Serialize)]
pub struct Servo {
    pub law: ServoLaw,
    /// Goal position, rad.
    pub goal: f64,
    /// The velocity loop, when servos of the joint run the velocity mode.
    pub velocity_loop: Option<VelocityLoop>,
    /// Whether the motor is on (Torque Enable). Off: the joint is free.
    pub torque_enabled: bool,
    /// Last measured position and speed, rad and rad/s.
    pub position: f64,
    pub velocity: f64,
}

impl Servo {
    pub fn new(law: ServoLaw, goal: f64) -> Self {
        Servo { law, goal, velocity_loop: None, torque_enabled: true, position: goal, velocity: 0.0 }
    }

    /// One physics step of `dt` s: a velocity loop's reference moves at its goal
    /// velocity, and the goal with it.
    pub fn advance(&mut self, dt: f64) {
        if let Some(v) = self.velocity_loop.as_mut() {
            v.reference = (v.reference + v.velocity * dt).clamp(self.position - v.windup, self.position + v.windup);
            self.goal = v.scale * v.reference + v.offset;
        }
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

    /// `(rest, stiffness, damping)` of the implicit joint spring that delivers the law at
    /// the last measured state. Saturated, the spring must give `±τ_max` through the
    /// step, but rapier evaluates it at the end of each substep, the joint having moved
    /// on by `ω·lag` on average (`lag = dt (s + 1) / 2s` for `s` substeps): the rest leads
    /// by as much, or the clamped servo would carry a spurious damping `k·lag` (a
    /// current-limited joint's speed levelled off at τ_max / (k·lag)).
    pub fn spring_command(&self, lag: f64) -> (f64, f64, f64) {
        if !self.torque_enabled {
            return (self.position, 0.0, 0.0);
        }
        let law = &self.law;
        let e = law.effective_error(self.goal - self.position);
        let demand = law.stiffness * e - law.damping * self.velocity;
        let rest = if demand.abs() <= law.torque_max {
            self.position + e
        } else {
            // k (rest − (q + ω·lag)) − b ω = ±tau_max
            self.position + self.velocity * lag + (law.torque_max.copysign(demand) + law.damping * self.velocity) / law.stiffness
        };
        (rest, law.stiffness, law.damping)
    }
}
