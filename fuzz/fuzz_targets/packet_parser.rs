#![no_main]
//! Arbitrary bytes into the packet parser and the emulated bus: never a panic, and the
//! invariants of `dynamixel::fuzzing::check` hold.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    dynamixel::fuzzing::check(data);
});
