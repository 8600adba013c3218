//! SCALER (robots/scaler, issue #12): the walking configuration, its legs 5-bar linkages
//! closed in the simulator, its paired XM430-W350s on two buses, stands on the ground
//! with a 3 kg payload and braces between two walls, the compliance model (through the
//! linkages) predicting each foot's force.

use crate::common;
use crate::stands;

use sim::Setup;
use std::path::{Path, PathBuf};
use stands::{agrees_with_the_model, stand_scenario};

/// The physics settings for SCALER's loop closures: rapier solves each closure joint
/// iteratively with the contacts, and at one substep a braced SCALER's push came out 1.3 %
/// short of the model (the closures stretching 25 µm under load), at two 0.4 %
/// (`substeps = 2`; four PGS iterations at one substep: 0.3 %).
const LOOPS: &str = "substeps = 2\n";

/// SCALER (walking) with `payload` kg fixed on its body's top (a 20 × 20 × 10 cm box),
/// written into `dir`: its robot.toml and a URDF with the payload. Returns the robot.toml.
fn scaler_with_payload(dir: &Path, payload: f64) -> PathBuf {
    let src = Path::new(robots::ROBOTS_DIR).join("scaler");
    let urdf = std::fs::read_to_string(src.join("scaler.urdf")).unwrap();
    let (a, c) = (payload * (0.04 + 0.01) / 12.0, payload * 0.08 / 12.0);
    let box_xml = format!(r#"  <link name="payload"><inertial><origin xyz="0 0 0"/><mass value="{payload}"/><inertia ixx="{a:.6e}" ixy="0" ixz="0" iyy="{a:.6e}" iyz="0" izz="{c:.6e}"/></inertial></link>
  <joint name="payload" type="fixed"><parent link="body"/><child link="payload"/><origin xyz="0 0 0.09"/></joint>
</robot>"#);
    std::fs::write(dir.join("scaler.urdf"), urdf.replace("</robot>", &box_xml)).unwrap();
    std::fs::copy(src.join("robot.toml"), dir.join("robot.toml")).unwrap();
    dir.join("robot.toml")
}

#[test]
fn scaler_walking_stands_with_a_3_kg_payload_through_the_buses() {
    let dir = common::scratch("scaler-stand");
    let robot = scaler_with_payload(&dir, 3.0);
    let r = robots::RobotModel::load(&robot).unwrap();
    assert!((r.total_mass - 9.3).abs() < 1e-9, "{}", r.total_mass);
    let feet = [("LF", 0.1355, 0.31), ("RF", 0.1355, -0.31), ("LR", -0.1355, 0.31), ("RR", -0.1355, -0.31)];
    let path = stand_scenario(&dir, &robot, 0.29, &feet, 0.005, true, 10.0);
    // Light legs on the ground chatter with friction solved outside the bias pass
    // (tests/suite/any_robot.rs measures it on a quadruped of SCALER's masses); the loop
    // closures want two substeps (see `LOOPS`).
    let text = std::fs::read_to_string(&path).unwrap().replace("[physics]\nbacklash = false\n", &format!("[physics]\nbacklash = false\nfriction_in_bias_pass = true\n{LOOPS}"));
    std::fs::write(&path, text).unwrap();
    let setup = Setup::load(&path).unwrap();
    assert!(setup.scenario.bus.in_loop && setup.robot.buses.len() == 2);
    for (leg, hold) in setup.robot.legs.iter().zip(&setup.stance.footholds) {
        println!("{}: standing at {:.3?} rad", leg.name, hold.as_ref().unwrap().q_touch);
    }
    // Held for the scenario's 10 s (no creep, the weight carried: asserted there), judged
    // over the last second: each foot's force within 5 % of the compliance model through
    // the 5-bars (measured 1.3 %), their sum within 1 % (0.00 %).
    agrees_with_the_model(&setup, 9.0, 0.05, 0.01);
}


#[test]
fn scaler_walking_braces_between_two_walls() {
    // worlds/scenarios/scaler_brace.toml: walls 0.72 m apart, each foot 0.22 m outward of
    // its shoulder and 0.2 m below the body's plane, pushed 2 cm into its wall (53 N a
    // foot; the scenario's success criteria keep every servo within its torque), two
    // substeps (see `LOOPS`). Without gear play, as the model.
    let setup = Setup::plan(common::without_play(common::root().join("worlds/scenarios/scaler_brace.toml"))).unwrap();
    assert_eq!(setup.scenario.physics.substeps, 2);
    for (leg, hold) in setup.robot.legs.iter().zip(&setup.stance.footholds) {
        println!("{}: touching at {:.3?} rad", leg.name, hold.as_ref().unwrap().q_touch);
    }
    // Measured: each foot 0.36 % off the model, the total push 0.37 %, the body's rise
    // 1.1 %; asserted at 5 %, 1 % and 5 %.
    agrees_with_the_model(&setup, 2.0, 0.05, 0.01);
}

/// SCALER held on its stand, one foot on a wall of scaler_brace.toml's world, for an
/// outside controller.
fn held_scenario(dir: &Path, robot: &str) -> PathBuf {
    let walls = common::root().join("worlds/worlds/scaler_walls.toml");
    let s = format!("name = \"scaler-held\"\nrobot = \"{robot}\"\nworld = {:?}\nseed = 0\nduration = 12.0\n\n[physics]\n{LOOPS}\n[stance]\nbody_position = [0.0, 0.0, 0.5]\npush = 0.0\n\n[stance.feet]\nLR = {{ wall = \"left\", x = -0.1355, z = -0.2 }}\n\n[task]\nkind = \"hold\"\n\n[success]\nmax_creep_speed = 1.0\nmax_slip = 1.0\nmin_body_height = 0.1\nmax_torque_ratio = 1.0\n", walls.display().to_string());
    let path = dir.join("held.toml");
    std::fs::write(&path, s).unwrap();
    path
}

#[test]
fn the_official_sdk_drives_scalers_xm430s_in_velocity_and_current_based_position_modes() {
    let dir = common::scratch("scaler-modes");
    let read = common::run_with_sdk_client(held_scenario(&dir, "scaler").to_str().unwrap(), 2, &["--duration", "12", "--trace-rate", "0"], "sdk_modes.py");
    println!("{read}");
    assert_eq!(read["ping"].as_object().unwrap().len(), 24);
    assert!(read["ping"].as_object().unwrap().values().all(|m| m == 1020), "every servo an XM430-W350");
    assert_eq!(read["modes"]["1"], 1);
    assert_eq!(read["modes"]["7"], 5);
    // Velocity mode: the PI loop takes the free shoulder to its goal velocity, 15 units
    // (0.36 rad/s), and holds it still at 0.
    let pairs = |key: &str| -> Vec<f64> { read[key].as_array().unwrap().iter().flat_map(|p| p.as_array().unwrap().iter().map(|x| x.as_f64().unwrap())).collect() };
    // The client polls until ten reads in a row are within a unit of the goal (five for
    // the stop), within 5 s of wall time; measured: about 0.6 s after each goal.
    let v = pairs("velocity");
    assert!(v.len() == 20 && v.iter().all(|x| (x - 15.0).abs() <= 1.0), "Present Velocity {v:?}, goal 15 (waited {} s)", read["velocity_wait"]);
    let stopped = pairs("velocity_after_stop");
    assert!(stopped.len() == 10 && stopped.iter().all(|x| x.abs() <= 1.0), "after Goal Velocity 0: {stopped:?} (waited {} s)", read["velocity_after_stop_wait"]);
    // Current-based position: a goal 0.6 rad away, each servo's torque held at its Goal
    // Current (5 units: 13 mA of the 2.7 A stall, 0.024 N·m), whatever the speed (the
    // current loop): the shoulder accelerates steadily toward its goal, then brakes at
    // the same cap (the law's damping term turns the demand round before the goal).
    // Judged on the reads taken while it accelerates.
    let reads: Vec<Vec<f64>> = read["current"].as_array().unwrap().iter().map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect();
    let moving: Vec<Vec<f64>> = reads.iter().take_while(|r| (r[0] - 5.0).abs() <= 0.5 && (r[1] - 5.0).abs() <= 0.5).cloned().collect();
    assert!(moving.len() >= 4, "{} reads at the cap from the start ({reads:?}), Goal Current 5", moving.len());
    assert!(reads.iter().flat_map(|r| &r[..2]).all(|c| c.abs() <= 5.5), "Present Current beyond the cap: {reads:?}");
    // A constant torque from rest: v² = 2·a·(θ − θ₀), the same a at every read (a
    // spurious damping would have it fall off as the speed grows).
    let start = read["current_start"].as_f64().unwrap();
    // (Reads 60 ticks on or more: the integer units weigh on the first few ticks. The
    // client reads shoulder 7's current, velocity and position in one exchange, so each
    // read's three are of one instant: read apart, a loaded machine once let the position
    // run 133 ticks ahead of its velocity, v²/Δθ 39.6 against 54.)
    let accel: Vec<f64> = moving.iter().filter(|r| r[3] - start > 60.0).map(|r| r[2] * r[2] / (r[3] - start)).collect();
    let (lo, hi) = accel.iter().fold((f64::INFINITY, 0.0f64), |(l, h), a| (l.min(*a), h.max(*a)));
    println!("current-based: v²/(θ − θ₀) from {lo:.2} to {hi:.2} units²/tick over {} reads", accel.len());
    assert!(accel.len() >= 3 && hi < 1.25 * lo, "the acceleration changes as the shoulder speeds up: v²/Δθ {accel:?} ({moving:?})");
}

#[test]
fn the_official_sdk_drives_a_gripper_finger_behind_its_law_bridge() {
    // SCALER (climbing) on its two buses, the official SDK on their terminals
    // (tests/python/sdk_bridge.py): every XM430 answers a broadcast ping as model 1020,
    // each finger (a law actuator) as the law bridge; the bridge refuses the velocity
    // mode; the LF finger goes to its closed goal and then 20 mm open (1000 ticks of 20 µm), and
    // settles where its law puts it: within its weight's deflection (m g / k) of the goal.
    let dir = common::scratch("scaler-bridge");
    let scenario = held_scenario(&dir, "scaler/climbing");
    let setup = Setup::load(&scenario).unwrap();
    let read = common::run_with_sdk_client(scenario.to_str().unwrap(), 2, &["--duration", "12", "--trace-rate", "0"], "sdk_bridge.py");
    println!("{read}");
    let models = read["models"].as_object().unwrap();
    assert_eq!(models.len(), setup.robot.joints.iter().map(|j| j.ids.len()).sum::<usize>());
    for j in &setup.robot.joints {
        let want = j.model_number.unwrap_or(dynamixel::table::LAW_BRIDGE_MODEL_NUMBER);
        assert!(j.ids.iter().all(|id| models[&id.to_string()] == want), "{}: {:?}", j.name, j.ids);
    }
    assert_eq!(setup.robot.joints.iter().filter(|j| j.model_number.is_none()).count(), 4, "the four fingers");
    // Operating Mode 1 refused with a Data Range Error (0x04); still position mode.
    assert_eq!(read["velocity_mode"]["result"], 0);
    assert_eq!(read["velocity_mode"]["error"], 4);
    assert_eq!(read["mode"], 3);
    let finger = setup.robot.joints.iter().find(|j| j.name == "LF_finger").unwrap();
    assert_eq!(finger.ticks(0.02), 2048 + 1000);
    let mass = setup.robot.urdf.links.iter().find(|l| l.name == "LF_finger").unwrap().inertial.mass.value;
    let sag = mass * 9.81 / finger.law.stiffness / 2e-5;
    for (key, goal) in [("open", 3048.0), ("closed", 2048.0)] {
        let reads: Vec<f64> = read[key].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        let last = *reads.last().unwrap();
        println!("{key}: settled at {last} ticks after {} reads, goal {goal}, its weight's deflection {sag:.1} ticks", reads.len());
        assert!(reads.len() >= 10 && (last - goal).abs() <= sag + 1.0, "{key}: {reads:?}");
    }
    // It moved: it started (torque off: slid to its 30 mm stop) far from the first goal.
    let start = read["start"].as_f64().unwrap();
    assert!((start - 2048.0).abs() > 500.0, "started at {start} ticks");
}

#[test]
fn scaler_climbing_braces_between_two_walls() {
    // The climbing configuration through its two buses (its gripper fingers, law
    // actuators, each behind a law bridge): 6-DoF limbs (5-bar + wrist) to the grasp points,
    // the body's parallelogram joint and its two mimics held by their servo, walls 0.8 m
    // apart, each grasp point pushed 3 cm. Measured: each foot 0.11 % off the model,
    // the total push 0.11 % (driven directly, 0.17 and 0.18 %); the body rises 15.1 mm against the model's 16.8: the
    // grasp points slide about a millimetre while they load (friction used 0.73 of μ =
    // 1; at a 2 cm push, 0.87 and 3 mm). Asserted at 5 %, 1 %, and the rise within what
    // they slid.
    let dir = common::scratch("scaler-climbing-brace");
    let world = dir.join("walls.toml");
    std::fs::write(&world, "[ground]\nheight = 0.0\nmu = 0.8\n\n[chimney]\ndistance = 0.8\nalpha_deg = 0.0\nmu = 1.0\nwidth = 2.0\nheight = 2.0\n").unwrap();
    let robot = Path::new(robots::ROBOTS_DIR).join("scaler/climbing.toml");
    let feet = [("LF", "left", 0.1355, -0.3), ("RF", "right", 0.1355, -0.3), ("LR", "left", -0.1355, -0.3), ("RR", "right", -0.1355, -0.3)];
    let path = stands::brace_scenario(&dir, &robot, &world, &feet, 0.6, 0.03, true, 3.0);
    let text = std::fs::read_to_string(&path).unwrap().replace("[physics]\nbacklash = false\n", &format!("[physics]\nbacklash = false\n{LOOPS}"));
    std::fs::write(&path, text).unwrap();
    let setup = Setup::load(&path).unwrap();
    for (leg, hold) in setup.robot.legs.iter().zip(&setup.stance.footholds) {
        println!("{}: touching at {:.3?} rad", leg.name, hold.as_ref().unwrap().q_touch);
    }
    agrees_with_the_model(&setup, 2.0, 0.05, 0.01);
}
