//! Controllers: what the robot's computer runs in the loop. They reach the servos only
//! through a [`ServoBus`]: Dynamixel instructions out, status data in. The simulator
//! serves it with an emulated bus (byte-exact packets); on the robot, an SDK port would.

pub mod climb;
pub mod gait;
pub mod servos;
pub mod stance;
mod wire;

use crate::PlannerError;
pub use dynamixel::instructions::Reading;
use std::f64::consts::PI;

/// Control-table addresses the controllers use (Protocol 2.0, MX-106 2.0 and X series).
pub mod addr {
    pub use dynamixel::table::{GOAL_POSITION, GOAL_PWM, HARDWARE_ERROR_STATUS, POSITION_P_GAIN, PRESENT_CURRENT, PRESENT_POSITION, TORQUE_ENABLE};
}

/// The instructions a controller sends (Protocol 2.0 sync write / sync read).
pub trait ServoBus {
    /// Writes `data` (one `len`-byte item per servo) at `addr` to each `(id, data)`.
    fn sync_write(&mut self, addr: u16, len: u16, data: &[(u8, Vec<u8>)]) -> Result<(), PlannerError>;
    /// Reads `len` bytes at `addr` from each id, with each status's alert bit; `None`
    /// where no valid status came back.
    fn sync_read(&mut self, addr: u16, len: u16, ids: &[u8]) -> Result<Vec<Option<Reading>>, PlannerError>;
}

/// Position ticks per revolution; tick 2048 is joint angle 0.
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
}
