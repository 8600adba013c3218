//! Faults on a bus, injected on the emulated wire, seeded: an instruction or a servo's
//! status packet with one bit flipped (it fails its CRC: the servos ignore a corrupted
//! instruction, the controller a corrupted status), and status packets that never
//! arrive. What was injected is counted for the result.

use super::InjectedFaults;
use worlds::{Faults, SplitMix64};

/// One bus's faults.
#[derive(Debug, Clone)]
pub struct BusFaults {
    rng: SplitMix64,
    corruption: f64,
    lost: f64,
    start: f64,
    pub injected: InjectedFaults,
}

impl BusFaults {
    /// The faults of bus `bus` of a scenario seeded `seed`; `None` when there are none.
    pub fn new(faults: &Faults, seed: u64, bus: usize) -> Option<Self> {
        faults.on_the_bus().then(|| BusFaults {
            rng: SplitMix64(seed ^ 0xB05_FA17 ^ ((bus as u64) << 32)),
            corruption: faults.packet_corruption,
            lost: faults.lost_status,
            start: faults.start,
            injected: InjectedFaults::default(),
        })
    }

    fn flip_a_bit(&mut self, packet: &mut [u8]) {
        let bit = ((self.rng.unit() * (8 * packet.len()) as f64) as usize).min(8 * packet.len() - 1);
        packet[bit / 8] ^= 1 << (bit % 8);
    }

    /// The instruction bytes as they reach the servos at run time `t`: each packet that
    /// starts in them (a header) is corrupted with the rate, one bit flipped among its
    /// bytes here. An emulated port carries one whole packet a call; a pty's read may
    /// hold several, or end inside one (its rest, in the next read, is not drawn again;
    /// a header itself split over two reads is not drawn).
    pub fn instruction(&mut self, t: f64, bytes: &[u8]) -> Vec<u8> {
        let mut p = bytes.to_vec();
        if t < self.start {
            return p;
        }
        let h = dynamixel::codec::HEADER;
        let mut i = 0;
        while let Some(k) = p[i..].windows(h.len()).position(|w| w == h) {
            let start = i + k;
            let end = match p.get(start + 5..start + 7) {
                Some(l) => (start + 7 + u16::from_le_bytes([l[0], l[1]]) as usize).min(p.len()),
                None => p.len(),
            };
            if self.rng.unit() < self.corruption {
                self.flip_a_bit(&mut p[start..end]);
                self.injected.corrupted_instructions += 1;
            }
            i = end;
        }
        p
    }

    /// The status packets in `response` as they reach the controller at run time `t`.
    pub fn statuses(&mut self, t: f64, response: Vec<u8>) -> Vec<u8> {
        if t < self.start {
            return response;
        }
        let mut out = Vec::with_capacity(response.len());
        let mut rest = &response[..];
        while rest.len() >= 7 {
            let total = (7 + u16::from_le_bytes([rest[5], rest[6]]) as usize).min(rest.len());
            let (packet, tail) = rest.split_at(total);
            rest = tail;
            if self.rng.unit() < self.lost {
                self.injected.lost_statuses += 1;
                continue;
            }
            let mut p = packet.to_vec();
            if self.rng.unit() < self.corruption {
                self.flip_a_bit(&mut p);
                self.injected.corrupted_statuses += 1;
            }
            out.extend(p);
        }
        out.extend_from_slice(rest);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn certain() -> BusFaults {
        BusFaults { rng: SplitMix64(7), corruption: 1.0, lost: 0.0, start: 0.0, injected: InjectedFaults::default() }
    }

    /// Corruption is drawn per instruction packet, however the bytes arrive: two packets
    /// in one read are two draws; a packet split over two reads is one.
    #[test]
    fn corruption_is_drawn_per_packet_not_per_read() {
        let a = dynamixel::instructions::sync_read(132, 4, &[1, 2, 3]);
        let b = dynamixel::instructions::sync_read(132, 4, &[4, 5]);
        let mut f = certain();
        let both: Vec<u8> = a.iter().chain(&b).copied().collect();
        let out = f.instruction(1.0, &both);
        assert_eq!(f.injected.corrupted_instructions, 2);
        // One bit flipped in each packet's own bytes.
        let flipped = |x: &[u8], y: &[u8]| x.iter().zip(y).map(|(p, q)| (p ^ q).count_ones()).sum::<u32>();
        assert_eq!((flipped(&out[..a.len()], &a), flipped(&out[a.len()..], &b)), (1, 1));
        let mut f = certain();
        let (head, tail) = a.split_at(5);
        let _ = f.instruction(1.0, head);
        let rest = f.instruction(1.0, tail);
        assert_eq!(f.injected.corrupted_instructions, 1);
        assert_eq!(rest, tail, "the rest of a packet already drawn is not drawn again");
        // Before `start`, nothing.
        let mut f = certain();
        f.start = 2.0;
        assert_eq!(f.instruction(1.0, &a), a);
    }
}
