//! Controllers: what the robot's computer runs in the loop. They reach the servos only
//! through a [`ServoBus`]: Dynamixel instructions out, status data in. The simulator
//! serves it with an emulated bus (byte-exact packets); on the robot, an SDK port would.

pub mod admittance;
pub mod climb;
pub mod gait;
pub mod transition_gait;
pub mod servos;
pub mod stance;
mod wire;

use crate::PlannerError;
pub use dynamixel::instructions::Reading;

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

/// Position ticks on the wire (4096 a turn, 2048 at zero): a joint's own, for a sliding
/// joint on a law bridge, by `robots::Joint::ticks`.
pub use robots::{radians_to_ticks, ticks_to_radians, CENTER_TICK, TICKS_PER_REV};
