//! One emulated servo: a control table and what it does with the instructions addressed
//! to it. Answers follow the firmware: the caller (the bus) decides who speaks when.

use crate::codec::{err, status};
use crate::table::*;

/// What a device answers to one instruction.
pub type Reply = Option<Vec<u8>>;

/// An emulated Dynamixel.
#[derive(Debug, Clone)]
pub struct Device {
    pub table: ControlTable,
    /// A REG WRITE waiting for ACTION: address and data.
    registered: Option<(u16, Vec<u8>)>,
    /// Present Position follows Goal Position at once while torque is on (the reference
    /// emulator of sdk-vectors.json); off when a physics joint drives the present values.
    pub ideal: bool,
}

impl Device {
    pub fn new(model: Model, id: u8) -> Self {
        Device { table: ControlTable::new(model, id), registered: None, ideal: true }
    }

    pub fn id(&self) -> u8 {
        self.table.get(ID) as u8
    }

    /// The status error byte: `code` plus the alert bit if a hardware error is latched.
    pub fn error_byte(&self, code: u8) -> u8 {
        code | if self.table.get(HARDWARE_ERROR_STATUS) != 0 { err::ALERT } else { 0 }
    }

    /// A status from this device, if its Status Return Level lets it answer `kind`
    /// (0: ping only; 1: ping and reads; 2: everything).
    pub fn status_if(&self, kind: AnswerKind, code: u8, params: &[u8]) -> Reply {
        let level = self.table.get(STATUS_RETURN_LEVEL);
        let allowed = match kind {
            AnswerKind::Ping => true,
            AnswerKind::Read => level >= 1,
            AnswerKind::Other => level >= 2,
        };
        allowed.then(|| status(self.id(), self.error_byte(code), params))
    }

    pub fn ping(&self) -> Vec<u8> {
        let m = self.table.model.number().to_le_bytes();
        status(self.id(), self.error_byte(0), &[m[0], m[1], self.table.model.firmware()])
    }

    /// READ: the bytes, or an error code.
    pub fn read(&self, addr: u16, len: u16) -> Result<Vec<u8>, u8> {
        self.table.read(addr, len).map(<[u8]>::to_vec)
    }

    /// WRITE from the bus: checked whole, applied whole or not at all.
    pub fn write(&mut self, addr: u16, data: &[u8]) -> Result<(), u8> {
        self.table.check_write(addr, data)?;
        self.check_supported(addr, data)?;
        let shut_down = self.table.get(HARDWARE_ERROR_STATUS) != 0;
        self.table.write(addr, data);
        if shut_down {
            // After a shutdown (a latched hardware error) the torque stays off until the
            // servo is rebooted (e-Manual: Reboot is for a servo that stopped on an error
            // such as overload).
            self.table.set(TORQUE_ENABLE, 0);
        }
        self.after_write();
        Ok(())
    }

    fn after_write(&mut self) {
        if self.ideal && self.table.get(TORQUE_ENABLE) != 0 {
            let goal = self.table.get(GOAL_POSITION);
            self.table.set(PRESENT_POSITION, goal);
        }
    }

    /// A servo bound to a simulated joint emulates the modes the simulator gives a law
    /// (`sim::hardware`): 1 (velocity), 3 (position), 4 (extended position) and 5
    /// (current-based position). Modes 0 (current) and 16 (PWM) answer with a Data Range
    /// Error. A law bridge runs position mode (3) alone.
    fn check_supported(&self, addr: u16, data: &[u8]) -> Result<(), u8> {
        let at = OPERATING_MODE as usize;
        let (start, end) = (addr as usize, addr as usize + data.len());
        let supported = |mode: u8| if self.table.model == Model::LawBridge { mode == 3 } else { matches!(mode, 1 | 3 | 4 | 5) };
        if (!self.ideal || self.table.model == Model::LawBridge) && (start..end).contains(&at) && !supported(data[at - start]) {
            return Err(err::DATA_RANGE);
        }
        Ok(())
    }

    pub fn reg_write(&mut self, addr: u16, data: &[u8]) -> Result<(), u8> {
        self.table.check_write(addr, data)?;
        self.check_supported(addr, data)?;
        self.registered = Some((addr, data.to_vec()));
        self.table.set(REGISTERED_INSTRUCTION, 1);
        Ok(())
    }

    /// ACTION: runs the registered write; Instruction Error without one.
    pub fn action(&mut self) -> Result<(), u8> {
        let (addr, data) = self.registered.take().ok_or(err::INSTRUCTION)?;
        self.table.set(REGISTERED_INSTRUCTION, 0);
        self.write(addr, &data)
    }

    /// FACTORY RESET with option 0xFF (all), 0x01 (keep ID), 0x02 (keep ID and baud).
    pub fn factory_reset(&mut self, option: u8) -> Result<(), u8> {
        let (keep_id, keep_baud) = match option {
            0xFF => (false, false),
            0x01 => (true, false),
            0x02 => (true, true),
            _ => return Err(err::DATA_RANGE),
        };
        self.table.factory_reset(keep_id, keep_baud);
        self.registered = None;
        Ok(())
    }

    pub fn reboot(&mut self) {
        self.table.reboot();
        self.registered = None;
    }

    /// CLEAR (0x10) with `01 44 58 4C 22`: folds the present position into one turn.
    pub fn clear(&mut self, params: &[u8]) -> Result<(), u8> {
        if params != [0x01, 0x44, 0x58, 0x4C, 0x22] {
            return Err(err::DATA_RANGE);
        }
        let p = self.table.get(PRESENT_POSITION).rem_euclid(4096);
        self.table.set(PRESENT_POSITION, p);
        Ok(())
    }
}

/// Which Status Return Level a reply needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnswerKind {
    Ping,
    Read,
    Other,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn after_a_shutdown_the_torque_stays_off_until_a_reboot() {
        let mut d = Device::new(Model::Mx106, 1);
        d.write(TORQUE_ENABLE, &[1]).unwrap();
        assert_eq!(d.table.get(TORQUE_ENABLE), 1);
        // Overload shutdown: the error latched, torque off.
        d.table.set(HARDWARE_ERROR_STATUS, 0x20);
        d.table.set(TORQUE_ENABLE, 0);
        d.write(TORQUE_ENABLE, &[1]).unwrap();
        assert_eq!(d.table.get(TORQUE_ENABLE), 0, "torque came back on over a latched error");
        assert_eq!(d.error_byte(0), err::ALERT);
        d.reboot();
        assert_eq!(d.table.get(HARDWARE_ERROR_STATUS), 0);
        d.write(TORQUE_ENABLE, &[1]).unwrap();
        assert_eq!(d.table.get(TORQUE_ENABLE), 1);
    }

    #[test]
    fn a_law_bridge_names_itself_and_runs_position_mode_only() {
        let mut d = Device::new(Model::LawBridge, 9);
        // Ping: model number 0x4C42 little-endian, then the firmware version.
        let ping = d.ping();
        assert_eq!(&ping[9..12], &[0x42, 0x4C, 1], "{ping:02X?}");
        assert_eq!(d.read(0, 2).unwrap(), vec![0x42, 0x4C]);
        assert_eq!(d.read(6, 1).unwrap(), vec![1]);
        // The X series' items at their addresses, the XM430's defaults.
        assert_eq!(d.read(POSITION_P_GAIN, 2).unwrap(), LAW_BRIDGE_UNITY_P_GAIN.to_le_bytes().to_vec());
        assert_eq!(d.read(OPERATING_MODE, 1).unwrap(), vec![3]);
        for mode in [0u8, 1, 4, 5, 16] {
            assert_eq!(d.write(OPERATING_MODE, &[mode]), Err(err::DATA_RANGE), "mode {mode}");
        }
        assert_eq!(d.write(OPERATING_MODE, &[3]), Ok(()));
        // A factory reset keeps what it is.
        d.factory_reset(0xFF).unwrap();
        assert_eq!(d.read(0, 2).unwrap(), vec![0x42, 0x4C]);
        assert_eq!(Model::from_number(LAW_BRIDGE_MODEL_NUMBER), Some(Model::LawBridge));
        assert!(!Model::LawBridge.has_fast_read());
    }
}
