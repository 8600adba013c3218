//! Dynamixel Protocol 2.0 packets: CRC-16 (polynomial 0x8005), byte stuffing, encoding,
//! and a streaming parser that resynchronises after noise and partial packets.
//!
//! Instruction: `FF FF FD 00 | ID | LEN_L LEN_H | INST | params | CRC_L CRC_H`, with
//! `LEN` = stuffed params + 3. Status: the same with `INST = 0x55` and an error byte
//! before the params.

/// Packet header.
pub const HEADER: [u8; 4] = [0xFF, 0xFF, 0xFD, 0x00];
/// Broadcast ID.
pub const BROADCAST: u8 = 0xFE;
/// Instruction byte of a status packet.
pub const STATUS: u8 = 0x55;

/// Instruction codes.
pub mod inst {
    pub const PING: u8 = 0x01;
    pub const READ: u8 = 0x02;
    pub const WRITE: u8 = 0x03;
    pub const REG_WRITE: u8 = 0x04;
    pub const ACTION: u8 = 0x05;
    pub const FACTORY_RESET: u8 = 0x06;
    pub const REBOOT: u8 = 0x08;
    pub const CLEAR: u8 = 0x10;
    pub const SYNC_READ: u8 = 0x82;
    pub const SYNC_WRITE: u8 = 0x83;
    pub const FAST_SYNC_READ: u8 = 0x8A;
    pub const BULK_READ: u8 = 0x92;
    pub const BULK_WRITE: u8 = 0x93;
    pub const FAST_BULK_READ: u8 = 0x9A;
}

/// Status error codes (low 7 bits) and the alert bit.
pub mod err {
    pub const RESULT_FAIL: u8 = 0x01;
    pub const INSTRUCTION: u8 = 0x02;
    pub const CRC: u8 = 0x03;
    pub const DATA_RANGE: u8 = 0x04;
    pub const DATA_LENGTH: u8 = 0x05;
    pub const DATA_LIMIT: u8 = 0x06;
    pub const ACCESS: u8 = 0x07;
    pub const ALERT: u8 = 0x80;
}

/// CRC-16/BUYPASS: polynomial 0x8005, initial value 0, not reflected.
pub fn crc16(data: &[u8]) -> u16 {
    crc16_update(0, data)
}

/// Continues a CRC over more bytes (fast sync read replies carry running CRCs): a byte
/// a table lookup (every status of every bus cycle is encoded and parsed through it).
pub fn crc16_update(mut crc: u16, data: &[u8]) -> u16 {
    for &b in data {
        crc = (crc << 8) ^ CRC_TABLE[((crc >> 8) as u8 ^ b) as usize];
    }
    crc
}

/// The CRC of each byte value `v` shifted into the top of a zero register: the
/// polynomial's eight steps on `v << 8`.
const CRC_TABLE: [u16; 256] = {
    let mut table = [0u16; 256];
    let mut v = 0;
    while v < 256 {
        let mut crc = (v as u16) << 8;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 0x8000 != 0 { (crc << 1) ^ 0x8005 } else { crc << 1 };
            bit += 1;
        }
        table[v] = crc;
        v += 1;
    }
    table
};

/// Inserts `FD` after every `FF FF FD` (the body after the header).
pub fn stuff(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(body.len() + 4);
    for &b in body {
        out.push(b);
        let n = out.len();
        if n >= 3 && out[n - 3..] == [0xFF, 0xFF, 0xFD] {
            out.push(0xFD);
        }
    }
    out
}

/// Removes the `FD` that follows every `FF FF FD`.
pub fn unstuff(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(body.len());
    let mut i = 0;
    while i < body.len() {
        out.push(body[i]);
        let n = out.len();
        if n >= 3 && out[n - 3..] == [0xFF, 0xFF, 0xFD] && body.get(i + 1) == Some(&0xFD) {
            i += 1; // skip the stuffing byte
        }
        i += 1;
    }
    out
}

/// Encodes a packet: `kind` is the instruction (or [`STATUS`]), `payload` the bytes after
/// it (for a status: the error byte, then the params).
pub fn encode(id: u8, kind: u8, payload: &[u8]) -> Vec<u8> {
    let mut body = Vec::with_capacity(payload.len() + 1);
    body.push(kind);
    body.extend_from_slice(payload);
    let body = stuff(&body);
    let len = (body.len() + 2) as u16;
    let mut out = Vec::with_capacity(body.len() + 9);
    out.extend_from_slice(&HEADER);
    out.push(id);
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&body);
    let crc = crc16(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// A status packet.
pub fn status(id: u8, error: u8, params: &[u8]) -> Vec<u8> {
    let mut payload = Vec::with_capacity(params.len() + 1);
    payload.push(error);
    payload.extend_from_slice(params);
    encode(id, STATUS, &payload)
}

/// A decoded packet (instruction or status).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Packet {
    pub id: u8,
    /// Instruction code, or [`STATUS`].
    pub kind: u8,
    /// Bytes after `kind`, unstuffed (a status: error byte then params).
    pub payload: Vec<u8>,
}

/// What the parser found in the byte stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Frame {
    Packet(Packet),
    /// A whole frame whose CRC did not match; the ID it was addressed to.
    BadCrc { id: u8 },
}

/// Longest LEN accepted; anything longer is taken for noise.
const MAX_LEN: usize = 1024;

/// A streaming parser: feed bytes as they arrive, take frames as they complete.
#[derive(Debug, Default, Clone)]
pub struct Parser {
    buf: Vec<u8>,
}

impl Parser {
    pub fn new() -> Self {
        Self::default()
    }

    /// Bytes held of a frame not yet complete.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// Drops a partial frame (after a silence on the bus).
    pub fn reset(&mut self) {
        self.buf.clear();
    }

    /// Appends bytes and returns every frame they complete, in order.
    pub fn feed(&mut self, bytes: &[u8]) -> Vec<Frame> {
        self.buf.extend_from_slice(bytes);
        let mut out = Vec::new();
        loop {
            // Resynchronise: drop bytes up to the next header.
            match find_header(&self.buf) {
                Some(0) => {}
                Some(i) => {
                    self.buf.drain(..i);
                }
                None => {
                    // Keep a tail that may be the start of a header.
                    let keep = header_prefix_len(&self.buf);
                    let cut = self.buf.len() - keep;
                    self.buf.drain(..cut);
                    return out;
                }
            }
            if self.buf.len() < 7 {
                return out;
            }
            let len = u16::from_le_bytes([self.buf[5], self.buf[6]]) as usize;
            if !(3..=MAX_LEN).contains(&len) {
                self.buf.drain(..1); // not a real header
                continue;
            }
            let total = 7 + len;
            if self.buf.len() < total {
                return out;
            }
            let id = self.buf[4];
            let crc = u16::from_le_bytes([self.buf[total - 2], self.buf[total - 1]]);
            if crc16(&self.buf[..total - 2]) != crc {
                out.push(Frame::BadCrc { id });
                self.buf.drain(..total);
                continue;
            }
            let body = unstuff(&self.buf[7..total - 2]);
            self.buf.drain(..total);
            let (kind, payload) = body.split_first().map(|(k, p)| (*k, p.to_vec())).unwrap_or((0, Vec::new()));
            out.push(Frame::Packet(Packet { id, kind, payload }));
        }
    }
}

fn find_header(buf: &[u8]) -> Option<usize> {
    buf.windows(4).position(|w| w == HEADER)
}

/// Length of the longest suffix of `buf` that is a proper prefix of the header.
fn header_prefix_len(buf: &[u8]) -> usize {
    (1..HEADER.len()).rev().find(|&k| buf.len() >= k && buf[buf.len() - k..] == HEADER[..k]).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hex;

    #[test]
    fn crc_matches_the_emanual_example() {
        // e-Manual: READ Present Position ID1 ends in CRC 1D 15.
        let p = hex::decode("fffffd0001070002840004001d15").unwrap();
        assert_eq!(crc16(&p[..p.len() - 2]), 0x151D);
        // The catalogue's check value of CRC-16/BUYPASS.
        assert_eq!(crc16(b"123456789"), 0xFEE8);
        // A running CRC over two pieces is the CRC of the whole.
        assert_eq!(crc16_update(crc16(&p[..5]), &p[5..p.len() - 2]), 0x151D);
    }

    #[test]
    fn encode_matches_the_sdk() {
        assert_eq!(encode(1, inst::PING, &[]), hex::decode("fffffd0001030001194e").unwrap());
        assert_eq!(encode(1, inst::READ, &[0x84, 0, 4, 0]), hex::decode("fffffd0001070002840004001d15").unwrap());
        assert_eq!(status(1, 0, &[0x00, 0x08, 0, 0]), hex::decode("fffffd000108005500000800001c38").unwrap());
    }

    #[test]
    fn stuffing_round_trips() {
        let body = [0x03, 0x74, 0x00, 0xFF, 0xFF, 0xFD, 0xFF];
        let s = stuff(&body);
        assert_eq!(s, [0x03, 0x74, 0x00, 0xFF, 0xFF, 0xFD, 0xFD, 0xFF]);
        assert_eq!(unstuff(&s), body);
        // sdk-vectors.json `stuffed_read`: the status carries FF FF FD FD FF.
        assert_eq!(status(3, 0, &(-131073i32).to_le_bytes()), hex::decode("fffffd000309005500fffffdfdfff1de").unwrap());
        // A sender that does not stuff is still understood: FD after FF FF FD only is removed.
        assert_eq!(unstuff(&[0xFF, 0xFF, 0xFD, 0xFF]), [0xFF, 0xFF, 0xFD, 0xFF]);
    }

    #[test]
    fn parser_resyncs_after_noise_and_split_packets() {
        let mut p = Parser::new();
        let ping = hex::decode("fffffd00020300011972").unwrap();
        let mut stream = hex::decode("00ff13ffffff").unwrap();
        stream.extend(&ping);
        let (a, b) = stream.split_at(9);
        assert!(p.feed(a).is_empty());
        let frames = p.feed(b);
        assert_eq!(frames, vec![Frame::Packet(Packet { id: 2, kind: inst::PING, payload: vec![] })]);
        assert_eq!(p.pending(), 0);
        // A corrupted CRC is reported with its ID; the parser carries on.
        let mut bad = ping.clone();
        *bad.last_mut().unwrap() ^= 0xFF;
        bad.extend(&ping);
        let frames = p.feed(&bad);
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[0], Frame::BadCrc { id: 2 });
    }
}
