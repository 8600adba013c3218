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
    /// Gear backlash: the play of the gear train, rad (0 = none). The spring acts on the
    /// position error through it with hysteresis ([`ServoLaw::transmitted_error`]).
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

    /// The position error the spring acts on through the gear play, given the error
    /// `error = goal − q` now and the transmitted error `last` of the step before: the
    /// play operator (section 4.3, Fig 4.3). The transmitted error follows the error only
    /// once the error is more than half the play away from it, and otherwise keeps its
    /// value: loading from rest it is the error less half the play (a dead band), and on
    /// reversal the torque holds until the gears have crossed the play, so the zero-force
    /// point shifts by the whole play between loading directions.
    pub fn transmitted_error(&self, error: f64, last: f64) -> f64 {
        let half = 0.5 * self.backlash;
        last.clamp(error - half, error + half)
    }

    /// The transmitted error loading from rest to `error` (no reversal): the dead band.
    pub fn loaded_error(&self, error: f64) -> f64 {
        self.transmitted_error(error, 0.0)
    }

    /// Joint torque for the transmitted position error `transmitted` (rad, see
    /// [`ServoLaw::transmitted_error`]; without backlash `goal − q`) and joint speed
    /// `omega` (rad/s).
    pub fn torque(&self, transmitted: f64, omega: f64) -> f64 {
        let tau = self.stiffness * transmitted - self.damping * omega;
        tau.clamp(-self.torque_max, self.torque_max)
    }

    /// The error at which the spring alone saturates loading from rest, rad.
    pub fn saturation_error(&self) -> f64 {
        self.torque_max / self.stiffness + 0.5 * self.backlash
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn backlash_loads_as_a_dead_band_and_unloads_with_hysteresis() {
        let mut law = ServoLaw::from_registers(2, 12.5, 4.712, 850, 885, 25.0);
        law.backlash = 0.01;
        // Loading from rest: a dead band of half the play each side.
        assert_eq!(law.loaded_error(0.004), 0.0);
        assert!((law.torque(law.loaded_error(0.015), 0.0) - law.stiffness * 0.01).abs() < 1e-12);
        assert!((law.torque(law.loaded_error(-0.015), 0.0) + law.stiffness * 0.01).abs() < 1e-12);
        // A cycle 0 → +0.02 → −0.02 → +0.02 in small steps: the torque on the way back holds
        // until the error has come back by the whole play, and it is zero at −play/2
        // coming down but at +play/2 going up: the zero-force points differ by the play.
        let path: Vec<f64> = (0..=250).map(|k| 0.02 * (k as f64 / 50.0 * std::f64::consts::FRAC_PI_2).sin()).collect();
        let mut p = 0.0;
        let mut zeros = Vec::new();
        let mut last_tau = 0.0;
        for w in path.windows(2) {
            p = law.transmitted_error(w[1], p);
            let tau = law.torque(p, 0.0);
            if (last_tau > 0.0 && tau <= 0.0) || (last_tau < 0.0 && tau >= 0.0) {
                zeros.push(w[1]);
            }
            last_tau = tau;
        }
        assert_eq!(zeros.len(), 2, "{zeros:?}");
        assert!((zeros[0] + 0.005).abs() < 1e-3 && (zeros[1] - 0.005).abs() < 1e-3, "zero-force errors {zeros:?}");
        // Just after the peak the torque is still the peak's.
        let mut p = law.transmitted_error(0.02, 0.0);
        let peak = law.torque(p, 0.0);
        p = law.transmitted_error(0.012, p);
        assert_eq!(law.torque(p, 0.0), peak);
    }
}
