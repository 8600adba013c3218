//! A controller on a real wire: the [`ServoBus`] of a [`dynamixel::Client`], over any
//! transport (a serial port to the robot, or to the simulator's pseudo-terminals).

use super::ServoBus;
use crate::PlannerError;

impl<T: dynamixel::Transport> ServoBus for dynamixel::Client<T> {
    fn sync_write(&mut self, addr: u16, len: u16, data: &[(u8, Vec<u8>)]) -> Result<(), PlannerError> {
        dynamixel::Client::sync_write(self, addr, len, data).map_err(|e| PlannerError::Bus(e.to_string()))
    }

    fn sync_read(&mut self, addr: u16, len: u16, ids: &[u8]) -> Result<Vec<Option<super::Reading>>, PlannerError> {
        dynamixel::Client::sync_read_status(self, addr, len, ids).map_err(|e| PlannerError::Bus(e.to_string()))
    }
}
