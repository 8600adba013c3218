#![no_main]
//! Arbitrary bytes into the packet parser and the emulated bus: never a panic, and the
//! invariants of `sim::dynamixel::fuzzing::check` hold.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    sim::dynamixel::fuzzing::check(data);
});
