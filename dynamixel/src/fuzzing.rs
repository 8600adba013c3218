//! The property the packet fuzzer checks (fuzz/fuzz_targets/packet_parser.rs), also run
//! over a fixed pseudo-random corpus in the tests so that a regression shows without
//! cargo-fuzz.

use crate::bus::{Bus, BusSettings};
use crate::codec::{encode, Frame, Parser};
use crate::device::Device;
use crate::table::Model;

/// Feeds `data` to a parser (in two pieces) and to a bus of three servos, and checks:
/// every decoded packet re-encodes into bytes that decode to the same packet; the
/// parser never holds more than one maximal frame; the bus answers only with
/// well-formed status packets.
pub fn check(data: &[u8]) {
    let split = data.first().map_or(0, |b| *b as usize % (data.len() + 1));
    let mut p = Parser::new();
    let mut frames = p.feed(&data[..split]);
    frames.extend(p.feed(&data[split..]));
    assert!(p.pending() <= 7 + 1024, "parser holds {} bytes", p.pending());
    for f in frames {
        if let Frame::Packet(pkt) = f {
            let again = Parser::new().feed(&encode(pkt.id, pkt.kind, &pkt.payload));
            assert_eq!(again, vec![Frame::Packet(pkt)]);
        }
    }
    for answer_errors in [false, true] {
        let mut bus = Bus::new(1_000_000, BusSettings { answer_errors });
        bus.add(Device::new(Model::Xm430W350, 1));
        bus.add(Device::new(Model::Mx106, 2));
        bus.add(Device::new(Model::Xm430W350, 3));
        let t = bus.transact(data);
        assert!(t.duration >= 0.0 && t.duration.is_finite());
        let mut rp = Parser::new();
        for f in rp.feed(&t.response) {
            match f {
                Frame::Packet(s) => assert_eq!(s.kind, crate::codec::STATUS, "the bus only sends status packets"),
                Frame::BadCrc { .. } => panic!("the bus sent a bad CRC"),
            }
        }
        assert_eq!(rp.pending(), 0, "a partial status packet");
    }
}
