//! The fuzzers' property for the robot loader: any bytes, as a robot.toml beside SiLVIA's
//! URDF or as a URDF beside SiLVIA's robot.toml, give a robot or an error, never a panic.
//! Run by `fuzz/fuzz_targets/loaders.rs` and, over the kept corpus, by
//! tests/suite/fuzz_corpus.rs.

use std::path::Path;

const ROBOT_TOML: &str = include_str!("../silvia/robot.toml");
const URDF: &str = include_str!("../silvia/silvia.urdf");

/// Loads a robot from files in `dir`: `data` after its first byte as its robot.toml if
/// that byte is even, else as its URDF.
pub fn load_any(dir: &Path, data: &[u8]) {
    let Some((&which, text)) = data.split_first() else { return };
    let description = which % 2 == 0;
    let (toml, urdf): (&[u8], &[u8]) = if description { (text, URDF.as_bytes()) } else { (ROBOT_TOML.as_bytes(), text) };
    if std::fs::write(dir.join("robot.toml"), toml).is_err() || std::fs::write(dir.join("silvia.urdf"), urdf).is_err() {
        return;
    }
    let _ = crate::RobotModel::load(dir.join("robot.toml"));
}
