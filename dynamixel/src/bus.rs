//! An RS-485 Dynamixel bus: the servos on it, dispatch of instruction packets, and the
//! time a transaction takes on the wire.

use crate::codec::{crc16_update, err, inst, Frame, Packet, Parser, BROADCAST, HEADER, STATUS};
use crate::device::{AnswerKind, Device, Reply};
use crate::table::RETURN_DELAY_TIME;
use std::collections::BTreeMap;

/// How the bus treats packets the firmware would ignore.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BusSettings {
    /// Answer CRC errors and unknown instructions addressed to one servo with the error
    /// status (0x03 / 0x02), as sdk-vectors.json records. Default: silence, as the firmware.
    pub answer_errors: bool,
}

/// Bytes on the wire per second at `baud`: 10 bits per byte (start, 8 data, stop).
pub fn byte_time(baud: u32) -> f64 {
    10.0 / baud as f64
}

/// A bus: the servos by ID, a byte parser, and the time the last transaction took.
#[derive(Debug, Clone)]
pub struct Bus {
    pub baud: u32,
    pub settings: BusSettings,
    pub devices: BTreeMap<u8, Device>,
    /// Servos whose data line is cut: they neither hear nor answer (they keep their state).
    pub unplugged: BTreeMap<u8, Device>,
    parser: Parser,
}

/// What one request did on the bus.
#[derive(Debug, Clone, PartialEq)]
pub struct Transaction {
    /// Every status byte the servos sent, in order.
    pub response: Vec<u8>,
    /// Wire time: request and response bytes at the baud rate, plus each answering
    /// servo's Return Delay Time (2 µs units), s.
    pub duration: f64,
}

impl Bus {
    pub fn new(baud: u32, settings: BusSettings) -> Self {
        Bus { baud, settings, devices: BTreeMap::new(), unplugged: BTreeMap::new(), parser: Parser::new() }
    }

    pub fn add(&mut self, device: Device) {
        self.devices.insert(device.id(), device);
    }

    /// Cuts servo `id` off the data line (it stays powered, holding what it was told).
    pub fn unplug(&mut self, id: u8) {
        if let Some(d) = self.devices.remove(&id) {
            self.unplugged.insert(id, d);
        }
    }

    /// Servo `id`, on the line or cut off it.
    pub fn device(&self, id: u8) -> Option<&Device> {
        self.devices.get(&id).or_else(|| self.unplugged.get(&id))
    }

    pub fn device_mut(&mut self, id: u8) -> Option<&mut Device> {
        match self.devices.get_mut(&id) {
            Some(d) => Some(d),
            None => self.unplugged.get_mut(&id),
        }
    }

    /// A silence long enough that servos drop a partial packet.
    pub fn silence(&mut self) {
        self.parser.reset();
    }

    /// Sends `request` bytes (one or more packets, or noise) and collects the answers.
    pub fn transact(&mut self, request: &[u8]) -> Transaction {
        self.transact_sensing(request, &mut |_, _, _| {})
    }

    /// As [`Bus::transact`], and each servo about to build a status with data (Read,
    /// Sync/Bulk Read and their Fast forms) is first handed to `sense` with the time
    /// from the start of the transaction at which it builds it, s: the whole request,
    /// the statuses before it and the Return Delay Times so far, and its own. A
    /// simulator sets the servo's present values there, so that each status reports the
    /// joint as it was when that servo answered (the request is taken as one packet:
    /// several packets in one request all count as sent before the first status).
    pub fn transact_sensing(&mut self, request: &[u8], sense: &mut dyn FnMut(u8, f64, &mut Device)) -> Transaction {
        let mut response = Vec::with_capacity(4 * request.len().max(64));
        let mut delay = 0.0;
        let bt = byte_time(self.baud);
        for frame in self.parser.feed(request) {
            let start = (request.len() + response.len()) as f64 * bt + delay;
            for (id, reply) in self.dispatch(frame, start, sense) {
                if let Some(bytes) = reply {
                    let rdt = self.devices.get(&id).map_or(0, |d| d.table.get(RETURN_DELAY_TIME));
                    delay += rdt as f64 * 2e-6;
                    response.extend(bytes);
                }
            }
        }
        let duration = (request.len() + response.len()) as f64 * byte_time(self.baud) + delay;
        Transaction { response, duration }
    }

    /// Who answers a frame, and with what, in the order they speak.
    fn dispatch(&mut self, frame: Frame, start: f64, sense: &mut dyn FnMut(u8, f64, &mut Device)) -> Vec<(u8, Reply)> {
        let packet = match frame {
            Frame::BadCrc { id } => {
                let answer = self.settings.answer_errors && id != BROADCAST;
                return match self.devices.get(&id) {
                    Some(d) if answer => vec![(id, Some(crate::codec::status(id, d.error_byte(err::CRC), &[])))],
                    _ => vec![],
                };
            }
            Frame::Packet(p) => p,
        };
        let Packet { id, kind, payload } = packet;
        if kind == STATUS {
            return vec![]; // another servo's status
        }
        let p = &payload;
        let u16_at = |i: usize| u16::from_le_bytes([p[i], p[i + 1]]);
        match kind {
            inst::PING => {
                if id == BROADCAST {
                    self.devices.values().map(|d| (d.id(), Some(d.ping()))).collect()
                } else {
                    self.devices.get(&id).map(|d| vec![(id, Some(d.ping()))]).unwrap_or_default()
                }
            }
            inst::READ => self.unicast(id, |d| {
                sense(id, start + d.table.get(RETURN_DELAY_TIME) as f64 * 2e-6, d);
                if p.len() != 4 {
                    return d.status_if(AnswerKind::Read, err::DATA_LENGTH, &[]);
                }
                match d.read(u16_at(0), u16_at(2)) {
                    Ok(data) => d.status_if(AnswerKind::Read, 0, &data),
                    Err(code) => d.status_if(AnswerKind::Read, code, &[]),
                }
            }),
            inst::WRITE | inst::REG_WRITE => {
                let reg = kind == inst::REG_WRITE;
                let apply = |d: &mut Device| {
                    if p.len() < 3 {
                        return Err(err::DATA_LENGTH);
                    }
                    if reg { d.reg_write(u16_at(0), &p[2..]) } else { d.write(u16_at(0), &p[2..]) }
                };
                if id == BROADCAST {
                    for d in self.devices.values_mut() {
                        let _ = apply(d);
                    }
                    vec![]
                } else {
                    self.unicast(id, |d| {
                        let code = apply(d).err().unwrap_or(0);
                        d.status_if(AnswerKind::Other, code, &[])
                    })
                }
            }
            inst::ACTION => {
                if id == BROADCAST {
                    for d in self.devices.values_mut() {
                        let _ = d.action();
                    }
                    vec![]
                } else {
                    self.unicast(id, |d| {
                        let code = d.action().err().unwrap_or(0);
                        d.status_if(AnswerKind::Other, code, &[])
                    })
                }
            }
            inst::FACTORY_RESET => self.unicast(id, |d| {
                let code = match p.as_slice() {
                    [option] => d.factory_reset(*option).err().unwrap_or(0),
                    _ => err::DATA_LENGTH,
                };
                // The status goes out under the ID the servo had.
                if code == 0 { Some(crate::codec::status(id, d.error_byte(0), &[])) } else { d.status_if(AnswerKind::Other, code, &[]) }
            }),
            inst::REBOOT => self.unicast(id, |d| {
                let reply = d.status_if(AnswerKind::Other, 0, &[]);
                d.reboot();
                reply
            }),
            inst::CLEAR => self.unicast(id, |d| {
                let code = d.clear(p).err().unwrap_or(0);
                d.status_if(AnswerKind::Other, code, &[])
            }),
            inst::SYNC_READ | inst::FAST_SYNC_READ if id == BROADCAST && p.len() >= 4 => {
                let (addr, len) = (u16_at(0), u16_at(2));
                let reads: Vec<(u8, u16, u16)> = p[4..].iter().map(|&i| (i, addr, len)).collect();
                if kind == inst::FAST_SYNC_READ { self.fast_read(&reads, start, sense) } else { self.reads(&reads, start, sense) }
            }
            inst::BULK_READ | inst::FAST_BULK_READ if id == BROADCAST && p.len() % 5 == 0 => {
                let reads: Vec<(u8, u16, u16)> = p.chunks(5).map(|c| (c[0], u16::from_le_bytes([c[1], c[2]]), u16::from_le_bytes([c[3], c[4]]))).collect();
                if kind == inst::FAST_BULK_READ { self.fast_read(&reads, start, sense) } else { self.reads(&reads, start, sense) }
            }
            inst::SYNC_WRITE if id == BROADCAST && p.len() >= 4 => {
                let (addr, len) = (u16_at(0), u16_at(2) as usize);
                for chunk in p[4..].chunks(len + 1) {
                    if chunk.len() == len + 1 {
                        if let Some(d) = self.devices.get_mut(&chunk[0]) {
                            let _ = d.write(addr, &chunk[1..]);
                        }
                    }
                }
                vec![]
            }
            inst::BULK_WRITE if id == BROADCAST => {
                let mut i = 0;
                while i + 5 <= p.len() {
                    let (dev, addr, len) = (p[i], u16::from_le_bytes([p[i + 1], p[i + 2]]), u16::from_le_bytes([p[i + 3], p[i + 4]]) as usize);
                    let Some(data) = p.get(i + 5..i + 5 + len) else { break };
                    if let Some(d) = self.devices.get_mut(&dev) {
                        let _ = d.write(addr, data);
                    }
                    i += 5 + len;
                }
                vec![]
            }
            _ if id == BROADCAST => vec![],
            _ => {
                let answer = self.settings.answer_errors;
                self.unicast(id, |d| if answer { Some(crate::codec::status(id, d.error_byte(err::INSTRUCTION), &[])) } else { None })
            }
        }
    }

    fn unicast(&mut self, id: u8, f: impl FnOnce(&mut Device) -> Reply) -> Vec<(u8, Reply)> {
        match self.devices.get_mut(&id) {
            Some(d) => vec![(id, f(d))],
            None => vec![],
        }
    }

    /// Sync/bulk read: each listed servo answers in turn, from `start` (s into the
    /// transaction), each after its Return Delay Time.
    fn reads(&mut self, reads: &[(u8, u16, u16)], start: f64, sense: &mut dyn FnMut(u8, f64, &mut Device)) -> Vec<(u8, Reply)> {
        let bt = byte_time(self.baud);
        let mut at = start;
        reads
            .iter()
            .filter_map(|&(id, addr, len)| {
                let d = self.devices.get_mut(&id)?;
                at += d.table.get(RETURN_DELAY_TIME) as f64 * 2e-6;
                sense(id, at, d);
                let reply = match d.read(addr, len) {
                    Ok(data) => d.status_if(AnswerKind::Read, 0, &data),
                    Err(code) => d.status_if(AnswerKind::Read, code, &[]),
                };
                at += reply.as_ref().map_or(0, Vec::len) as f64 * bt;
                Some((id, reply))
            })
            .collect()
    }

    /// Fast sync/bulk read (X series): one packet from ID 0xFE holding, per servo,
    /// `error, id, data, CRC` where each CRC runs over the packet up to it. Not stuffed.
    fn fast_read(&mut self, reads: &[(u8, u16, u16)], start: f64, sense: &mut dyn FnMut(u8, f64, &mut Device)) -> Vec<(u8, Reply)> {
        let bt = byte_time(self.baud);
        // The packet's header (8 bytes) precedes the first servo's part.
        let mut at = start + 8.0 * bt;
        let mut parts = Vec::new();
        for &(id, addr, len) in reads {
            let Some(d) = self.devices.get_mut(&id) else { break };
            if !d.table.model.has_fast_read() {
                break;
            }
            sense(id, at, d);
            at += (4 + len as usize) as f64 * bt;
            let (code, data) = match d.read(addr, len) {
                Ok(data) => (0, data),
                Err(code) => (code, vec![0; len as usize]),
            };
            parts.push((d.error_byte(code), id, data));
        }
        if parts.is_empty() {
            return vec![];
        }
        let len: usize = 1 + parts.iter().map(|(_, _, data)| 2 + data.len() + 2).sum::<usize>();
        let mut out = HEADER.to_vec();
        out.push(BROADCAST);
        out.extend_from_slice(&(len as u16).to_le_bytes());
        out.push(STATUS);
        let mut crc = 0;
        let mut start = 0;
        for (error, id, data) in &parts {
            out.push(*error);
            out.push(*id);
            out.extend_from_slice(data);
            crc = crc16_update(crc, &out[start..]);
            out.extend_from_slice(&crc.to_le_bytes());
            crc = crc16_update(crc, &crc.to_le_bytes());
            start = out.len();
        }
        let last = parts.last().map(|p| p.1).unwrap_or(BROADCAST);
        vec![(last, Some(out))]
    }
}
