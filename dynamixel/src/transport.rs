//! Byte transports a [`crate::Client`] talks through: the emulated [`Bus`] in-process,
//! or a serial port ([`Serial`]: a USB-RS485 adapter such as the U2D2, or the slave side
//! of a pseudo-terminal the simulator serves).

use crate::codec::Parser;
use crate::{Bus, DynamixelError};
use std::io::{Read, Write};
use std::time::{Duration, Instant};

pub trait Transport {
    /// Where the bytes go, for messages: a device path, or `emulated`.
    fn name(&self) -> &str;
    /// Sends `request`, then gathers what comes back until `expect` frames are complete
    /// or `timeout` has passed (`expect` 0: returns once sent).
    fn exchange(&mut self, request: &[u8], expect: usize, timeout: Duration) -> Result<Vec<u8>, DynamixelError>;
}

/// The emulated bus answers at once (its wire time is in the transaction, not waited).
impl Transport for Bus {
    fn name(&self) -> &str {
        "emulated"
    }
    fn exchange(&mut self, request: &[u8], _expect: usize, _timeout: Duration) -> Result<Vec<u8>, DynamixelError> {
        Ok(self.transact(request).response)
    }
}

/// A serial port in raw mode, 8N1.
pub struct Serial {
    port: Box<dyn serialport::SerialPort>,
    path: String,
}

impl Serial {
    /// Opens `path` at `baud` (SiLVIA's buses: 1 Mbps).
    pub fn open(path: &str, baud: u32) -> Result<Self, DynamixelError> {
        if !std::path::Path::new(path).exists() {
            return Err(DynamixelError::Open { port: path.into(), message: "no such device".into() });
        }
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(1))
            .open()
            .map_err(|e| DynamixelError::Open { port: path.into(), message: e.to_string() })?;
        Ok(Serial { port, path: path.into() })
    }

    fn io(&self, e: impl std::fmt::Display) -> DynamixelError {
        DynamixelError::Io { port: self.path.clone(), message: e.to_string() }
    }

    /// Every byte that has arrived, without waiting (a sensor's stream).
    pub fn read_available(&mut self) -> Result<Vec<u8>, DynamixelError> {
        let n = self.port.bytes_to_read().map_err(|e| self.io(e))? as usize;
        let mut buf = vec![0u8; n];
        if n > 0 {
            let got = self.port.read(&mut buf).map_err(|e| self.io(e))?;
            buf.truncate(got);
        }
        Ok(buf)
    }

    /// Drops what has arrived and not been read.
    pub fn clear_input(&mut self) -> Result<(), DynamixelError> {
        self.port.clear(serialport::ClearBuffer::Input).map_err(|e| self.io(e))
    }
}

impl Transport for Serial {
    fn name(&self) -> &str {
        &self.path
    }

    fn exchange(&mut self, request: &[u8], expect: usize, timeout: Duration) -> Result<Vec<u8>, DynamixelError> {
        // Late answers to an earlier, timed-out request are not this one's.
        self.port.clear(serialport::ClearBuffer::Input).map_err(|e| self.io(e))?;
        self.port.write_all(request).map_err(|e| self.io(e))?;
        self.port.flush().map_err(|e| self.io(e))?;
        let mut bytes = Vec::new();
        if expect == 0 {
            return Ok(bytes);
        }
        let (deadline, mut parser, mut frames) = (Instant::now() + timeout, Parser::new(), 0);
        let mut buf = [0u8; 1024];
        loop {
            match self.port.read(&mut buf) {
                Ok(0) => return Err(self.io("the other end closed the port")),
                Ok(n) => {
                    bytes.extend_from_slice(&buf[..n]);
                    frames += parser.feed(&buf[..n]).len();
                    if frames >= expect {
                        return Ok(bytes);
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut || e.kind() == std::io::ErrorKind::WouldBlock => {}
                Err(e) => return Err(self.io(e)),
            }
            if Instant::now() >= deadline {
                return Ok(bytes);
            }
        }
    }
}
