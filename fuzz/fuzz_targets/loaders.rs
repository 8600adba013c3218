#![no_main]
//! The loaders take any bytes without panicking: the first byte picks a scenario, a
//! world, a robot.toml (beside SiLVIA's URDF) or a URDF (beside SiLVIA's robot.toml);
//! the property is each crate's own (`worlds::fuzzing`, `robots::fuzzing`).

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("chimney-fuzz-loaders-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    // First byte 0-1 (mod 4): scenario, world; 2-3: robot.toml, URDF.
    if data.first().is_some_and(|b| b % 4 < 2) { worlds::fuzzing::load_any(&dir, data) } else { robots::fuzzing::load_any(&dir, data) }
});
