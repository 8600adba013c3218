//! Dynamixel Protocol 2.0 on the wire, with nothing of the simulator in it:
//! [`codec`] (packets, CRC, stuffing, streaming parser), [`table`] (MX-106 and
//! XM430-W350 control tables), [`device`] and [`bus`] (emulated servos, dispatch and
//! wire timing, byte-exact with the official ROBOTIS SDK), [`instructions`] (the packets
//! a controller sends, and reading the status packets back), [`transport`] (the
//! emulated bus in-process, a pseudo-terminal or a real serial port at 1 Mbps),
//! [`client`] (ping, read/write, sync and bulk read/write with timeouts and retries),
//! and [`witmotion`] (the serial format of the IMU an outside controller reads).

pub mod bus;
pub mod client;
pub mod codec;
pub mod device;
mod error;
pub mod fuzzing;
pub mod hex;
pub mod instructions;
#[cfg(unix)]
pub mod pty;
pub mod table;
pub mod transport;
pub mod witmotion;

pub use bus::{Bus, BusSettings, Transaction};
pub use client::{Client, ClientStats};
pub use device::Device;
pub use error::DynamixelError;
pub use table::Model;
pub use transport::{Serial, Transport};
