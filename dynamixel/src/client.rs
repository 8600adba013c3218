//! The controller's side of a bus: ping, read, write, sync and bulk read/write, with a
//! timeout per exchange and retries for servos that did not answer (or answered with a
//! corrupted frame). Works over any [`Transport`].

use crate::instructions::{self, Answer, Reading};
use crate::table;
use crate::{DynamixelError, Transport};
use std::time::Duration;

/// What a client saw: exchanges, servos that timed out or sent corrupted frames, retries.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ClientStats {
    pub exchanges: u64,
    pub timeouts: u64,
    pub corrupt: u64,
    pub retries: u64,
}

/// A servo's identity, from ping and its control table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Identity {
    pub model_number: u16,
    pub firmware: u8,
}

pub struct Client<T: Transport> {
    transport: T,
    /// How long to wait for a status, per exchange.
    pub timeout: Duration,
    /// How many times a servo that did not answer is asked again.
    pub retries: u32,
    pub stats: ClientStats,
}

impl<T: Transport> Client<T> {
    /// A client with a 20 ms timeout and 2 retries.
    pub fn new(transport: T) -> Self {
        Client { transport, timeout: Duration::from_millis(20), retries: 2, stats: ClientStats::default() }
    }

    pub fn port(&self) -> &str {
        self.transport.name()
    }

    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    /// Sends `request` (rebuilt by `request` for the IDs still owed an answer) and
    /// collects one answer per ID, asking again for those missing or corrupted.
    fn ask(&mut self, ids: &[u8], request: impl Fn(&[u8]) -> Vec<u8>) -> Result<Vec<Answer>, DynamixelError> {
        let mut out = vec![Answer::Missing; ids.len()];
        let mut owed: Vec<usize> = (0..ids.len()).collect();
        for attempt in 0..=self.retries {
            if attempt > 0 {
                self.stats.retries += 1;
            }
            let asked: Vec<u8> = owed.iter().map(|&k| ids[k]).collect();
            self.stats.exchanges += 1;
            let bytes = self.transport.exchange(&request(&asked), asked.len(), self.timeout)?;
            let answers = instructions::answers(&bytes, &asked);
            let mut still = Vec::new();
            for (&k, a) in owed.iter().zip(answers) {
                match a {
                    Answer::Missing => {
                        self.stats.timeouts += 1;
                        still.push(k);
                    }
                    Answer::Corrupt => {
                        self.stats.corrupt += 1;
                        still.push(k);
                    }
                    a => out[k] = a,
                }
            }
            owed = still;
            if owed.is_empty() {
                break;
            }
        }
        Ok(out)
    }

    /// One answer, or the error it is.
    fn one(&mut self, id: u8, request: Vec<u8>) -> Result<Vec<u8>, DynamixelError> {
        let answer = self.ask(&[id], |_| request.clone())?.remove(0);
        let port = self.port().to_owned();
        match answer {
            Answer::Data(d, _) => Ok(d),
            Answer::Error(error) => Err(DynamixelError::Status { port, id, error }),
            Answer::Missing | Answer::Corrupt => Err(DynamixelError::Timeout { port, id, timeout_ms: self.timeout.as_millis() as u64, attempts: self.retries + 1 }),
        }
    }

    /// Ping: the servo's model number (and its firmware version, read from the table).
    pub fn ping(&mut self, id: u8) -> Result<Identity, DynamixelError> {
        let d = self.one(id, instructions::ping(id))?;
        if d.len() < 3 {
            return Err(DynamixelError::Reply { port: self.port().to_owned(), id, message: format!("ping answered {} bytes, not 3", d.len()) });
        }
        Ok(Identity { model_number: u16::from_le_bytes([d[0], d[1]]), firmware: d[2] })
    }

    pub fn read(&mut self, id: u8, addr: u16, len: u16) -> Result<Vec<u8>, DynamixelError> {
        let d = self.one(id, instructions::read(id, addr, len))?;
        if d.len() != len as usize {
            return Err(DynamixelError::Reply { port: self.port().to_owned(), id, message: format!("read of {len} bytes at {addr} answered {} bytes", d.len()) });
        }
        Ok(d)
    }

    /// A little-endian value of `len` (1, 2 or 4) bytes at `addr`, sign-extended.
    pub fn read_value(&mut self, id: u8, addr: u16, len: u16) -> Result<i64, DynamixelError> {
        let d = self.read(id, addr, len)?;
        Ok(match len {
            1 => d[0] as i64,
            2 => i16::from_le_bytes([d[0], d[1]]) as i64,
            _ => i32::from_le_bytes([d[0], d[1], d[2], d[3]]) as i64,
        })
    }

    pub fn write(&mut self, id: u8, addr: u16, data: &[u8]) -> Result<(), DynamixelError> {
        self.one(id, instructions::write(id, addr, data)).map(|_| ())
    }

    /// Sync write (broadcast: no status comes back).
    pub fn sync_write(&mut self, addr: u16, len: u16, data: &[(u8, Vec<u8>)]) -> Result<(), DynamixelError> {
        let packet = instructions::sync_write(addr, len, data)
            .map_err(|(id, n)| DynamixelError::Request { port: self.port().to_owned(), message: format!("sync write to ID {id}: {n} bytes for a {len}-byte item") })?;
        self.stats.exchanges += 1;
        self.transport.exchange(&packet, 0, self.timeout).map(|_| ())
    }

    /// Sync read: per ID its data, `None` where no valid status came back after the
    /// retries.
    pub fn sync_read(&mut self, addr: u16, len: u16, ids: &[u8]) -> Result<Vec<Option<Vec<u8>>>, DynamixelError> {
        Ok(self.sync_read_status(addr, len, ids)?.into_iter().map(|r| r.map(|r| r.data)).collect())
    }

    /// Sync read with each status's alert bit (as the SDK's `getError`).
    pub fn sync_read_status(&mut self, addr: u16, len: u16, ids: &[u8]) -> Result<Vec<Option<Reading>>, DynamixelError> {
        let answers = self.ask(ids, |ids| instructions::sync_read(addr, len, ids))?;
        Ok(answers.into_iter().map(Answer::reading).collect())
    }

    /// Bulk read of `(id, addr, len)`.
    pub fn bulk_read(&mut self, items: &[(u8, u16, u16)]) -> Result<Vec<Option<Vec<u8>>>, DynamixelError> {
        let ids: Vec<u8> = items.iter().map(|i| i.0).collect();
        let answers = self.ask(&ids, |owed| instructions::bulk_read(&items.iter().filter(|i| owed.contains(&i.0)).copied().collect::<Vec<_>>()))?;
        Ok(answers.into_iter().map(|a| a.reading().map(|r| r.data)).collect())
    }

    pub fn bulk_write(&mut self, items: &[(u8, u16, Vec<u8>)]) -> Result<(), DynamixelError> {
        self.stats.exchanges += 1;
        self.transport.exchange(&instructions::bulk_write(items), 0, self.timeout).map(|_| ())
    }

    /// The servo's identity and the settings a controller must agree with before it
    /// writes: model number, firmware, operating mode, position limits (ticks).
    pub fn inspect(&mut self, id: u8) -> Result<Inspection, DynamixelError> {
        let identity = self.ping(id)?;
        Ok(Inspection {
            identity,
            operating_mode: self.read_value(id, table::OPERATING_MODE, 1)? as u8,
            min_position: self.read_value(id, table::MIN_POSITION_LIMIT, 4)?,
            max_position: self.read_value(id, table::MAX_POSITION_LIMIT, 4)?,
            torque_enabled: self.read_value(id, table::TORQUE_ENABLE, 1)? != 0,
            hardware_error: self.read_value(id, table::HARDWARE_ERROR_STATUS, 1)? as u8,
        })
    }
}

/// What [`Client::inspect`] read from one servo.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Inspection {
    pub identity: Identity,
    pub operating_mode: u8,
    pub min_position: i64,
    pub max_position: i64,
    pub torque_enabled: bool,
    pub hardware_error: u8,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Bus, BusSettings, Device, Model};

    fn bus() -> Bus {
        let mut bus = Bus::new(1_000_000, BusSettings::default());
        bus.add(Device::new(Model::Mx106, 1));
        bus.add(Device::new(Model::Xm430W350, 2));
        bus
    }

    #[test]
    fn the_client_reads_and_writes_the_emulated_servos() {
        let mut c = Client::new(bus());
        assert_eq!(c.ping(1).unwrap().model_number, Model::Mx106.number());
        assert_eq!(c.ping(2).unwrap().model_number, Model::Xm430W350.number());
        c.write(2, table::GOAL_POSITION, &1234i32.to_le_bytes()).unwrap();
        assert_eq!(c.read_value(2, table::GOAL_POSITION, 4).unwrap(), 1234);
        c.sync_write(table::POSITION_P_GAIN, 2, &[(1, 700u16.to_le_bytes().to_vec()), (2, 640u16.to_le_bytes().to_vec())]).unwrap();
        let r = c.sync_read(table::POSITION_P_GAIN, 2, &[1, 2]).unwrap();
        assert_eq!(r, vec![Some(700u16.to_le_bytes().to_vec()), Some(640u16.to_le_bytes().to_vec())]);
        let b = c.bulk_read(&[(1, table::POSITION_P_GAIN, 2), (2, table::OPERATING_MODE, 1)]).unwrap();
        assert_eq!(b, vec![Some(700u16.to_le_bytes().to_vec()), Some(vec![3])]);
        assert_eq!(c.stats.retries, 0);
    }

    #[test]
    fn a_missing_servo_times_out_after_its_retries() {
        let mut c = Client::new(bus());
        let e = c.ping(9).unwrap_err();
        assert!(matches!(e, DynamixelError::Timeout { id: 9, attempts: 3, .. }), "{e}");
        assert!(e.to_string().contains("emulated") && e.to_string().contains("ID 9"), "{e}");
        assert_eq!(c.stats.retries, 2);
        // A sync read gets what answers, and None for the rest.
        let r = c.sync_read(table::PRESENT_POSITION, 4, &[1, 9, 2]).unwrap();
        assert!(r[0].is_some() && r[1].is_none() && r[2].is_some());
        // A write outside the table's range is the servo's error, named.
        let e = c.write(1, table::OPERATING_MODE, &[99]).unwrap_err();
        assert!(matches!(e, DynamixelError::Status { id: 1, .. }), "{e}");
    }
}
