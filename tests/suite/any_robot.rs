//! Any robot from its URDF (issue #12): robots these tests build themselves load, brace
//! and hold in the simulator, and the compliance model predicts their forces as it does
//! SiLVIA's, without a line of chimney knowing their shape.

use crate::common;
use crate::stands;

use sim::{Run, Setup};
use stands::{agrees_with_the_model, brace_scenario, stand_scenario};
use std::fmt::Write;
use std::path::{Path, PathBuf};

use robots::generated::{LegJoint, Servos as Pair, MX106};

/// [`robots::generated::hexapod`] (SiLVIA's body and hips, MX-106 pairs) into `dir`.
fn hexapod(dir: &Path, joints: &[LegJoint], foot: f64, reference: &[f64]) -> PathBuf {
    robots::generated::hexapod(dir, joints, foot, reference).unwrap()
}

/// [`robots::generated::legged`] into `dir`.
#[allow(clippy::too_many_arguments)]
fn legged(dir: &Path, name: &str, body: f64, payload: f64, legs: &[(&str, f64, f64, f64)], joints: &[LegJoint], foot: f64, reference: &[f64], servos: &Pair) -> PathBuf {
    robots::generated::legged(dir, name, body, payload, legs, joints, foot, reference, servos).unwrap()
}

/// SiLVIA's footholds (worlds/scenarios/brace.toml) between walls 1.23 m apart, through
/// the buses when `bus`.
fn silvia_brace(dir: &Path, robot: &Path, bus: bool, duration: f64) -> PathBuf {
    let world = common::root().join("worlds/worlds/parallel_walls.toml");
    let feet = [("LF", "left", 0.28, -0.12), ("LM", "left", 0.0, -0.12), ("LR", "left", -0.28, -0.12), ("RF", "right", 0.28, -0.12), ("RM", "right", 0.0, -0.12), ("RR", "right", -0.28, -0.12)];
    brace_scenario(dir, robot, &world, &feet, 0.8, 0.02, bus, duration)
}

/// SiLVIA's leg with its tibia split in two ([`robots::generated::four_joint_leg`]).
fn four_joint_legs() -> Vec<LegJoint> {
    robots::generated::four_joint_leg()
}

#[test]
fn a_generated_hexapod_with_four_joint_legs_braces_as_the_compliance_model_predicts() {
    let dir = common::scratch("hexapod4");
    let robot = hexapod(&dir, &four_joint_legs(), 0.175, &[0.0, -0.4, 1.0, 0.4]);
    let setup = Setup::load(silvia_brace(&dir, &robot, true, 3.0)).unwrap();
    let r = &setup.robot;
    assert_eq!((r.legs.len(), r.joints.len()), (6, 24));
    assert!(r.legs.iter().all(|l| l.kinematics.dof() == 4 && l.kinematics.analytic.is_none()));
    // The stance's inverse kinematics (numerical, the redundant leg nearest its
    // reference) puts every foot on its foothold.
    for (leg, hold) in r.legs.iter().zip(&setup.stance.footholds) {
        let hold = hold.as_ref().unwrap();
        let toward = setup.stance.body_pose.rotation.inverse() * -hold.normal;
        let at = setup.stance.body_pose * leg.kinematics.contact_point(&hold.q_touch, &toward);
        assert!((at - hold.contact).norm() < 1e-7, "{}: {at} vs {}", leg.name, hold.contact);
    }
    // Measured 2.5 % at the worst foot, 0.4 % in total; asserted at 5 % and 1 % (SiLVIA's
    // own, tests/suite/compliance.rs, are 10 % and 2 %).
    agrees_with_the_model(&setup, 2.0, 0.05, 0.01);
}

/// A scenario's `[payload]` on a robot the test builds: the generated hexapod of
/// four-joint legs carries 2 kg off its centre (x 5 cm, y 2 cm, 6 cm up); its mass and
/// centre move by it, and braced through the buses its feet carry the whole weight as
/// the compliance model, payload included, predicts.
#[test]
fn a_generated_hexapod_carrying_a_payload_braces_as_the_compliance_model_predicts() {
    let dir = common::scratch("hexapod4-payload");
    let robot = hexapod(&dir, &four_joint_legs(), 0.175, &[0.0, -0.4, 1.0, 0.4]);
    let bare = robots::RobotModel::load(&robot).unwrap();
    let scenario = silvia_brace(&dir, &robot, true, 3.0);
    let text = std::fs::read_to_string(&scenario).unwrap().replacen("[physics]", "[payload]\nmass = 2.0\nposition = [0.05, 0.02, 0.06]\n\n[physics]", 1);
    std::fs::write(&scenario, text).unwrap();
    let setup = Setup::load(&scenario).unwrap();
    let r = &setup.robot;
    assert!((r.total_mass - bare.total_mass - 2.0).abs() < 1e-9);
    let ((m0, c0), (m1, c1)) = (bare.body_inertial(), r.body_inertial());
    let expected = (c0.coords * m0 + nalgebra::Vector3::new(0.05, 0.02, 0.06) * 2.0) / m1;
    assert!((m1 - m0 - 2.0).abs() < 1e-9 && (c1.coords - expected).norm() < 1e-9, "body {m1} kg at {c1}");
    agrees_with_the_model(&setup, 2.0, 0.05, 0.01);
}

/// The same hexapod with one multibody per leg (`[physics] articulation = "limbs"`):
/// a mount per leg, each leg's multibody its mount's six free coordinates and its four
/// joints, the body's its own six (its anchor), and the brace still the model's.
#[test]
fn a_generated_hexapod_with_one_multibody_per_leg_braces_as_the_compliance_model_predicts() {
    let dir = common::scratch("hexapod4-limbs");
    let robot = hexapod(&dir, &four_joint_legs(), 0.175, &[0.0, -0.4, 1.0, 0.4]);
    let mut loaded = sim::Loaded::load(silvia_brace(&dir, &robot, true, 3.0)).unwrap();
    loaded.scenario.physics.articulation = worlds::Articulation::Limbs;
    let setup = Setup::plan(loaded).unwrap();
    let run = Run::new(&setup, Default::default()).unwrap();
    assert_eq!(run.physics().robot.mounts.len(), 6);
    let mut coordinates = run.physics().coordinates();
    coordinates.sort();
    assert_eq!(coordinates, vec![6, 10, 10, 10, 10, 10, 10]);
    // Measured 2.9 % at the worst foot, 0.4 % in total (one multibody: 2.1 %, 0.4 %),
    // the body's rise 0.84 mm under the model's; the bounds of the one-multibody test.
    agrees_with_the_model(&setup, 2.0, 0.05, 0.01);
}

#[test]
fn a_generated_hexapod_whose_tarsus_mimics_its_tibia_braces_as_the_compliance_model_predicts() {
    // The 4-joint hexapod with each tarsus a URDF <mimic> of its tibia (half its angle
    // plus 0.1 rad) and no servo of its own: the legs have three coordinates, and the
    // simulator couples the tarsus to the tibia (a rapier multibody DoF coupling).
    let dir = common::scratch("hexapod-mimic");
    let robot = hexapod(&dir, &four_joint_legs(), 0.175, &[0.0, -0.4, 1.0, 0.4]);
    let (mut urdf, mut toml) = (std::fs::read_to_string(dir.join("robot.urdf")).unwrap(), std::fs::read_to_string(&robot).unwrap());
    for leg in ["LF", "LM", "LR", "RF", "RM", "RR"] {
        let open = format!(r#"<joint name="{leg}_tarsus" type="revolute">"#);
        assert!(urdf.contains(&open));
        urdf = urdf.replace(&open, &format!(r#"{open}<mimic joint="{leg}_tibia" multiplier="0.5" offset="0.1"/>"#));
        toml = toml.replace(&format!(r#", "{leg}_tarsus"]"#), "]");
        let block = format!("[joints.{leg}_tarsus]\n");
        let start = toml.find(&block).unwrap();
        let end = start + toml[start..].find("\n\n").unwrap() + 2;
        toml.replace_range(start..end, "");
    }
    toml = toml.replace("reference = [0.0, -0.4, 1.0, 0.4]", "reference = [0.0, -0.4, 0.9]");
    std::fs::write(dir.join("robot.urdf"), urdf).unwrap();
    std::fs::write(&robot, toml).unwrap();
    let setup = Setup::load(silvia_brace(&dir, &robot, true, 3.0)).unwrap();
    let r = &setup.robot;
    assert_eq!(r.joints.len(), 18);
    assert!(r.legs.iter().all(|l| l.kinematics.dof() == 3 && l.kinematics.chain.joints.len() == 4 && l.kinematics.chain.joints[3].mimic.is_some()));
    // The coupling holds in the simulator: after the brace each tarsus is at half its
    // tibia plus 0.1 rad.
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 1.0 {
        run.step();
    }
    let p = run.physics();
    let angle = |name: &str| {
        let k = p.robot.link_names.iter().position(|n| n == name).unwrap();
        let (_, _, _, link) = p.multibody_joints.iter().find(|(_, _, _, l)| l.rigid_body_handle() == p.robot.links[k]).unwrap();
        link.joint().coords()[3] as f64
    };
    for leg in ["LF", "RM"] {
        let (tibia, tarsus) = (angle(&format!("{leg}_tibia")), angle(&format!("{leg}_tarsus")));
        println!("{leg}: tibia {tibia:.5} rad, tarsus {tarsus:.5} rad");
        assert!((tarsus - (0.5 * tibia + 0.1)).abs() < 1e-4, "{leg}: tarsus {tarsus} does not mimic tibia {tibia}");
    }
    agrees_with_the_model(&setup, 2.0, 0.05, 0.01);
}

#[test]
fn a_force_torque_sensor_at_an_ankle_reads_what_its_servo_holds() {
    // The 4-joint hexapod braced, a six-axis sensor at LM's ankle (the tarsus link, at
    // its joint): the wrench the wall and gravity put on the tarsus, about the ankle. At
    // rest the ankle's servo holds exactly its moment about the joint's axis (y):
    // τ_servo + M_y = 0, the servo's torque from its law, the sensor's from the contact
    // impulses and the link's weight.
    let dir = common::scratch("hexapod4-ft");
    let robot = hexapod(&dir, &four_joint_legs(), 0.175, &[0.0, -0.4, 1.0, 0.4]);
    let toml = std::fs::read_to_string(&robot).unwrap() + "[[ft_sensors]]\nname = \"LM_ankle\"\nlink = \"LM_tarsus\"\n";
    std::fs::write(&robot, toml).unwrap();
    let setup = Setup::load(silvia_brace(&dir, &robot, false, 3.0)).unwrap();
    assert_eq!(setup.robot.ft_sensors[0].carries, ["LM_tarsus"]);
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 2.0 {
        run.step();
    }
    let r = run.readings().clone();
    let w = r.force_torque[0];
    let j = setup.robot.joint_index("LM_tarsus").unwrap();
    let tau = run.servos()[j].torque();
    println!("LM ankle: sensor force {:.3?} N, torque {:.4?} N·m; the ankle servo {tau:.4} N·m", w.force, w.torque);
    assert!(tau.abs() > 1.0, "the ankle carries a real load ({tau} N·m)");
    // Measured 4.2253 against 4.2252 N·m; asserted at 1 %.
    assert!((w.torque[1] + tau).abs() < 0.01 * tau.abs(), "sensor M_y {} vs servo {tau}", w.torque[1]);
    // Its force is the wall's on the foot and the tarsus's weight, in the tarsus's axes.
    let leg = setup.robot.legs.iter().position(|l| l.name == "LM").unwrap();
    let foot = run.feet()[leg].0.force();
    let m = setup.robot.urdf.links.iter().find(|l| l.name == "LM_tarsus").unwrap().inertial.mass.value;
    let pose = run.physics().pose_of(run.physics().robot.ft[0].body);
    let expected = pose.rotation.inverse() * (foot + nalgebra::Vector3::new(0.0, 0.0, -9.81 * m));
    assert!((nalgebra::Vector3::from(w.force) - expected).norm() < 1e-6 * expected.norm().max(1.0), "{:?} vs {expected}", w.force);
    // The IMU reads the body's orientation through the same interface (its last sample,
    // taken at the step's start: the braced body is still).
    let off = r.imu.angle_to(&run.physics().body_pose().rotation);
    assert!(off < 1e-6, "IMU {off} rad off the body");
}

#[test]
fn a_generated_hexapod_with_telescoping_tibias_braces_as_the_compliance_model_predicts() {
    // SiLVIA's leg whose tibia slides in and out along itself (a prismatic joint, ±5 cm,
    // a law actuator behind a law bridge), through the buses: the slides' goals go on
    // the wire in the bridge's ticks (24.4 µm, so that ±5 cm fit the 4096).
    let dir = common::scratch("hexapod-slide");
    let robot = hexapod(&dir, &telescoping_legs(), 0.175, &[0.0, -0.9, 1.7, 0.0]);
    let setup = Setup::load(silvia_brace(&dir, &robot, true, 3.0)).unwrap();
    let r = &setup.robot;
    let slides: Vec<&robots::Joint> = r.joints.iter().filter(|j| j.motion == robots::chain::Motion::Prismatic).collect();
    assert!(slides.len() == 6 && slides.iter().all(|j| j.model_number.is_none() && j.ticks(0.05) == 4095 && j.ticks(-0.05) == 1));
    assert!(setup.scenario.bus.in_loop);
    // The slide is the redundant joint: where the leg settles among the postures that
    // reach each foothold is its springs' choice (`planners::contact::settled_angles`;
    // the inverse kinematics' choice put the model 546 % off). Measured through the
    // buses 0.35 % at the worst foot, 0.17 % in total (driven directly: 0.11 and 0.03 %;
    // the bus adds its 24 µm ticks, 0.5 N of a slide's 20 kN/m); asserted at 5 % and 1 %.
    agrees_with_the_model(&setup, 2.0, 0.05, 0.01);
}

/// SiLVIA's leg with a telescoping tibia: coxa, femur, tibia, then a ±5 cm slide.
fn telescoping_legs() -> Vec<LegJoint> {
    let mut joints = four_joint_legs();
    joints.truncate(3);
    joints[2].offset = 0.195;
    joints.push(LegJoint { name: "slide", slide: true, axis: [1.0, 0.0, 0.0], offset: 0.2, limits: [-0.05, 0.05], mass: 0.1, com: 0.0875 });
    joints
}

/// The generated 3-joint hexapod with its front pair of legs on a segment that pitches:
/// `body_pitch`, a revolute joint about y 0.1 m ahead of the body's centre, a pair of
/// MX-106 held at 0, the segment 0.5 kg.
fn hexapod_with_a_pitching_front(dir: &Path) -> PathBuf {
    let mut joints = four_joint_legs();
    joints.truncate(3);
    joints[2].offset = 0.195;
    let path = hexapod(dir, &joints, 0.375, &[0.0, -0.4, 1.0]);
    let urdf = std::fs::read_to_string(dir.join("robot.urdf")).unwrap();
    let mut urdf = urdf.replacen("</robot>", r#"<link name="front"><inertial><origin xyz="0.05 0 0"/><mass value="0.5"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link><joint name="body_pitch" type="revolute"><parent link="body"/><child link="front"/><origin xyz="0.1 0 0"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="0.5" effort="25" velocity="4.7"/></joint></robot>"#, 1);
    for leg in ["LF", "RF"] {
        let from = format!(r#"<parent link="body"/><child link="{leg}_coxa"/><origin xyz="0.19 "#);
        assert!(urdf.contains(&from));
        urdf = urdf.replacen(&from, &format!(r#"<parent link="front"/><child link="{leg}_coxa"/><origin xyz="0.09 "#), 1);
    }
    std::fs::write(dir.join("robot.urdf"), urdf).unwrap();
    let toml = std::fs::read_to_string(&path).unwrap().replacen("body_link = \"body\"\n", "body_link = \"body\"\nbody_joints = [{ joint = \"body_pitch\", angle = 0.0 }]\n", 1)
        + "[joints.body_pitch]\nservo = \"MX-106\"\nids = [100, 101]\np_gain = 850\ntorque_limit = 25.0\nlimits = [-0.5, 0.5]\n";
    std::fs::write(&path, toml).unwrap();
    path
}

#[test]
fn a_generated_hexapod_whose_front_pitches_braces_as_the_compliance_model_predicts() {
    // The front legs carry their share of the weight (friction up the walls) ahead of
    // the body joint: the joint's servos hold a torque. The stance preloads them by it
    // (`robots::body_joint`: the virtual work of the feet's forces and the weights), so
    // that the joint sits at the angle the planners hold it rigid at. Measured through
    // the buses: the joint holds 2.6 N·m (goal 0.021 rad); preloaded, the worst foot
    // (a middle one, 35 N) 2.1 % off the model and the total 0.17 %, as the same robot
    // with its front fixed on (1.7 %, 0.15 %); held at 0 instead, 13.0 % and 0.31 %.
    // Asserted: 5 % and 1 %, within 1 % of the rigid body's, and held at 0 twice as far.
    let dir = common::scratch("hexapod-pitch");
    let robot = hexapod_with_a_pitching_front(&dir);
    let mut setup = Setup::load(silvia_brace(&dir, &robot, true, 3.0)).unwrap();
    let r = &setup.robot;
    let (j, _) = r.body_joints[0];
    let k = r.joints[j].law.stiffness;
    let preload = setup.stance.q_push[j];
    println!("body_pitch: goal {preload:.5} rad ({:.3} N·m at {k:.1} N·m/rad)", -preload * k);
    assert!((-preload * k).abs() > 1.0, "a load worth holding: {} N·m", -preload * k);
    let (worst, total) = stands::braced_against_the_model(&setup, 2.0);
    println!("preloaded: worst foot {:.2} %, total {:.2} %", worst * 100.0, total * 100.0);
    // Without the preload the joint gives by the torque over its stiffness.
    setup.stance.q_push[j] = 0.0;
    setup.stance.q_hover[j] = 0.0;
    let (worst_rigid, total_rigid) = stands::braced_against_the_model(&setup, 2.0);
    println!("held at 0: worst foot {:.2} %, total {:.2} %", worst_rigid * 100.0, total_rigid * 100.0);
    // The same hexapod with a rigid body (its front 0.5 kg fixed on), the baseline.
    let plain = common::scratch("hexapod-pitch-plain");
    let robot = hexapod_with_a_pitching_front(&plain);
    let toml = std::fs::read_to_string(&robot).unwrap().replacen("body_joints = [{ joint = \"body_pitch\", angle = 0.0 }]\n", "", 1);
    let toml = &toml[..toml.find("[joints.body_pitch]").unwrap()];
    std::fs::write(&robot, toml).unwrap();
    let urdf = std::fs::read_to_string(plain.join("robot.urdf")).unwrap().replacen(r#"<joint name="body_pitch" type="revolute">"#, r#"<joint name="body_pitch" type="fixed">"#, 1);
    std::fs::write(plain.join("robot.urdf"), urdf).unwrap();
    let (worst_plain, total_plain) = stands::braced_against_the_model(&Setup::load(silvia_brace(&plain, &robot, true, 3.0)).unwrap(), 2.0);
    println!("rigid body: worst foot {:.2} %, total {:.2} %", worst_plain * 100.0, total_plain * 100.0);
    assert!(worst < 0.05 && total < 0.01, "worst foot {worst}, total {total}");
    assert!(worst < worst_plain + 0.01, "preloaded {worst} against the rigid body's {worst_plain}");
    assert!(worst_rigid > 2.0 * worst, "the preload makes no difference: {worst_rigid} vs {worst}");
}

#[test]
fn a_generated_quadruped_with_two_joint_legs_stands_and_the_force_planner_says_why_it_cannot_plan_it() {
    // Legs of a hip yaw and a pitch (a 2-DoF leg yields in two directions only): the
    // simulator stands it on the ground through the buses; the compliance model, which
    // needs a leg that yields in every direction (eq 4.7), refuses it naming the leg.
    let dir = common::scratch("quadruped-2dof");
    let joints = [
        LegJoint { name: "hip", slide: false, axis: [0.0, 0.0, 1.0], offset: 0.0, limits: [-1.0, 1.0], mass: 0.3, com: 0.02 },
        LegJoint { name: "thigh", slide: false, axis: [0.0, 1.0, 0.0], offset: 0.05, limits: [-1.6, 1.6], mass: 0.2, com: 0.1 },
    ];
    let legs = [("LF", 0.15, 0.1, 45.0), ("RF", 0.15, -0.1, -45.0), ("LR", -0.15, 0.1, 135.0), ("RR", -0.15, -0.1, -135.0)];
    let reference = [0.0, 0.9];
    let robot = legged(&dir, "two-joint quadruped", 2.0, 0.0, &legs, &joints, 0.25, &reference, &MX106);
    let r = robots::RobotModel::load(&robot).unwrap();
    assert!(r.legs.iter().all(|l| l.joints.len() == 2));
    // Footholds where the legs reach at the reference posture, the body at the height
    // that puts the foot spheres on the ground.
    let feet: Vec<(&str, f64, f64)> = r.legs.iter().map(|l| {
        let p = l.kinematics.foot_center(&reference);
        (l.name.as_str(), p.x, p.y)
    }).collect();
    let leg = &r.legs[0];
    let height = -leg.kinematics.foot_center(&reference).z + leg.kinematics.foot_radius;
    let scenario = stand_scenario(&dir, &robot, height, &feet, 0.0, true, 4.0);
    let setup = Setup::load(&scenario).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 3.0 {
        run.step();
    }
    let z3 = run.physics().body_pose().translation.z;
    while run.physics().time < 4.0 {
        run.step();
    }
    let z4 = run.physics().body_pose().translation.z;
    let carried: f64 = run.feet().iter().map(|(c, _)| c.force().z).sum();
    let weight = r.total_mass * setup.scenario.physics.gravity;
    println!("two-joint quadruped, {:.2} kg: body at {z4:.4} m (stance {height:.4}), {:.4} mm in the last second, feet carry {carried:.2} N of {weight:.2}", r.total_mass, (z4 - z3) * 1e3);
    assert!((z4 - height).abs() < 0.02 && (z4 - z3).abs() < 1e-4 && (carried - weight).abs() < 0.01 * weight);
    // Asked for a force plan: refused, naming the scenario's field, the leg and why.
    let text = std::fs::read_to_string(&scenario).unwrap().replacen("[stance.feet]", "[stance.force_plan]\n\n[stance.feet]", 1);
    std::fs::write(&scenario, text).unwrap();
    let msg = Setup::load(&scenario).err().expect("refused").to_string();
    assert!(msg.contains("stance.force_plan") && msg.contains("leg LF") && msg.contains("2 joint") && msg.contains("three joints or more"), "{msg}");
}

#[test]
fn a_law_bridges_tick_must_hold_its_joint() {
    let dir = common::scratch("hexapod-slide-bad");
    let path = hexapod(&dir, &telescoping_legs(), 0.175, &[0.0, -0.9, 1.7, 0.0]);
    let good = std::fs::read_to_string(&path).unwrap();
    let law = "law = { stiffness = 20000.0, damping = 50.0, torque_limit = 300.0 }";
    let load = |law_line: &str| {
        std::fs::write(&path, good.replacen(law, law_line, 1)).unwrap();
        robots::RobotModel::load(&path)
    };
    // A 10 µm tick cannot count ±5 cm in 4096 ticks: an error naming the tick and the joint.
    let msg = load("law = { stiffness = 20000.0, damping = 50.0, torque_limit = 300.0, tick = 1e-5 }").unwrap_err().to_string();
    assert!(msg.contains("robot.toml") && msg.contains("servo_models.slide.law.tick") && msg.contains("LF_slide") && msg.contains("0..4095"), "{msg}");
    let msg = load("law = { stiffness = 20000.0, damping = 50.0, torque_limit = 300.0, tick = -1e-4 }").unwrap_err().to_string();
    assert!(msg.contains("servo_models.slide.law.tick"), "{msg}");
    // 0.1 mm a tick holds it: ±500 ticks about 2048.
    let r = load("law = { stiffness = 20000.0, damping = 50.0, torque_limit = 300.0, tick = 1e-4 }").unwrap();
    let slide = r.joints.iter().find(|j| j.name == "LF_slide").unwrap();
    assert_eq!((slide.ticks(0.05), slide.ticks(-0.05), slide.ticks(0.01234)), (2548, 1548, 2171));
    assert!((slide.from_ticks(2171) - 0.0123).abs() < 1e-12);
    // A turning joint's bridge counts 4096 ticks a turn: no tick.
    let turning = good.replacen("[servo_models.slide]\n", "[servo_models.turning]\nlaw = { stiffness = 50.0, damping = 1.0, torque_limit = 25.0, tick = 1e-4 }\n\n[servo_models.slide]\n", 1).replacen("servo = \"MX-106\"", "servo = \"turning\"", 1).replacen("p_gain = 850\n", "", 1);
    std::fs::write(&path, turning).unwrap();
    let msg = robots::RobotModel::load(&path).unwrap_err().to_string();
    assert!(msg.contains("servo_models.turning.law.tick") && msg.contains("turns"), "{msg}");
}

#[test]
fn a_leg_must_list_the_joints_its_chain_moves_by() {
    let dir = common::scratch("hexapod4-bad");
    let path = hexapod(&dir, &four_joint_legs(), 0.175, &[0.0, -0.4, 1.0, 0.4]);
    let good = std::fs::read_to_string(&path).unwrap();
    let load = |text: &str| {
        std::fs::write(&path, text).unwrap();
        robots::RobotModel::load(&path).map(|_| ()).unwrap_err().to_string()
    };
    // Three of the four joints: once cut silently, now an error naming the leg and the chain.
    let cut = good.replacen(r#"joints = ["LF_coxa", "LF_femur", "LF_tibia", "LF_tarsus"]"#, r#"joints = ["LF_coxa", "LF_femur", "LF_tibia"]"#, 1);
    let msg = load(&cut);
    assert!(msg.contains("robot.toml") && msg.contains("legs[0] (LF).joints") && msg.contains("LF_tarsus"), "{msg}");
    // Out of order.
    let swapped = good.replacen(r#"["LF_coxa", "LF_femur", "LF_tibia", "LF_tarsus"]"#, r#"["LF_femur", "LF_coxa", "LF_tibia", "LF_tarsus"]"#, 1);
    assert!(load(&swapped).contains("legs[0] (LF).joints"));
    // A reference of the wrong length.
    let short = good.replacen("reference = [0.0, -0.4, 1.0, 0.4]", "reference = [0.0, -0.4, 1.0]", 1);
    let msg = load(&short);
    assert!(msg.contains("legs[0] (LF).reference") && msg.contains("3 angles for 4 joints"), "{msg}");
    // A foot link that is not at the end of a limb from the body.
    let msg = load(&good.replacen(r#"foot_link = "LF_tarsus""#, r#"foot_link = "RF_tarsus""#, 1));
    assert!(msg.contains("legs[0] (LF).joints"), "{msg}");
    let msg = load(&good.replacen(r#"foot_link = "LF_tarsus""#, r#"foot_link = "LF_hand""#, 1));
    assert!(msg.contains("legs[0] (LF).foot_link") && msg.contains("LF_hand"), "{msg}");
}

/// A public URDF not written for chimney (`robots::shared_robots_dir`), read in place.
fn shared(file: &str) -> PathBuf {
    robots::shared_robots_dir().expect("a shared/robots folder beside the checkout or at /work/shared (set CHIMNEY_SHARED to the folder holding robots/)").join(file)
}

/// Appends a leg to a robot.toml being written: its `[[legs]]` entry (`extra` lines
/// added: the foot point, the reference posture) and its joints, each `(name, servo,
/// torque limit, limits)` on an actuator given by its law, numbered from `id`.
fn law_leg(t: &mut String, id: &mut u8, leg: &str, foot: &str, foot_link: &str, extra: &str, joints: &[(String, &str, f64, [f64; 2])]) {
    let names: Vec<&str> = joints.iter().map(|j| j.0.as_str()).collect();
    write!(t, "[[legs]]\nname = \"{leg}\"\njoints = {names:?}\nfoot = \"{foot}\"\nfoot_link = \"{foot_link}\"\n{extra}\n").unwrap();
    for (j, servo, torque, limits) in joints {
        write!(t, "[joints.{j}]\nservo = \"{servo}\"\nids = [{id}]\ntorque_limit = {torque}\nlimits = {limits:?}\n\n").unwrap();
        *id += 1;
    }
}

/// PhantomX's robot.toml as a user would write it for the URDF as it comes: its legs'
/// three joints, the foot a point of each tibia (the URDF has no foot link), its AX-12A
/// servos (Protocol 1.0, which chimney does not emulate) given by their law, and
/// `invalid_inertia` as `invalid_inertia` (the URDF's 24 leg inertias break the
/// triangle inequality).
fn phantomx(dir: &Path, invalid_inertia: &str) -> PathBuf {
    let urdf = shared("phantomx/phantomx.urdf");
    // The URDF's meshes are boxes here (shared/robots/README.md): a tibia's box would
    // touch a wall before its foot, so only the feet touch the world.
    let mut t = format!("name = \"PhantomX\"\nurdf = {:?}\nbody_link = \"MP_BODY\"\ninvalid_inertia = \"{invalid_inertia}\"\nworld_contact = \"feet\"\n\n", urdf.display().to_string());
    // AX-12A at 12 V: stall torque 1.5 N·m, no-load 59 rpm (6.2 rad/s: damping 0.24 N·m·s/rad);
    // its default compliance slope (32) reaches the stall torque over about 0.1 rad: a
    // spring of 15 N·m/rad.
    t += "[servo_models.AX-12A]\nlaw = { stiffness = 15.0, damping = 0.24, torque_limit = 1.5 }\n\n";
    let mut id = 1;
    for leg in ["lf", "lm", "lr", "rf", "rm", "rr"] {
        let joints = ["c1", "thigh", "tibia"].map(|j| (format!("j_{j}_{leg}"), "AX-12A", 1.5, [-2.6, 2.6]));
        law_leg(&mut t, &mut id, &leg.to_uppercase(), &format!("foot_{leg}"), &format!("tibia_{leg}"), "foot_point = [0.0, 0.165, 0.02]\nfoot_radius = 0.01\nreference = [0.0, -0.6, 0.0]\n", &joints);
    }
    let path = dir.join("robot.toml");
    std::fs::write(&path, t).unwrap();
    path
}

#[test]
fn phantomx_as_it_comes_loads_once_its_inertias_are_dealt_with() {
    let dir = common::scratch("phantomx-load");
    // Refused by default, naming the file, the link and what is wrong.
    let msg = robots::RobotModel::load(phantomx(&dir, "refuse")).unwrap_err().to_string();
    assert!(msg.contains("phantomx.urdf") && msg.contains("link `c1_rf`") && msg.contains("triangle inequality") && msg.contains("invalid_inertia"), "{msg}");
    let r = robots::RobotModel::load(phantomx(&dir, "repair")).unwrap();
    println!("{}", r.repaired_inertias.join("\n"));
    assert_eq!(r.repaired_inertias.len(), 24, "every leg link's inertia");
    assert_eq!((r.legs.len(), r.joints.len()), (6, 18));
    assert!((r.total_mass - 1.5602).abs() < 1e-3, "{}", r.total_mass);
    // Joints turn about the URDF's own axes (x of rotated frames) with zero offsets: not
    // SiLVIA's shape, so the general kinematics.
    assert!(r.legs.iter().all(|l| l.kinematics.analytic.is_none()));
    assert!(r.joints.iter().all(|j| j.model_number.is_none() && j.law.stiffness == 15.0));
}

#[test]
fn phantomx_as_it_comes_braces_between_walls() {
    let dir = common::scratch("phantomx-brace");
    let robot = phantomx(&dir, "repair");
    let world = dir.join("walls.toml");
    std::fs::write(&world, "[ground]\nheight = 0.0\nmu = 0.8\n\n[chimney]\ndistance = 0.6\nalpha_deg = 0.0\nmu = 1.0\nwidth = 2.0\nheight = 2.0\n").unwrap();
    let feet = [("LF", "left", 0.16, -0.1), ("LM", "left", 0.0, -0.05), ("LR", "left", -0.16, -0.1), ("RF", "right", 0.16, -0.1), ("RM", "right", 0.0, -0.05), ("RR", "right", -0.16, -0.1)];
    let setup = Setup::load(brace_scenario(&dir, &robot, &world, &feet, 0.4, 0.01, false, 3.0)).unwrap();
    for (leg, hold) in setup.robot.legs.iter().zip(&setup.stance.footholds) {
        println!("{}: touching at {:.3?} rad", leg.name, hold.as_ref().unwrap().q_touch);
    }
    // It holds (no creep, its weight carried: asserted there), the total push is the
    // model's (measured 0.04 %, asserted at 1 %), and so are each foot's force (measured
    // 4.8 %, asserted at 10 %) and the body's rise (2.3 %, asserted at 5 %). The short
    // legs (0.16 m tibias) turn by 0.06 rad as the body rises 12 mm, rolling the 1 cm
    // feet 0.6 mm along the walls: a model that held each foot's centre where it touched
    // (chimney's until the model rolled its feet, `Posture::rolled_angles`) was 29 % off
    // at the middle feet.
    agrees_with_the_model(&setup, 2.0, 0.10, 0.01);
}


/// Unitree Go1's robot.toml for the URDF as it comes: its motors (not Dynamixels) given
/// by a PD law as its own controllers run them, its feet the URDF's spheres on fixed
/// foot links, only the feet touching the world (its meshes are boxes here).
fn go1(dir: &Path) -> PathBuf {
    let urdf = shared("go1/go1.urdf");
    let mut t = format!("name = \"Go1\"\nurdf = {:?}\nbody_link = \"trunk\"\nworld_contact = \"feet\"\n\n", urdf.display().to_string());
    // Go1's joint motors: 23.7 N·m at hip and thigh, 35.55 N·m at the knee (the URDF's
    // effort limits), under a PD law of 80 N·m/rad and 2 N·m·s/rad.
    t += "[servo_models.go1-hip]\nlaw = { stiffness = 80.0, damping = 2.0, torque_limit = 23.7 }\n\n[servo_models.go1-knee]\nlaw = { stiffness = 80.0, damping = 2.0, torque_limit = 35.55 }\n\n";
    let mut id = 1;
    for leg in ["FR", "FL", "RR", "RL"] {
        let joints = [("hip", "go1-hip", 23.7, [-0.863, 0.863]), ("thigh", "go1-hip", 23.7, [-0.686, 4.501]), ("calf", "go1-knee", 35.55, [-2.818, -0.888])].map(|(j, servo, torque, limits)| (format!("{leg}_{j}_joint"), servo, torque, limits));
        law_leg(&mut t, &mut id, leg, &format!("{leg}_foot"), &format!("{leg}_foot"), "reference = [0.0, 0.8, -1.5]\n", &joints);
    }
    let path = dir.join("robot.toml");
    std::fs::write(&path, t).unwrap();
    path
}

#[test]
fn go1_as_it_comes_stands_on_the_ground_as_the_compliance_model_predicts() {
    let dir = common::scratch("go1-stand");
    let robot = go1(&dir);
    let r = robots::RobotModel::load(&robot).unwrap();
    assert_eq!((r.legs.len(), r.joints.len()), (4, 12));
    assert!(r.repaired_inertias.is_empty(), "{:?}", r.repaired_inertias);
    println!("Go1: {:.2} kg", r.total_mass);
    let feet = [("FR", 0.19, -0.13), ("FL", 0.19, 0.13), ("RR", -0.19, -0.13), ("RL", -0.19, 0.13)];
    let scenario = stand_scenario(&dir, &robot, 0.3, &feet, 0.005, false, 5.0);
    let setup = Setup::load(&scenario).unwrap();
    agrees_with_the_model(&setup, 4.0, 0.05, 0.01);
}

#[test]
fn anymal_c_as_it_comes_stands_on_the_ground() {
    let dir = common::scratch("anymal-stand");
    let urdf = shared("anymal_c/anymal_c.urdf");
    // ANYdrive actuators (80 N·m, the URDF's effort) under a PD law of 400 N·m/rad and
    // 8 N·m·s/rad; the feet the URDF's own spheres (3 cm, unnamed: each foot link's only
    // sphere); five of its inertias are not physical.
    let mut t = format!("name = \"ANYmal C\"\nurdf = {:?}\nbody_link = \"base\"\ninvalid_inertia = \"repair\"\nworld_contact = \"feet\"\n\n[servo_models.ANYdrive]\nlaw = {{ stiffness = 400.0, damping = 8.0, torque_limit = 80.0 }}\n\n", urdf.display().to_string());
    let mut id = 1;
    for leg in ["LF", "RF", "LH", "RH"] {
        let haa = if leg.starts_with('L') { [-0.72, 0.49] } else { [-0.49, 0.72] };
        let joints = [("HAA", haa), ("HFE", [-3.14, 3.14]), ("KFE", [-3.14, 3.14])].map(|(j, limits)| (format!("{leg}_{j}"), "ANYdrive", 80.0, limits));
        law_leg(&mut t, &mut id, leg, &format!("{leg}_sphere"), &format!("{leg}_FOOT"), "reference = [0.0, 0.4, -0.8]\n", &joints);
    }
    let robot = dir.join("robot.toml");
    std::fs::write(&robot, t).unwrap();
    let r = robots::RobotModel::load(&robot).unwrap();
    println!("{}", r.repaired_inertias.join("\n"));
    assert_eq!(r.repaired_inertias.len(), 5);
    assert!((r.total_mass - 52.135).abs() < 1e-3, "{}", r.total_mass);
    let feet = [("LF", 0.45, 0.3), ("RF", 0.45, -0.3), ("LH", -0.45, 0.3), ("RH", -0.45, -0.3)];
    let setup = Setup::load(stand_scenario(&dir, &robot, 0.55, &feet, 0.005, false, 5.0)).unwrap();
    for (leg, hold) in setup.robot.legs.iter().zip(&setup.stance.footholds) {
        println!("{}: standing at {:.3?} rad", leg.name, hold.as_ref().unwrap().q_touch);
    }
    agrees_with_the_model(&setup, 4.0, 0.05, 0.01);
}

/// A copy of the shipped scenario `name` (with the `edits` replaced in its text) for the
/// generated hexapod with four-joint legs, written into a scratch folder `dir`: its path.
fn four_joint_scenario(dir: &str, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let dir = common::scratch(dir);
    let robot = hexapod(&dir, &four_joint_legs(), 0.175, &[0.0, -0.4, 1.0, 0.4]);
    let scenarios = common::root().join("worlds/scenarios");
    let mut text = std::fs::read_to_string(scenarios.join(name))
        .unwrap()
        .replace("robot = \"silvia\"", &format!("robot = {:?}", robot.display().to_string()))
        .replace("world = \"../worlds/", &format!("world = \"{}/../worlds/", scenarios.display()));
    for (from, to) in edits {
        assert!(text.contains(from), "{name} has no `{from}`");
        text = text.replace(from, to);
    }
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_generated_hexapod_with_four_joint_legs_climbs_between_parallel_walls() {
    // SiLVIA's climb (worlds/scenarios/climb_parallel.toml: posture plan, a force plan a
    // critical instant, the one-leg gait through the buses) with the 4-joint legs:
    // every inverse kinematics of the stance, the gait and the odometry is numerical.
    let setup = Setup::load(four_joint_scenario("hexapod4-climb", "climb_parallel.toml", &[])).unwrap();
    let r = sim::run(&setup, &sim::RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let c = r.climb.clone().expect("a climb reports its metrics");
    println!(
        "4-joint hexapod: climbed {:.3} m (plan {:.3}) in {} rounds, {:.1} s simulated; slip {:.2} mm; peak torque {:.0} %; forces median {:.1} % p90 {:.1} %; S_mu {:.2}/{:.2}",
        c.height_climbed, c.planned_climb, c.rounds_done, r.sim_time, c.max_slip * 1e3, c.peak_torque_ratio * 100.0, c.force_error_median * 100.0, c.force_error_p90 * 100.0, c.planned_s_mu, c.simulated_s_mu
    );
    assert!(r.outcome.success, "{}", r.outcome.reason);
    assert!(c.height_climbed >= 0.5 && (c.height_climbed - c.planned_climb).abs() < 0.03, "climbed {:.3} m of {:.3}", c.height_climbed, c.planned_climb);
    assert!(c.max_slip <= 0.001, "a foot slid {:.2} mm", c.max_slip * 1e3);
    assert!(c.force_error_median <= 0.05 && c.force_error_p90 <= 0.10, "forces {:.1} % / {:.1} % off the plan", c.force_error_median * 100.0, c.force_error_p90 * 100.0);
}

#[test]
fn a_generated_quadruped_on_paired_xm430s_stands_with_a_payload_through_the_buses() {
    // SCALER's walking numbers where the dissertation gives them (Table 3.2: body 2.5 kg,
    // a leg 0.95 kg; paired XM430-W350, section 3.1), a 3 kg payload fixed on its body,
    // its legs SiLVIA-shaped serial chains (not SCALER's 5-bar linkages): the XM430's
    // control table and firmware law in the loop, feet on the ground.
    const XM430: Pair = Pair { model: "XM430-W350", spec: "model_number = 1020\nfirmware = \"46\"\nstall_torque = 4.1\nno_load_speed = 4.8\nstall_current = 2.3\n", p_gain: 800, torque_limit: 8.2 };
    let joints = vec![
        LegJoint { name: "coxa", slide: false, axis: [0.0, 0.0, 1.0], offset: 0.0, limits: [-1.0, 1.0], mass: 0.45, com: 0.02 },
        LegJoint { name: "femur", slide: false, axis: [0.0, 1.0, 0.0], offset: 0.05, limits: [-1.6, 1.6], mass: 0.3, com: 0.08 },
        LegJoint { name: "tibia", slide: false, axis: [0.0, 1.0, 0.0], offset: 0.16, limits: [0.0, 2.7], mass: 0.2, com: 0.1 },
    ];
    let legs = [("FL", 0.15, 0.1, 45.0), ("FR", 0.15, -0.1, -45.0), ("HL", -0.15, 0.1, 135.0), ("HR", -0.15, -0.1, -135.0)];
    let dir = common::scratch("quadruped-xm430");
    let robot = legged(&dir, "generated quadruped", 2.5, 3.0, &legs, &joints, 0.2, &[0.0, -0.6, 1.8], &XM430);
    let r = robots::RobotModel::load(&robot).unwrap();
    assert!((r.total_mass - 9.3).abs() < 1e-9, "{}", r.total_mass);
    let feet = [("FL", 0.24, 0.19), ("FR", 0.24, -0.19), ("HL", -0.24, 0.19), ("HR", -0.24, -0.19)];
    // With friction solved outside the bias pass (the default: it keeps braces from
    // creeping), these light legs chatter on the ground from step to step and their feet
    // slide: loaded in 0.3 s, the feet's forces summed 31-151 N about the 91 N weight and
    // the feet slid 14-22 mm; loaded in 1 s as here, 85-98 N, and a foot slides 2.1 mm
    // (the scenario allows 2). Solved in it, they stand still.
    let path = stand_scenario(&dir, &robot, 0.25, &feet, 0.005, true, 5.0);
    // Without: the feet's forces summed, step to step, over 50 steps after 4 s (the hand
    // let go at 3 s; measured 85-98 N, asserted to swing by more than 5 N, so that this
    // test says so when a rapier without the chatter makes the setting needless).
    let chattering = Setup::load(&path).unwrap();
    let mut run = Run::new(&chattering, Default::default()).unwrap();
    while run.physics().time < 4.0 {
        run.step();
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for _ in 0..50 {
        run.step();
        let sum: f64 = run.feet().iter().map(|(c, _)| c.force().z).sum();
        (lo, hi) = (lo.min(sum), hi.max(sum));
    }
    println!("friction outside the bias pass: the feet's forces sum to {lo:.1}..{hi:.1} N step to step");
    assert!(hi - lo > 5.0, "no chatter without friction in the bias pass ({lo:.1}..{hi:.1} N): is the setting still needed?");
    let text = std::fs::read_to_string(&path).unwrap().replace("[physics]\nbacklash = false\n", "[physics]\nbacklash = false\nfriction_in_bias_pass = true\n");
    std::fs::write(&path, text).unwrap();
    let setup = Setup::load(&path).unwrap();
    assert!(setup.scenario.physics.friction_in_bias_pass && setup.scenario.bus.in_loop);
    // Measured 1.0 % at the worst foot, 0.00 % in total; asserted at 5 % and 1 %.
    agrees_with_the_model(&setup, 4.0, 0.05, 0.01);
}

/// The generated hexapod with six-joint legs (a wrist of roll, pitch and yaw after the
/// tibia) and, on LF, a gripper: a sliding finger on its last link (a law actuator on
/// the bus), pressing along that link's x.
fn hexapod_with_a_gripper(dir: &Path) -> PathBuf {
    let path = hexapod(dir, &robots::generated::six_joint_leg(), 0.12, &[0.0, -0.4, 1.0, 0.0, -0.6, 0.0]);
    let urdf = std::fs::read_to_string(dir.join("robot.urdf")).unwrap().replacen("</robot>", r#"<link name="LF_finger"><inertial><origin xyz="0 0 0"/><mass value="0.03"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link><joint name="LF_finger" type="prismatic"><parent link="LF_wrist_yaw"/><child link="LF_finger"/><origin xyz="0.1 0 0"/><axis xyz="0 1 0"/><limit lower="0.0" upper="0.03" effort="20" velocity="0.1"/></joint></robot>"#, 1);
    std::fs::write(dir.join("robot.urdf"), urdf).unwrap();
    let shear = Path::new(robots::ROBOTS_DIR).join("scaler/grasp_shear.csv");
    let toml = std::fs::read_to_string(&path).unwrap()
        + "[servo_models.finger]\nlaw = { stiffness = 2000.0, damping = 20.0, torque_limit = 20.0 }\n\n[joints.LF_finger]\nservo = \"finger\"\nids = [200]\ntorque_limit = 20.0\nlimits = [0.0, 0.03]\n\n"
        + &format!("[[grippers]]\nleg = \"LF\"\nfinger = \"LF_finger\"\nclosed = 0.0\nopen = 0.03\nshear_data = {:?}\napproach = [1.0, 0.0, 0.0]\nacross = [0.0, 1.0, 0.0]\n", shear.display().to_string())
        + "\n[[ft_sensors]]\nname = \"LF_wrist\"\nlink = \"LF_wrist_yaw\"\n";
    std::fs::write(&path, toml).unwrap();
    path
}

#[test]
fn a_generated_hexapod_braces_with_one_gripper_grasping_a_hold() {
    // Any robot's gripper: the generated hexapod braces between SiLVIA's walls through
    // the buses, its LF gripper squared on a hold where SiLVIA's LF foot stands and
    // grasping it; the grasp's force is what LF's six servos hold (statics, eq 4.3).
    // Measured: grasped at 0.301 s, no failure; pressing 91 N, the grasp's force and the
    // servos' 0.45 % apart (asserted 5 %); its wrist sensor's reading, turned into the
    // world as the climb controller's admittance does, equal to the grasp's force to the
    // printed digits (asserted 2 %); 5.5 s of the suite.
    let dir = common::scratch("hexapod-gripper");
    let robot = hexapod_with_a_gripper(&dir);
    let base = std::fs::read_to_string(common::root().join("worlds/worlds/parallel_walls.toml")).unwrap();
    let world = dir.join("walls.toml");
    std::fs::write(&world, base + "\n[[holds]]\nname = \"h\"\nwall = \"left\"\nu = 0.28\nv = 0.68\nsize = [0.08, 0.08, 0.03]\nmu = 0.9\n").unwrap();
    let feet = [("LF", "left", 0.28, -0.12), ("LM", "left", 0.0, -0.12), ("LR", "left", -0.28, -0.12), ("RF", "right", 0.28, -0.12), ("RM", "right", 0.0, -0.12), ("RR", "right", -0.28, -0.12)];
    let path = brace_scenario(&dir, &robot, &world, &feet, 0.8, 0.02, true, 2.0);
    let text = std::fs::read_to_string(&path).unwrap().replacen("LF = { wall = \"left\", x = 0.28, z = -0.12 }", "LF = { hold = \"h\" }", 1);
    assert!(text.contains("LF = { hold = \"h\" }"), "{text}");
    std::fs::write(&path, &text).unwrap();
    let setup = Setup::load(&path).unwrap();
    let r = &setup.robot;
    assert_eq!((r.grippers.len(), r.legs[0].joints.len()), (1, 6));
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 2.0 && !run.monitor().must_stop() {
        run.step();
    }
    let events = run.grasping().events.clone();
    println!("{events:?}\n{:?}", run.monitor().failures);
    assert!(matches!(&events[..], [e] if e.gripper == "LF" && matches!(e.kind, sim::grasp::GraspEventKind::Grasped { .. })), "{events:?}");
    assert!(run.monitor().failures.is_empty(), "{:?}", run.monitor().failures);
    let lf = 0;
    let f = run.grasping().force(0, run.physics()).unwrap();
    let body = run.physics().body_pose();
    let leg = &r.legs[lf];
    let q: Vec<f64> = leg.joints.iter().map(|&j| run.servos()[j].position).collect();
    let toward = body.rotation.inverse() * nalgebra::Vector3::y();
    let jac = leg.kinematics.contact_jacobian(&q, &toward);
    let g_body = body.rotation.inverse() * nalgebra::Vector3::new(0.0, 0.0, -setup.scenario.physics.gravity);
    let tau_g = leg.kinematics.gravity_torque(&q, &g_body);
    let tau = nalgebra::DVector::from_iterator(q.len(), leg.joints.iter().zip(tau_g.iter()).map(|(&j, tg)| -run.servos()[j].torque() - tg));
    let f_servos = body.rotation * robots::force_from_torques(&jac, &tau).unwrap();
    let off = (f - f_servos).norm() / f.norm();
    println!("grasp {f:.3?} N, from LF's servos {f_servos:.3?} N: {:.2} % apart", off * 100.0);
    assert!(f.y < -5.0 && off < 0.05, "grasp {f:?} vs servos {f_servos:?}");
    // The controller's view of the grasp (the admittance's, eq 3.1): the wrist sensor's
    // reading turned into the world by the IMU and LF's joint angles, less what the
    // sensor carries, is the grasp's force.
    let mut adm = planners::control::admittance::Admittance::new(r, 1000.0, 0.01);
    let present: Vec<Option<f64>> = run.servos().iter().map(|s| Some(s.position)).collect();
    let forces: Vec<[f64; 3]> = run.readings().force_torque.iter().map(|w| w.force).collect();
    adm.sense(r, &run.readings().imu, &present, &forces, setup.scenario.physics.gravity);
    let sensed = adm.measured[lf].unwrap();
    println!("the wrist sensor's reading as the controller turns it: {sensed:.3?} N");
    assert!((sensed - f).norm() < 0.02 * f.norm(), "sensed {sensed:?} vs grasp {f:?}");
}

#[test]
fn a_generated_hexapod_with_four_joint_legs_goes_from_the_ground_onto_the_walls() {
    // SiLVIA's transition (worlds/scenarios/transition_walls.toml: the transition plan,
    // its group gait through the buses) with the 4-joint legs, run to the end of the
    // transition: the planner, its torque maps and the gait's inverse kinematics are all
    // numerical here.
    let setup = Setup::load(four_joint_scenario("hexapod4-transition", "transition_walls.toml", &[])).unwrap();
    let sim::tasks::TaskPlan::Climb(climb) = &setup.task else { panic!("a climb") };
    let t = climb.transition.as_ref().expect("a transition");
    let rounds = t.plan.rounds.len() - 1;
    // Every foot from the ground to its wall, at least three feet down at every lift.
    for f in 0..6 {
        assert!(t.plan.region_name(0, f).starts_with("ground") && !t.plan.region_name(rounds, f).starts_with("ground"), "{}", t.plan.groups());
    }
    assert!(t.plan.rounds.iter().all(|r| r.lifted.iter().filter(|l| **l).count() <= 3));
    // Run to the end of the transition (and its ramp into the climb).
    let end = setup.scenario.settle_time() + sim::tasks::climb::HOLD_BEFORE + t.schedule.duration + climb.gait.push;
    let r = sim::run(&setup, &sim::RunOptions { duration: Some(end), trace_rate: 0.0, ..Default::default() }).unwrap();
    let c = r.climb.clone().unwrap();
    println!("4-joint hexapod transition {} ({}): body {:.3} m at {end:.1} s, slip {:.2} mm, forces median {:.1} %; {:?}", t.plan.sequence(), t.plan.groups(), r.body_end.position[2], c.max_slip * 1e3, c.force_error_median * 100.0, r.outcome.failures.iter().map(|f| &f.detail).collect::<Vec<_>>());
    // Only the climb it did not get to is short.
    assert!(r.outcome.failures.iter().all(|f| f.kind == sim::metrics::FailureKind::ClimbShort), "{}", r.outcome.reason);
    // On the walls at the goal's height (0.35 m), the feet held, the forces as planned
    // (measured: 0.351 m, 1.63 mm, 1.8 % median; sequence 0-3-3 as SiLVIA's).
    assert!((r.body_end.position[2] - 0.35).abs() < 0.02, "body at {:.3} m", r.body_end.position[2]);
    assert!(c.max_slip <= 0.002, "slip {:.2} mm", c.max_slip * 1e3);
    assert!(c.force_error_median <= 0.1, "forces {:.1} % off", c.force_error_median * 100.0);
}

#[test]
fn a_generated_hexapod_with_four_joint_legs_plans_around_frictionless_patches_with_the_coupled_planner() {
    // SiLVIA's coupled climb (worlds/scenarios/climb_patches.toml: P1 with every lift
    // instant's statics, the force planner as P2) with the 4-joint legs: the torque maps,
    // the limbs' boxes and the schedule's inverse kinematics are numerical. Planned only.
    // Two rounds (the second's footholds at the patches' rows), to keep the test lean.
    let setup = Setup::load(four_joint_scenario("hexapod4-coupled", "climb_patches.toml", &[("rounds = 4", "rounds = 2"), ("height = 0.45", "height = 0.25")])).unwrap();
    let sim::tasks::TaskPlan::Climb(climb) = &setup.task else { panic!("a climb") };
    let report = climb.coupled.as_ref().expect("the coupled planner made the postures");
    println!("4-joint hexapod: {}; climbs {:.3} m", report.line(), climb.plan.climb());
    // Every foothold of every round off the patches, every instant with a force plan
    // (the schedule exists), and a climb of most of the goal.
    let mu = common::footing_mu(&setup.world, &climb.plan);
    assert!(mu.iter().flatten().all(|m| *m > 0.0), "a foothold on a patch: {mu:?}");
    assert_eq!(climb.schedule.instants.len(), 2 * 12);
    assert!(report.binaries > 0, "{report:?}");
    assert!(climb.plan.climb() > 0.15, "{}", climb.plan.climb());
}

#[test]
fn envelope_data_of_a_generated_hexapod_holds_its_statics() {
    // Algorithm 1 (section 5.2.2) about the 4-joint hexapod's start between the patched
    // walls: its own nominal arms, workspace and weight. Every feasible problem's point
    // balances the weight and the moments; over a few problems of slick terrains (μ in
    // [0.05, 0.5]) both labels occur.
    let base = sim::Loaded::load(four_joint_scenario("hexapod4-envelope", "climb_patches.toml", &[])).unwrap();
    let slick = planners::coupled::learning::family::FamilySettings { mu: [0.05, 0.5], ..Default::default() };
    let (family, heuristic) = sim::envelope_data::family_of(&base, None, 2, slick).unwrap();
    assert_eq!((family.down, heuristic.len()), (5, 6));
    let weight = family.base.body.rotation.inverse() * nalgebra::Vector3::new(0.0, 0.0, family.base.weight);
    let mut labels = std::collections::BTreeSet::new();
    for index in 0..10 {
        let s = family.solve(7, index).unwrap();
        if s.label == planners::coupled::learning::Label::Feasible {
            let v = |p: &[f64; 6], k: usize| nalgebra::Vector3::new(p[k], p[k + 1], p[k + 2]);
            let total: nalgebra::Vector3<f64> = s.points.iter().map(|p| v(p, 3)).sum();
            let moment: nalgebra::Vector3<f64> = s.points.iter().map(|p| v(p, 0).cross(&v(p, 3))).sum();
            assert!((total - weight).norm() < 1e-5 * family.base.weight && moment.norm() < 1e-4, "problem {index}: forces {total:?}, moments {moment:?}");
        }
        labels.insert(format!("{:?}", s.label));
    }
    println!("4-joint hexapod: labels {labels:?}");
    assert!(labels.contains("Feasible") && labels.contains("Infeasible"), "{labels:?}");
}

#[test]
fn a_generated_hexapod_plans_its_way_from_the_ground_onto_the_walls() {
    // ground_to_wall.toml's goal posture, ground regions and ground-to-wall swings with the
    // 4-joint legs (the decoupled posture planner: the learned envelope is SiLVIA's): every
    // foot starts on the ground and ends on its wall, and every swing of the schedule
    // passes the legs' own inverse kinematics with their joint limits.
    let coupled = "[task.coupled]\nenvelope = \"../envelopes/ground_wall.toml\"\ngap = 0.01\nmax_nodes = 60\n";
    let loaded = sim::Loaded::load(four_joint_scenario("hexapod4-ground-wall", "ground_to_wall.toml", &[(coupled, "")])).unwrap();
    let worlds::Task::Climb(task) = loaded.scenario.task.clone() else { panic!("a climb") };
    let stance = sim::stance::plan_stance(&loaded.robot, &loaded.world, &loaded.scenario, &[]).unwrap();
    let plan = sim::tasks::climb::plan_climb(&loaded.robot, &loaded.world, &loaded.scenario, &task, &stance, &[]).unwrap();
    let p = &plan.plan;
    let up = |round: &planners::posture::PlannedRound| round.regions.iter().map(|&r| p.region_data[r].faces_up()).collect::<Vec<_>>();
    println!("4-joint hexapod, ground to wall: {} rounds, climbs {:.3} m; regions {:?}", p.rounds.len() - 1, p.climb(), plan.regions_used(loaded.robot.legs.len(), &p.legs));
    assert!(up(&p.rounds[0]).iter().all(|&u| u), "starts on the ground");
    assert!(up(p.rounds.last().unwrap()).iter().all(|&u| !u), "ends on the walls");
    assert!(p.climb() > 0.1, "{}", p.climb());
    assert!(plan.schedule.instants.len() >= 2 * 6 * (p.rounds.len() - 1), "every instant has forces");
}
