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

    /// The instruction as it reaches the servos at run time `t`.
    pub fn instruction(&mut self, t: f64, packet: &[u8]) -> Vec<u8> {
        let mut p = packet.to_vec();
        if t >= self.start && !p.is_empty() && self.rng.unit() < self.corruption {
            self.flip_a_bit(&mut p);
            self.injected.corrupted_instructions += 1;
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
