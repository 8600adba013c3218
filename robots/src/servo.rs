//! The Dynamixel position-mode firmware law (Protocol 2.0, operating modes 3 and 4),
//! from shared/reference/dynamixel-notes.md.
//!
//! The firmware computes PWM duty `= KPP·e` with `KPP = P/128` (e in ticks, 4096 per
//! revolution, duty in units of 1/885), capped by Goal PWM. Torque is duty times stall
//! torque, and back-EMF gives a viscous term `b = tau_stall / omega_no_load`. Per servo:
//!
//! `tau = clamp(Kp_eff·(goal − q) − b·ω, −tau_max, tau_max)`,
//! `Kp_eff = P · (1/128)·(4096/2π)/885 · tau_stall`.
//!
//! Servos of a pair add torque, stiffness and damping.

use std::f64::consts::PI;

/// Position ticks per revolution (Goal and Present Position); tick 2048 is joint angle 0.
pub const TICKS_PER_REV: f64 = 4096.0;
pub const CENTER_TICK: i32 = 2048;

/// Joint angle (rad) to a Goal Position value.
pub fn radians_to_ticks(q: f64) -> i32 {
    CENTER_TICK + (q * TICKS_PER_REV / (2.0 * PI)).round() as i32
}

/// A Present/Goal Position value to a joint angle (rad).
pub fn ticks_to_radians(t: i32) -> f64 {
    (t - CENTER_TICK) as f64 * 2.0 * PI / TICKS_PER_REV
}

/// Goal PWM register value for 100 % duty.
pub const GOAL_PWM_FULL: u16 = 885;

/// `Kp_eff / (P · tau_stall)`, 1/rad: (1/128)·(4096/2π)/885 ≈ 0.0057548.
pub const KP_PER_REGISTER_PER_STALL: f64 = (1.0 / 128.0) * (4096.0 / (2.0 * PI)) / GOAL_PWM_FULL as f64;

/// The joint-level law of one joint driven by `n` identical servos.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ServoLaw {
    /// Joint stiffness, N·m/rad (all servos of the joint together).
    pub stiffness: f64,
    /// Viscous damping from back-EMF, N·m·s/rad.
    pub damping: f64,
    /// Largest torque the joint can give, N·m.
    pub torque_max: f64,
    /// Gear backlash: the play of the gear train, rad (0 = none): a dead band of half of
    /// it each side of the position error (section 4.3). Loading one way the joint's
    /// torque starts half the play past its goal, the other way half the play short of
    /// it, so the zero-force point shifts by the whole play between loading directions
    /// (Fig 4.3).
    pub backlash: f64,
}

impl ServoLaw {
    /// The law for `servos` servos of stall torque `stall_torque` (N·m) and no-load speed
    /// `no_load_speed` (rad/s), set to `p_gain` and `goal_pwm`, with the joint's torque
    /// also capped at `torque_limit`.
    pub fn from_registers(
        servos: usize,
        stall_torque: f64,
        no_load_speed: f64,
        p_gain: u16,
        goal_pwm: u16,
        torque_limit: f64,
    ) -> Self {
        let n = servos as f64;
        let duty_cap = (goal_pwm.min(GOAL_PWM_FULL) as f64) / GOAL_PWM_FULL as f64;
        ServoLaw {
            stiffness: n * KP_PER_REGISTER_PER_STALL * p_gain as f64 * stall_torque,
            damping: n * stall_torque / no_load_speed,
            torque_max: (n * stall_torque * duty_cap).min(torque_limit),
            backlash: 0.0,
        }
    }

    /// The position error the spring acts on, after the backlash dead band.
    pub fn effective_error(&self, error: f64) -> f64 {
        let half = 0.5 * self.backlash;
        if error > half {
            error - half
        } else if error < -half {
            error + half
        } else {
            0.0
        }
    }

    /// Joint torque for position error `goal − q` (rad) and joint speed `omega` (rad/s).
    pub fn torque(&self, error: f64, omega: f64) -> f64 {
        let tau = self.stiffness * self.effective_error(error) - self.damping * omega;
        tau.clamp(-self.torque_max, self.torque_max)
    }

    /// The goal offset that preloads the joint against its gear play for a load `tau`
    /// (N·m, the torque the servo must take, so that it delivers `−tau`): half the play
    /// the way the servo pushes, subtracted from the goal; zero for no load or no play.
    pub fn preload(&self, tau: f64) -> f64 {
        if tau == 0.0 { 0.0 } else { tau.signum() * 0.5 * self.backlash }
    }

    /// The error at which the spring alone saturates, rad.
    pub fn saturation_error(&self) -> f64 {
        self.torque_max / self.stiffness + 0.5 * self.backlash
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_round_trip_within_half_a_tick() {
        for q in [-1.3, -0.001, 0.0, 0.4, 2.7] {
            assert!((ticks_to_radians(radians_to_ticks(q)) - q).abs() <= PI / TICKS_PER_REV + 1e-12);
        }
        assert_eq!(radians_to_ticks(0.0), 2048);
        assert_eq!(radians_to_ticks(PI), 4096);
    }

    #[test]
    fn constant_matches_the_notes() {
        assert!((KP_PER_REGISTER_PER_STALL - 0.0057548).abs() < 1e-7);
    }

    #[test]
    fn mx106_at_12v_matches_the_notes() {
        // dynamixel-notes.md: MX-106, 8.4 N·m, 45 rpm, P 850 -> 41 N·m/rad, 11.7 deg, b 1.8.
        let law = ServoLaw::from_registers(1, 8.4, 45.0 * 2.0 * PI / 60.0, 850, 885, f64::INFINITY);
        assert!((law.stiffness - 41.09).abs() < 0.05, "{}", law.stiffness);
        assert!((law.saturation_error().to_degrees() - 11.7).abs() < 0.05);
        assert!((law.damping - 1.78).abs() < 0.01);
    }

    #[test]
    fn a_pair_adds_and_goal_pwm_caps() {
        let one = ServoLaw::from_registers(1, 12.5, 4.712, 850, 885, 100.0);
        let pair = ServoLaw::from_registers(2, 12.5, 4.712, 850, 885, 100.0);
        assert!((pair.stiffness - 2.0 * one.stiffness).abs() < 1e-12);
        assert!((pair.torque_max - 25.0).abs() < 1e-12);
        let half = ServoLaw::from_registers(2, 12.5, 4.712, 850, 442, 100.0);
        assert!((half.torque_max - 25.0 * 442.0 / 885.0).abs() < 1e-9);
        assert_eq!(pair.torque(1.0, 0.0), 25.0);
        assert_eq!(pair.torque(-1.0, 0.0), -25.0);
    }

    #[test]
    fn backlash_is_a_dead_band() {
        let mut law = ServoLaw::from_registers(2, 12.5, 4.712, 850, 885, 25.0);
        law.backlash = 0.01;
        assert_eq!(law.torque(0.004, 0.0), 0.0);
        assert!((law.torque(0.015, 0.0) - law.stiffness * 0.01).abs() < 1e-12);
        assert!((law.torque(-0.015, 0.0) + law.stiffness * 0.01).abs() < 1e-12);
    }
}
