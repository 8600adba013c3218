#![no_main]
//! The loaders take any bytes without panicking: the first byte picks a scenario, a
//! world, a robot.toml (beside SiLVIA's URDF) or a URDF (beside SiLVIA's robot.toml);
//! the rest is written to a scratch file and loaded. Errors are fine; panics are not.

use libfuzzer_sys::fuzz_target;

const ROBOT_TOML: &str = include_str!("../../robots/silvia/robot.toml");
const URDF: &str = include_str!("../../robots/silvia/silvia.urdf");

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else { return };
    let dir = std::env::temp_dir().join(format!("chimney-fuzz-loaders-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    match which % 4 {
        0 => {
            let p = dir.join("scenario.toml");
            std::fs::write(&p, rest).unwrap();
            let _ = worlds::Scenario::load(&p).map(|s| s.load_world());
        }
        1 => {
            let p = dir.join("world.toml");
            std::fs::write(&p, rest).unwrap();
            let _ = worlds::World::load(&p);
        }
        2 => {
            std::fs::write(dir.join("silvia.urdf"), URDF).unwrap();
            std::fs::write(dir.join("robot.toml"), rest).unwrap();
            let _ = robots::RobotModel::load(dir.join("robot.toml"));
        }
        _ => {
            std::fs::write(dir.join("silvia.urdf"), rest).unwrap();
            std::fs::write(dir.join("robot.toml"), ROBOT_TOML).unwrap();
            let _ = robots::RobotModel::load(dir.join("robot.toml"));
        }
    }
});
