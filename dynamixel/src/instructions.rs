//! The instruction packets a controller sends, and the status packets it reads back.
//! The emulated ports of the simulator and the [`crate::Client`] build them here, so the
//! two are the same bytes.

use crate::codec::{encode, inst, Frame, Parser, BROADCAST, STATUS};

pub fn ping(id: u8) -> Vec<u8> {
    encode(id, inst::PING, &[])
}

pub fn read(id: u8, addr: u16, len: u16) -> Vec<u8> {
    let [a0, a1] = addr.to_le_bytes();
    let [l0, l1] = len.to_le_bytes();
    encode(id, inst::READ, &[a0, a1, l0, l1])
}

pub fn write(id: u8, addr: u16, data: &[u8]) -> Vec<u8> {
    let mut params = addr.to_le_bytes().to_vec();
    params.extend_from_slice(data);
    encode(id, inst::WRITE, &params)
}

/// Sync write of one `len`-byte item per servo; `Err` names the ID whose data is not
/// `len` bytes.
pub fn sync_write(addr: u16, len: u16, data: &[(u8, Vec<u8>)]) -> Result<Vec<u8>, (u8, usize)> {
    let mut params = Vec::with_capacity(4 + data.len() * (1 + len as usize));
    params.extend_from_slice(&addr.to_le_bytes());
    params.extend_from_slice(&len.to_le_bytes());
    for (id, d) in data {
        if d.len() != len as usize {
            return Err((*id, d.len()));
        }
        params.push(*id);
        params.extend_from_slice(d);
    }
    Ok(encode(BROADCAST, inst::SYNC_WRITE, &params))
}

pub fn sync_read(addr: u16, len: u16, ids: &[u8]) -> Vec<u8> {
    let mut params = Vec::with_capacity(4 + ids.len());
    params.extend_from_slice(&addr.to_le_bytes());
    params.extend_from_slice(&len.to_le_bytes());
    params.extend_from_slice(ids);
    encode(BROADCAST, inst::SYNC_READ, &params)
}

/// Bulk read: `(id, addr, len)` per servo.
pub fn bulk_read(items: &[(u8, u16, u16)]) -> Vec<u8> {
    let mut params = Vec::with_capacity(5 * items.len());
    for (id, addr, len) in items {
        params.push(*id);
        params.extend_from_slice(&addr.to_le_bytes());
        params.extend_from_slice(&len.to_le_bytes());
    }
    encode(BROADCAST, inst::BULK_READ, &params)
}

/// Bulk write: `(id, addr, data)` per servo.
pub fn bulk_write(items: &[(u8, u16, Vec<u8>)]) -> Vec<u8> {
    let mut params = Vec::new();
    for (id, addr, data) in items {
        params.push(*id);
        params.extend_from_slice(&addr.to_le_bytes());
        params.extend_from_slice(&(data.len() as u16).to_le_bytes());
        params.extend_from_slice(data);
    }
    encode(BROADCAST, inst::BULK_WRITE, &params)
}

/// What came back for each of `ids`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Answer {
    /// A status without error (the alert bit is not one): its params, and whether the
    /// alert bit was set (a hardware error is latched: read Hardware Error Status).
    Data(Vec<u8>, bool),
    /// A status whose error byte reports an error.
    Error(u8),
    /// A frame addressed from this ID that failed its CRC.
    Corrupt,
    Missing,
}

/// The status packets in `bytes`, one [`Answer`] per ID of `ids`.
pub fn answers(bytes: &[u8], ids: &[u8]) -> Vec<Answer> {
    let mut out = vec![Answer::Missing; ids.len()];
    for frame in Parser::new().feed(bytes) {
        let (id, answer) = match frame {
            Frame::Packet(p) if p.kind == STATUS => match p.payload.first() {
                Some(e) if e & 0x7F == 0 => (p.id, Answer::Data(p.payload[1..].to_vec(), e & crate::codec::err::ALERT != 0)),
                Some(e) => (p.id, Answer::Error(*e)),
                None => (p.id, Answer::Corrupt),
            },
            Frame::Packet(_) => continue,
            Frame::BadCrc { id } => (id, Answer::Corrupt),
        };
        if let Some(k) = ids.iter().position(|&i| i == id) {
            out[k] = answer;
        }
    }
    out
}

/// The params of every error-free status for `ids` (`None` where none came back): what
/// a sync read gives a controller.
pub fn data(bytes: &[u8], ids: &[u8]) -> Vec<Option<Vec<u8>>> {
    readings(bytes, ids).into_iter().map(|r| r.map(|r| r.data)).collect()
}

/// One servo's error-free status: its data, and the alert bit of its error byte.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Reading {
    pub data: Vec<u8>,
    /// A hardware error is latched (Hardware Error Status, address 70, says which).
    pub alert: bool,
}

/// Every error-free status for `ids` with its alert bit (`None` where none came back).
pub fn readings(bytes: &[u8], ids: &[u8]) -> Vec<Option<Reading>> {
    answers(bytes, ids).into_iter().map(Answer::reading).collect()
}

impl Answer {
    /// The reading, if this is an error-free status.
    pub fn reading(self) -> Option<Reading> {
        match self {
            Answer::Data(data, alert) => Some(Reading { data, alert }),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hex;

    #[test]
    fn packets_match_the_emanual_examples() {
        // e-Manual Protocol 2.0: Ping ID 1, Read Present Position ID 1.
        assert_eq!(hex::encode(&ping(1)), "fffffd0001030001194e");
        assert_eq!(hex::encode(&read(1, 132, 4)), "fffffd0001070002840004001d15");
        assert_eq!(sync_write(116, 4, &[(1, vec![0; 3])]), Err((1, 3)));
    }

    #[test]
    fn answers_tell_data_errors_corruption_and_silence_apart() {
        let mut bytes = crate::codec::status(1, 0, &[7, 0]);
        bytes.extend(crate::codec::status(2, 0x04, &[]));
        let mut bad = crate::codec::status(3, 0, &[9]);
        let n = bad.len();
        bad[n - 1] ^= 0xFF;
        bytes.extend(bad);
        bytes.extend(crate::codec::status(5, 0x80, &[1]));
        let a = answers(&bytes, &[1, 2, 3, 4, 5]);
        assert_eq!(a, vec![Answer::Data(vec![7, 0], false), Answer::Error(4), Answer::Corrupt, Answer::Missing, Answer::Data(vec![1], true)]);
    }
}
