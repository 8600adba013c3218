//! The emulated Dynamixel Protocol 2.0 bus, byte-exact with the official ROBOTIS SDK:
//! [`codec`] (packets, CRC, stuffing, streaming parser), [`table`] (MX-106 and
//! XM430-W350 control tables), [`device`] (one servo), [`bus`] (dispatch and timing).

pub mod bus;
pub mod codec;
pub mod device;
pub mod fuzzing;
pub mod hardware;
pub mod hex;
#[cfg(unix)]
pub mod pty;
pub mod table;

pub use bus::{Bus, BusSettings, Transaction};
pub use device::Device;
pub use table::Model;
