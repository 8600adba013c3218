//! The IMU on the wire: the serial format of WitMotion's WT901 / JY901 attitude sensors
//! (their "standard protocol"), so that a controller written for one reads the simulated
//! IMU unchanged. Frames are 11 bytes: `0x55`, a type, four little-endian `i16`, and a
//! checksum (the low byte of the sum of the first ten). chimney sends two types:
//! `0x59` quaternion (q0 = w, q1, q2, q3, each /32768) and `0x52` angular velocity
//! (x, y, z, each ·2000/32768 °/s, and a fourth word WitMotion leaves for the voltage,
//! sent as 0).

pub const QUATERNION: u8 = 0x59;
pub const ANGULAR_VELOCITY: u8 = 0x52;
const HEAD: u8 = 0x55;
/// Full scale of the angular velocity, °/s.
const GYRO_RANGE_DEG: f64 = 2000.0;

/// One reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// Orientation of the sensor in the world, `[w, x, y, z]`.
    Quaternion([f64; 4]),
    /// Angular velocity in the sensor frame, rad/s.
    AngularVelocity([f64; 3]),
}

fn frame(kind: u8, words: [i16; 4]) -> [u8; 11] {
    let mut f = [0u8; 11];
    f[0] = HEAD;
    f[1] = kind;
    for (k, w) in words.iter().enumerate() {
        f[2 + 2 * k..4 + 2 * k].copy_from_slice(&w.to_le_bytes());
    }
    f[10] = f[..10].iter().fold(0u8, |s, b| s.wrapping_add(*b));
    f
}

fn quantise(x: f64, full_scale: f64) -> i16 {
    (x / full_scale * 32768.0).round().clamp(-32768.0, 32767.0) as i16
}

/// The frame of a reading.
pub fn encode(r: &Reading) -> [u8; 11] {
    match r {
        Reading::Quaternion(q) => frame(QUATERNION, q.map(|c| quantise(c, 1.0))),
        Reading::AngularVelocity(w) => {
            let [x, y, z] = w.map(|c| quantise(c.to_degrees(), GYRO_RANGE_DEG));
            frame(ANGULAR_VELOCITY, [x, y, z, 0])
        }
    }
}

/// A streaming decoder: feed bytes as they come, take the readings they complete;
/// resynchronises on the next `0x55` after noise, counts frames with a bad checksum.
#[derive(Debug, Default, Clone)]
pub struct Decoder {
    buf: Vec<u8>,
    pub bad_checksums: u64,
}

impl Decoder {
    pub fn feed(&mut self, bytes: &[u8]) -> Vec<Reading> {
        self.buf.extend_from_slice(bytes);
        let mut out = Vec::new();
        loop {
            match self.buf.iter().position(|&b| b == HEAD) {
                Some(i) => {
                    self.buf.drain(..i);
                }
                None => {
                    self.buf.clear();
                    return out;
                }
            }
            if self.buf.len() < 11 {
                return out;
            }
            let f: [u8; 11] = self.buf[..11].try_into().expect("11 bytes");
            if f[..10].iter().fold(0u8, |s, b| s.wrapping_add(*b)) != f[10] {
                self.bad_checksums += 1;
                self.buf.drain(..1);
                continue;
            }
            self.buf.drain(..11);
            let w = |k: usize| i16::from_le_bytes([f[2 + 2 * k], f[3 + 2 * k]]) as f64 / 32768.0;
            match f[1] {
                QUATERNION => out.push(Reading::Quaternion([w(0), w(1), w(2), w(3)])),
                ANGULAR_VELOCITY => out.push(Reading::AngularVelocity([0, 1, 2].map(|k| (w(k) * GYRO_RANGE_DEG).to_radians()))),
                _ => {} // acceleration, angle, magnetic field...: not used
            }
        }
    }
}

/// An IMU on a serial port: reads what has arrived and keeps the latest readings.
pub struct ImuPort {
    port: crate::Serial,
    decoder: Decoder,
    /// The latest orientation `[w, x, y, z]` and angular velocity (rad/s) received.
    pub quaternion: Option<[f64; 4]>,
    pub angular_velocity: Option<[f64; 3]>,
}

impl ImuPort {
    /// Opens the sensor's port (the WT901 talks at 115200 baud by default).
    pub fn open(path: &str) -> Result<Self, crate::DynamixelError> {
        let mut port = crate::Serial::open(path, 115_200)?;
        port.clear_input()?;
        Ok(ImuPort { port, decoder: Decoder::default(), quaternion: None, angular_velocity: None })
    }

    /// Takes in every byte that has arrived; the latest readings win.
    pub fn poll(&mut self) -> Result<(), crate::DynamixelError> {
        let bytes = self.port.read_available()?;
        for r in self.decoder.feed(&bytes) {
            match r {
                Reading::Quaternion(q) => self.quaternion = Some(q),
                Reading::AngularVelocity(w) => self.angular_velocity = Some(w),
            }
        }
        Ok(())
    }

    /// Frames dropped for a bad checksum.
    pub fn bad_checksums(&self) -> u64 {
        self.decoder.bad_checksums
    }

    pub fn path(&self) -> &str {
        crate::Transport::name(&self.port)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readings_round_trip_to_the_protocol_resolution() {
        let q = [0.9238795, 0.0, 0.3826834, 0.0];
        let w = [0.5, -1.25, 3.0];
        let mut bytes = vec![0x12, 0x55, 0x00]; // noise, including a false head
        bytes.extend(encode(&Reading::Quaternion(q)));
        let mut bad = encode(&Reading::AngularVelocity(w));
        bad[4] ^= 1;
        bytes.extend(bad);
        bytes.extend(encode(&Reading::AngularVelocity(w)));
        let mut d = Decoder::default();
        let (a, b) = bytes.split_at(7); // arrives in two pieces
        let mut got = d.feed(a);
        got.extend(d.feed(b));
        assert_eq!(got.len(), 2, "{got:?}");
        let Reading::Quaternion(g) = got[0] else { panic!() };
        for k in 0..4 {
            assert!((g[k] - q[k]).abs() <= 0.5 / 32768.0 + 1e-12);
        }
        let Reading::AngularVelocity(g) = got[1] else { panic!() };
        for k in 0..3 {
            assert!((g[k] - w[k]).abs() <= (0.5 * GYRO_RANGE_DEG / 32768.0).to_radians() + 1e-12);
        }
        assert!(d.bad_checksums >= 1);
        // The checksum of a known frame: 55 59 + words of q = (1, 0, 0, 0).
        assert_eq!(encode(&Reading::Quaternion([1.0, 0.0, 0.0, 0.0])), [0x55, 0x59, 0xFF, 0x7F, 0, 0, 0, 0, 0, 0, 0x2C]);
    }
}
