//! Control tables of the MX-106 (2.0 firmware, model 321) and the XM430-W350 (model
//! 1020): addresses, sizes, access, EEPROM lock, power-on defaults and ranges, from
//! shared/reference/dynamixel-notes.md and the ROBOTIS e-Manual; and of the law bridge
//! ([`Model::LawBridge`]), a Protocol 2.0 device fronting an actuator that is not a
//! Dynamixel.

use crate::codec::err;

/// The servo models the emulator knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    Mx106,
    Xm430W350,
    /// A Protocol 2.0 device (a microcontroller on the bus, as ROBOTIS's Dynamixel2Arduino
    /// slave makes of one) fronting an actuator given by its law: a hobby servo, a
    /// quasi-direct drive, a gripper's slide. Its control table is the X series' at the
    /// items a position controller uses (Torque Enable, Position P Gain, Goal PWM, Goal
    /// and Present Position, Present Current, Hardware Error Status), its defaults the
    /// XM430's; it runs position mode (3) only. Its Position P Gain scales the law's
    /// stiffness ([`LAW_BRIDGE_UNITY_P_GAIN`] = the law as given), Goal PWM its torque
    /// limit (885 = all of it), as a Dynamixel's do; its Goal and Present Position are
    /// 4096 ticks a turn, or a sliding joint's length per tick. Model number
    /// [`LAW_BRIDGE_MODEL_NUMBER`] (chosen by chimney: a real bridge's firmware reports
    /// the same).
    LawBridge,
}

/// The law bridge's model number (control table address 0): "LB".
pub const LAW_BRIDGE_MODEL_NUMBER: u16 = 0x4C42;

/// The law bridge's Position P Gain that gives its actuator's law as robot.toml states it
/// (the XM430's power-on default).
pub const LAW_BRIDGE_UNITY_P_GAIN: u16 = 800;

impl Model {
    pub fn from_number(n: u16) -> Option<Model> {
        match n {
            321 => Some(Model::Mx106),
            1020 => Some(Model::Xm430W350),
            LAW_BRIDGE_MODEL_NUMBER => Some(Model::LawBridge),
            _ => None,
        }
    }
    pub fn number(self) -> u16 {
        match self {
            Model::Mx106 => 321,
            Model::Xm430W350 => 1020,
            Model::LawBridge => LAW_BRIDGE_MODEL_NUMBER,
        }
    }
    /// Firmware version reported by ping.
    pub fn firmware(self) -> u8 {
        match self {
            Model::Mx106 => 45,
            Model::Xm430W350 => 46,
            Model::LawBridge => 1,
        }
    }
    /// Fast sync/bulk read are X-series instructions.
    pub fn has_fast_read(self) -> bool {
        self == Model::Xm430W350
    }
    /// Current unit, A per count (Present/Goal Current).
    pub fn current_unit(self) -> f64 {
        match self {
            Model::Mx106 => 3.36e-3,
            Model::Xm430W350 => 2.69e-3,
            Model::LawBridge => 1e-3,
        }
    }
}

/// Size of the table: addresses 0..=661.
pub const TABLE_SIZE: usize = 662;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    R,
    RW,
}

/// Which values a write may carry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    Any,
    /// A fixed range; outside it is a Data Range Error.
    Span(i64, i64),
    /// One of these values; otherwise a Data Range Error.
    OneOf(&'static [i64]),
    /// Within ± the value of the limit item at this address; outside is a Data Limit Error.
    Symmetric(u16),
    /// Goal Position: between Min and Max Position Limit in position mode, ±1048575
    /// in extended position mode; outside is a Data Limit Error.
    Position,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Item {
    pub name: &'static str,
    pub addr: u16,
    pub size: u8,
    pub access: Access,
    /// EEPROM items (address < 64) are locked while Torque Enable is 1.
    pub eeprom: bool,
    /// Power-on default for MX-106 and XM430-W350.
    pub default: [i64; 2],
    pub range: Range,
}

macro_rules! item {
    ($name:literal, $addr:literal, $size:literal, $acc:ident, $mx:expr, $xm:expr, $range:expr) => {
        Item { name: $name, addr: $addr, size: $size, access: Access::$acc, eeprom: $addr < 64, default: [$mx, $xm], range: $range }
    };
}

pub const TORQUE_ENABLE: u16 = 64;
pub const LED: u16 = 65;
pub const STATUS_RETURN_LEVEL: u16 = 68;
pub const REGISTERED_INSTRUCTION: u16 = 69;
pub const HARDWARE_ERROR_STATUS: u16 = 70;
pub const OPERATING_MODE: u16 = 11;
pub const ID: u16 = 7;
pub const BAUD_RATE: u16 = 8;
pub const RETURN_DELAY_TIME: u16 = 9;
pub const MAX_POSITION_LIMIT: u16 = 48;
pub const MIN_POSITION_LIMIT: u16 = 52;
pub const POSITION_P_GAIN: u16 = 84;
pub const POSITION_I_GAIN: u16 = 82;
pub const POSITION_D_GAIN: u16 = 80;
pub const GOAL_PWM: u16 = 100;
pub const GOAL_CURRENT: u16 = 102;
pub const GOAL_VELOCITY: u16 = 104;
pub const VELOCITY_I_GAIN: u16 = 76;
pub const VELOCITY_P_GAIN: u16 = 78;
pub const GOAL_POSITION: u16 = 116;
pub const MOVING: u16 = 122;
pub const PRESENT_PWM: u16 = 124;
pub const PRESENT_CURRENT: u16 = 126;
pub const PRESENT_VELOCITY: u16 = 128;
pub const PRESENT_POSITION: u16 = 132;
pub const PRESENT_INPUT_VOLTAGE: u16 = 144;
pub const PRESENT_TEMPERATURE: u16 = 146;

/// Every item of both tables (the indirect address/data blocks are plain RW storage).
pub const ITEMS: &[Item] = &[
    item!("Model Number", 0, 2, R, 321, 1020, Range::Any),
    item!("Model Information", 2, 4, R, 0, 0, Range::Any),
    item!("Firmware Version", 6, 1, R, 45, 46, Range::Any),
    item!("ID", 7, 1, RW, 1, 1, Range::Span(0, 252)),
    item!("Baud Rate", 8, 1, RW, 1, 1, Range::Span(0, 7)),
    item!("Return Delay Time", 9, 1, RW, 250, 250, Range::Span(0, 254)),
    item!("Drive Mode", 10, 1, RW, 0, 0, Range::Span(0, 13)),
    item!("Operating Mode", 11, 1, RW, 3, 3, Range::OneOf(&[0, 1, 3, 4, 5, 16])),
    item!("Secondary ID", 12, 1, RW, 255, 255, Range::Span(0, 255)),
    item!("Protocol Type", 13, 1, RW, 2, 2, Range::OneOf(&[1, 2])),
    item!("Homing Offset", 20, 4, RW, 0, 0, Range::Span(-1_044_479, 1_044_479)),
    item!("Moving Threshold", 24, 4, RW, 10, 10, Range::Span(0, 1023)),
    item!("Temperature Limit", 31, 1, RW, 80, 80, Range::Span(0, 100)),
    item!("Max Voltage Limit", 32, 2, RW, 160, 160, Range::Span(95, 160)),
    item!("Min Voltage Limit", 34, 2, RW, 95, 95, Range::Span(95, 160)),
    item!("PWM Limit", 36, 2, RW, 885, 885, Range::Span(0, 885)),
    item!("Current Limit", 38, 2, RW, 2047, 1193, Range::Span(0, 2047)),
    item!("Velocity Limit", 44, 4, RW, 210, 200, Range::Span(0, 1023)),
    item!("Max Position Limit", 48, 4, RW, 4095, 4095, Range::Span(0, 4095)),
    item!("Min Position Limit", 52, 4, RW, 0, 0, Range::Span(0, 4095)),
    item!("Shutdown", 63, 1, RW, 52, 52, Range::Span(0, 255)),
    item!("Torque Enable", 64, 1, RW, 0, 0, Range::OneOf(&[0, 1])),
    item!("LED", 65, 1, RW, 0, 0, Range::OneOf(&[0, 1])),
    item!("Status Return Level", 68, 1, RW, 2, 2, Range::OneOf(&[0, 1, 2])),
    item!("Registered Instruction", 69, 1, R, 0, 0, Range::Any),
    item!("Hardware Error Status", 70, 1, R, 0, 0, Range::Any),
    item!("Velocity I Gain", 76, 2, RW, 1920, 1920, Range::Span(0, 16383)),
    item!("Velocity P Gain", 78, 2, RW, 100, 100, Range::Span(0, 16383)),
    item!("Position D Gain", 80, 2, RW, 0, 0, Range::Span(0, 16383)),
    item!("Position I Gain", 82, 2, RW, 0, 0, Range::Span(0, 16383)),
    item!("Position P Gain", 84, 2, RW, 850, 800, Range::Span(0, 16383)),
    item!("Feedforward 2nd Gain", 88, 2, RW, 0, 0, Range::Span(0, 16383)),
    item!("Feedforward 1st Gain", 90, 2, RW, 0, 0, Range::Span(0, 16383)),
    item!("Bus Watchdog", 98, 1, RW, 0, 0, Range::Span(0, 127)),
    item!("Goal PWM", 100, 2, RW, 885, 885, Range::Symmetric(36)),
    item!("Goal Current", 102, 2, RW, 2047, 1193, Range::Symmetric(38)),
    item!("Goal Velocity", 104, 4, RW, 0, 0, Range::Symmetric(44)),
    item!("Profile Acceleration", 108, 4, RW, 0, 0, Range::Span(0, 32767)),
    item!("Profile Velocity", 112, 4, RW, 0, 0, Range::Span(0, 32767)),
    item!("Goal Position", 116, 4, RW, 2048, 2048, Range::Position),
    item!("Realtime Tick", 120, 2, R, 0, 0, Range::Any),
    item!("Moving", 122, 1, R, 0, 0, Range::Any),
    item!("Moving Status", 123, 1, R, 0, 0, Range::Any),
    item!("Present PWM", 124, 2, R, 0, 0, Range::Any),
    item!("Present Current", 126, 2, R, 0, 0, Range::Any),
    item!("Present Velocity", 128, 4, R, 0, 0, Range::Any),
    item!("Present Position", 132, 4, R, 2048, 2048, Range::Any),
    item!("Velocity Trajectory", 136, 4, R, 0, 0, Range::Any),
    item!("Position Trajectory", 140, 4, R, 0, 0, Range::Any),
    item!("Present Input Voltage", 144, 2, R, 120, 120, Range::Any),
    item!("Present Temperature", 146, 1, R, 35, 35, Range::Any),
];

/// Indirect address/data blocks: byte-wide RW storage (addresses 168-251, 578-661).
fn indirect(addr: u16) -> bool {
    (168..=251).contains(&addr) || (578..=661).contains(&addr)
}

pub fn item_at(addr: u16) -> Option<&'static Item> {
    ITEMS.iter().find(|i| i.addr == addr)
}

/// One servo's control table: bytes plus the model they follow.
#[derive(Debug, Clone)]
pub struct ControlTable {
    pub model: Model,
    bytes: [u8; TABLE_SIZE],
}

impl ControlTable {
    /// Power-on defaults, with ID `id`.
    pub fn new(model: Model, id: u8) -> Self {
        let mut t = ControlTable { model, bytes: [0; TABLE_SIZE] };
        t.reset_all();
        t.set(ID, id as i64);
        t
    }

    fn default_of(&self, item: &Item) -> i64 {
        match item.addr {
            0 => self.model.number() as i64,
            6 => self.model.firmware() as i64,
            _ => item.default[if self.model == Model::Mx106 { 0 } else { 1 }],
        }
    }

    fn reset_all(&mut self) {
        self.bytes = [0; TABLE_SIZE];
        for item in ITEMS {
            self.set(item.addr, self.default_of(item));
        }
    }

    /// Factory reset: `keep_id`, `keep_baud` as options 0x01 / 0x02 say.
    pub fn factory_reset(&mut self, keep_id: bool, keep_baud: bool) {
        let (id, baud) = (self.get(ID), self.get(BAUD_RATE));
        self.reset_all();
        self.set(ID, if keep_id { id } else { 1 });
        if keep_baud {
            self.set(BAUD_RATE, baud);
        }
    }

    /// Reboot: RAM items (address >= 64) back to their defaults; EEPROM kept.
    pub fn reboot(&mut self) {
        for item in ITEMS.iter().filter(|i| !i.eeprom) {
            self.set(item.addr, self.default_of(item));
        }
        for a in (168..=251).chain(578..=661) {
            self.bytes[a] = 0;
        }
    }

    /// The value of the item at `addr` (sign-extended for 2- and 4-byte items).
    pub fn get(&self, addr: u16) -> i64 {
        let item = item_at(addr).expect("a defined item");
        let a = addr as usize;
        match item.size {
            1 => self.bytes[a] as i64,
            2 => i16::from_le_bytes([self.bytes[a], self.bytes[a + 1]]) as i64,
            _ => i32::from_le_bytes([self.bytes[a], self.bytes[a + 1], self.bytes[a + 2], self.bytes[a + 3]]) as i64,
        }
    }

    /// Sets an item, bypassing access rules (the simulation side).
    pub fn set(&mut self, addr: u16, value: i64) {
        let item = item_at(addr).expect("a defined item");
        let a = addr as usize;
        let bytes = (value as i32).to_le_bytes();
        self.bytes[a..a + item.size as usize].copy_from_slice(&bytes[..item.size as usize]);
    }

    /// Raw bytes `[addr, addr + len)`, or an Access Error past the table.
    pub fn read(&self, addr: u16, len: u16) -> Result<&[u8], u8> {
        let (a, n) = (addr as usize, len as usize);
        if n == 0 || a + n > TABLE_SIZE {
            return Err(err::ACCESS);
        }
        Ok(&self.bytes[a..a + n])
    }

    /// Checks a write from the bus without applying it: every byte must belong to a
    /// writable item written whole, EEPROM unlocked, and each value in range.
    pub fn check_write(&self, addr: u16, data: &[u8]) -> Result<(), u8> {
        let end = addr as usize + data.len();
        if data.is_empty() || end > TABLE_SIZE {
            return Err(err::ACCESS);
        }
        let torque_on = self.get(TORQUE_ENABLE) != 0;
        let mut a = addr as usize;
        while a < end {
            if indirect(a as u16) {
                a += 1;
                continue;
            }
            let Some(item) = item_at(a as u16) else { return Err(err::ACCESS) };
            let size = item.size as usize;
            if a + size > end {
                return Err(err::DATA_LENGTH);
            }
            if item.access == Access::R || (item.eeprom && torque_on) {
                return Err(err::ACCESS);
            }
            let raw = &data[a - addr as usize..a - addr as usize + size];
            let v = match size {
                1 => raw[0] as i64,
                2 => i16::from_le_bytes([raw[0], raw[1]]) as i64,
                _ => i32::from_le_bytes([raw[0], raw[1], raw[2], raw[3]]) as i64,
            };
            self.check_value(item, v, size)?;
            a += size;
        }
        Ok(())
    }

    fn check_value(&self, item: &Item, v: i64, size: usize) -> Result<(), u8> {
        let v = if size == 1 { v & 0xFF } else { v };
        match item.range {
            Range::Any => Ok(()),
            Range::Span(lo, hi) => (lo..=hi).contains(&v).then_some(()).ok_or(err::DATA_RANGE),
            Range::OneOf(values) => values.contains(&v).then_some(()).ok_or(err::DATA_RANGE),
            Range::Symmetric(limit) => {
                let l = self.get(limit);
                (-l..=l).contains(&v).then_some(()).ok_or(err::DATA_LIMIT)
            }
            Range::Position => {
                let ok = match self.get(OPERATING_MODE) {
                    4 => (-1_048_575..=1_048_575).contains(&v),
                    _ => (self.get(MIN_POSITION_LIMIT)..=self.get(MAX_POSITION_LIMIT)).contains(&v),
                };
                ok.then_some(()).ok_or(err::DATA_LIMIT)
            }
        }
    }

    /// Applies a checked write.
    pub fn write(&mut self, addr: u16, data: &[u8]) {
        let a = addr as usize;
        self.bytes[a..a + data.len()].copy_from_slice(data);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_follow_the_model() {
        let mx = ControlTable::new(Model::Mx106, 2);
        let xm = ControlTable::new(Model::Xm430W350, 1);
        assert_eq!((mx.get(0), xm.get(0)), (321, 1020));
        assert_eq!((mx.get(POSITION_P_GAIN), xm.get(POSITION_P_GAIN)), (850, 800));
        assert_eq!(mx.get(ID), 2);
        assert_eq!(mx.get(RETURN_DELAY_TIME), 250);
    }

    #[test]
    fn write_rules() {
        let mut t = ControlTable::new(Model::Xm430W350, 1);
        assert_eq!(t.check_write(PRESENT_POSITION, &[0; 4]), Err(err::ACCESS));
        assert_eq!(t.check_write(GOAL_POSITION, &[0x64, 0]), Err(err::DATA_LENGTH));
        assert_eq!(t.check_write(GOAL_POSITION, &5000i32.to_le_bytes()), Err(err::DATA_LIMIT));
        assert_eq!(t.check_write(OPERATING_MODE, &[2]), Err(err::DATA_RANGE));
        assert_eq!(t.check_write(OPERATING_MODE, &[4]), Ok(()));
        t.write(TORQUE_ENABLE, &[1]);
        assert_eq!(t.check_write(OPERATING_MODE, &[4]), Err(err::ACCESS));
        assert_eq!(t.read(660, 4), Err(err::ACCESS));
        assert_eq!(t.read(660, 2).unwrap().len(), 2);
    }
}
