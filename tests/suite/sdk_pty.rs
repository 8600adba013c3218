//! The official ROBOTIS dynamixel-sdk (Python, PyPI) drives `chimney run --dxl-pty` over
//! pseudo-terminals: pings all 36 servos, sync-reads, sync-writes goals, bulk-reads; what
//! it reads back is the simulation's joint state. `.ci/run` installs the SDK in a venv
//! and points CHIMNEY_PYTHON at it.

use crate::common;

#[test]
fn the_official_sdk_drives_the_simulated_robot_over_ptys() {
    let dir = common::scratch("pty");
    let json = dir.join("run.json");
    let read = common::run_with_sdk_client("worlds/scenarios/brace.toml", 2, &["--duration", "4", "--trace-rate", "0", "--json", json.to_str().unwrap()], "sdk_client.py");
    let result: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();

    // Every servo answers its ping as an MX-106 (2.0 firmware, model 321).
    assert_eq!(read["ping"].as_object().unwrap().len(), 36);
    assert!(read["ping"].as_object().unwrap().values().all(|m| m == 321));

    let robot = robots::RobotModel::load(robots::find_robot("silvia", std::path::Path::new(".")).unwrap()).unwrap();
    let joints = result["joints"].as_array().unwrap();
    let tick = 2.0 * std::f64::consts::PI / 4096.0;
    for (j, joint) in robot.joints.iter().enumerate() {
        let q_sim = joints[j]["final_position"].as_f64().unwrap();
        let tau_sim = joints[j]["final_torque"].as_f64().unwrap();
        for &id in &joint.ids {
            let key = id.to_string();
            let ticks = read["positions"][&key].as_i64().unwrap();
            let q_read = (ticks - 2048) as f64 * tick;
            // Read ~2 s before the end of a held, static run: within a few ticks.
            assert!((q_read - q_sim).abs() < 4.0 * tick, "{} (ID {id}): SDK read {q_read:.4} rad, simulation {q_sim:.4} rad", joint.name);
            if let Some(b) = read["bulk_positions"][&key].as_i64() {
                assert_eq!(b, ticks, "bulk and sync reads of ID {id} agree");
            }
            if let Some(c) = read["bulk_currents"][&key].as_i64() {
                // Each servo of the pair carries half the joint torque: I = (τ/2)/τ_stall · I_stall.
                let expect = tau_sim / 2.0 / joint.stall_torque * joint.stall_current / 3.36e-3;
                assert!((c as f64 - expect).abs() <= 3.0 + 0.1 * expect.abs(), "{} (ID {id}): current {c} counts, simulation {expect:.1}", joint.name);
            }
        }
    }
    // The SDK's sync write folded the LM leg to its rest pose.
    let lm = robot.legs.iter().find(|l| l.name == "LM").unwrap();
    for (k, &j) in lm.joints.iter().enumerate() {
        let q = joints[j]["final_position"].as_f64().unwrap();
        assert!((q - lm.rest[k]).abs() < 0.03, "{}: {q} rad, goal {}", robot.joints[j].name, lm.rest[k]);
    }
    let bytes = result["bus"]["bytes"].as_u64().unwrap();
    assert!(bytes > 1000, "{bytes} bytes crossed the buses");
}
