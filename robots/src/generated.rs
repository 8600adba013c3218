//! Robots built from a few numbers: a body and legs of any serial chain of revolute and
//! sliding joints, written as a URDF and a robot.toml chimney loads as any other. The
//! regression tests exercise "any robot" on these (tests/suite/any_robot.rs), and the
//! physics benchmark measures how the step's cost grows with the joints (issue #19).
//! A user can also try a design on paper (SiLVIA with a tarsus, say) before drawing it.

use std::fmt::Write;
use std::path::{Path, PathBuf};

/// One joint of a generated leg: its name (each leg's is `<leg>_<name>`), axis, offset
/// along the previous link's x, m, limits (rad or m), the child link's mass (kg) and its
/// centre along x (m).
#[derive(Debug, Clone, PartialEq)]
pub struct LegJoint {
    pub name: &'static str,
    /// A prismatic joint sliding along `axis` (m), driven by a law actuator of 20 kN/m;
    /// else revolute, driven by the robot's [`Servos`].
    pub slide: bool,
    pub axis: [f64; 3],
    pub offset: f64,
    pub limits: [f64; 2],
    pub mass: f64,
    pub com: f64,
}

/// The servos of a generated robot's revolute joints: a pair of one Dynamixel model a
/// joint, at a P gain, with the joint's torque limit (N·m).
#[derive(Debug, Clone, PartialEq)]
pub struct Servos {
    pub model: &'static str,
    /// Its `[servo_models]` entry.
    pub spec: &'static str,
    pub p_gain: u16,
    pub torque_limit: f64,
}

/// A pair of MX-106 at P gain 850, 25 N·m a joint: SiLVIA's.
pub const MX106: Servos = Servos { model: "MX-106", spec: "model_number = 321\nfirmware = \"2.0\"\nstall_torque = 12.5\nno_load_speed = 4.712\n", p_gain: 850, torque_limit: 25.0 };

/// SiLVIA's hips: name, x, y (m) and yaw (degrees) on the body.
pub const SILVIA_HIPS: [(&str, f64, f64, f64); 6] = [("LF", 0.19, 0.11, 60.0), ("LM", 0.0, 0.16, 90.0), ("LR", -0.19, 0.11, 120.0), ("RF", 0.19, -0.11, -60.0), ("RM", 0.0, -0.16, -90.0), ("RR", -0.19, -0.11, -120.0)];

/// SiLVIA's leg with its tibia split in two: coxa yaw, then three pitch joints (femur,
/// tibia, tarsus) to the same reach, 0.057 + 0.195 + 0.2 + 0.175 m (the foot 0.175 m
/// beyond the tarsus).
pub fn four_joint_leg() -> Vec<LegJoint> {
    vec![
        LegJoint { name: "coxa", slide: false, axis: [0.0, 0.0, 1.0], offset: 0.0, limits: [-1.05, 1.05], mass: 0.4, com: 0.0285 },
        LegJoint { name: "femur", slide: false, axis: [0.0, 1.0, 0.0], offset: 0.057, limits: [-1.6, 1.6], mass: 0.45, com: 0.117 },
        LegJoint { name: "tibia", slide: false, axis: [0.0, 1.0, 0.0], offset: 0.195, limits: [-0.5, 2.7], mass: 0.15, com: 0.1 },
        LegJoint { name: "tarsus", slide: false, axis: [0.0, 1.0, 0.0], offset: 0.2, limits: [-1.5, 1.5], mass: 0.1, com: 0.0875 },
    ]
}

/// SiLVIA's coxa, femur and tibia (the foot 0.2 m beyond the tibia's joint) then a wrist
/// of roll, pitch and yaw at the tibia's end: six joints, the foot 0.12 m beyond the
/// last; a gripper limb's shape.
pub fn six_joint_leg() -> Vec<LegJoint> {
    let mut joints = four_joint_leg();
    joints.truncate(3);
    joints[2].offset = 0.195;
    joints.push(LegJoint { name: "wrist_roll", slide: false, axis: [1.0, 0.0, 0.0], offset: 0.2, limits: [-1.5, 1.5], mass: 0.05, com: 0.0 });
    joints.push(LegJoint { name: "wrist_pitch", slide: false, axis: [0.0, 1.0, 0.0], offset: 0.0, limits: [-1.5, 1.5], mass: 0.05, com: 0.0 });
    joints.push(LegJoint { name: "wrist_yaw", slide: false, axis: [0.0, 0.0, 1.0], offset: 0.0, limits: [-1.5, 1.5], mass: 0.1, com: 0.05 });
    joints
}

/// A hexapod shaped as SiLVIA (body 3.7 kg, [`SILVIA_HIPS`]), its legs the chain
/// `joints`, the foot sphere (radius 15 mm) `foot` beyond the last joint, each joint a
/// pair of MX-106 at P gain 850. Writes `robot.toml` and `robot.urdf` into `dir` and
/// returns the robot.toml's path.
pub fn hexapod(dir: &Path, joints: &[LegJoint], foot: f64, reference: &[f64]) -> std::io::Result<PathBuf> {
    legged(dir, "generated hexapod", 3.7, 0.0, &SILVIA_HIPS, joints, foot, reference, &MX106)
}

/// A robot of `legs` (name, hip x, y, yaw in degrees), each the chain `joints` with its
/// foot `foot` beyond the last and `reference` its posture (one value a joint), a body
/// of `body` kg (SiLVIA's inertia scaled) carrying a `payload` kg box fixed on top (none
/// if 0), revolute joints driven by `servos`, each on two bus IDs. Links are rods 5 cm
/// thick. Writes `robot.toml` and `robot.urdf` into `dir` and returns the robot.toml's
/// path.
#[allow(clippy::too_many_arguments)]
pub fn legged(dir: &Path, name: &str, body: f64, payload: f64, legs: &[(&str, f64, f64, f64)], joints: &[LegJoint], foot: f64, reference: &[f64], servos: &Servos) -> std::io::Result<PathBuf> {
    let inertia = |m: f64, l: f64| {
        // A rod of length l along x, 5 cm thick.
        let (a, b) = (m * (0.05f64.powi(2)) / 6.0, m * (l * l + 0.05f64.powi(2)) / 12.0);
        format!(r#"<inertia ixx="{a:.6e}" ixy="0" ixz="0" iyy="{b:.6e}" iyz="0" izz="{b:.6e}"/>"#)
    };
    let scale = body / 3.7;
    // Writing into a String cannot fail.
    let mut urdf = format!(r#"<?xml version="1.0"?><robot name="generated"><link name="body"><inertial><origin xyz="0 0 0"/><mass value="{body}"/><inertia ixx="{:.6e}" ixy="0" ixz="0" iyy="{:.6e}" iyz="0" izz="{:.6e}"/></inertial><collision><geometry><cylinder radius="0.2" length="0.08"/></geometry></collision></link>"#, 0.0389733 * scale, 0.0389733 * scale, 0.074 * scale);
    if payload > 0.0 {
        // A 20 × 20 × 10 cm box on the body's top.
        let (a, c) = (payload * (0.04 + 0.01) / 12.0, payload * 0.08 / 12.0);
        let _ = write!(urdf, r#"<link name="payload"><inertial><origin xyz="0 0 0"/><mass value="{payload}"/><inertia ixx="{a:.6e}" ixy="0" ixz="0" iyy="{a:.6e}" iyz="0" izz="{c:.6e}"/></inertial></link><joint name="payload" type="fixed"><parent link="body"/><child link="payload"/><origin xyz="0 0 0.09"/></joint>"#);
    }
    let mut toml = format!("name = \"{name}\"\nurdf = \"robot.urdf\"\nbody_link = \"body\"\n\n[servo_models.{}]\n{}\n[servo_models.slide]\nlaw = {{ stiffness = 20000.0, damping = 50.0, torque_limit = 300.0 }}\n\n", servos.model, servos.spec);
    let mut servo_toml = String::new();
    let mut id = 1;
    for &(leg, x, y, yaw) in legs {
        let mut parent = "body".to_string();
        let names: Vec<String> = joints.iter().map(|j| format!("{leg}_{}", j.name)).collect();
        for (k, j) in joints.iter().enumerate() {
            let child = names[k].clone();
            let length = joints.get(k + 1).map_or(foot, |n| n.offset);
            let foot_xml = if k + 1 == joints.len() {
                format!(r#"<collision name="{leg}_foot"><origin xyz="{foot} 0 0"/><geometry><sphere radius="0.015"/></geometry></collision>"#)
            } else {
                String::new()
            };
            let _ = write!(urdf, r#"<link name="{child}"><inertial><origin xyz="{} 0 0"/><mass value="{}"/>{}</inertial>{foot_xml}</link>"#, j.com, j.mass, inertia(j.mass, length));
            let origin = if k == 0 { format!(r#"xyz="{x} {y} 0" rpy="0 0 {}""#, f64::to_radians(yaw)) } else { format!(r#"xyz="{} 0 0""#, j.offset) };
            let _ = write!(
                urdf,
                r#"<joint name="{child}" type="{}"><parent link="{parent}"/><child link="{child}"/><origin {origin}/><axis xyz="{} {} {}"/><limit lower="{}" upper="{}" effort="25" velocity="4.7"/></joint>"#,
                if j.slide { "prismatic" } else { "revolute" },
                j.axis[0],
                j.axis[1],
                j.axis[2],
                j.limits[0],
                j.limits[1]
            );
            if j.slide {
                let _ = write!(servo_toml, "[joints.{child}]\nservo = \"slide\"\nids = [{id}]\ntorque_limit = 300.0\nlimits = [{}, {}]\n\n", j.limits[0], j.limits[1]);
            } else {
                let _ = write!(servo_toml, "[joints.{child}]\nservo = \"{}\"\nids = [{}, {}]\np_gain = {}\ntorque_limit = {}\nlimits = [{}, {}]\n\n", servos.model, id, id + 1, servos.p_gain, servos.torque_limit, j.limits[0], j.limits[1]);
            }
            id += 2;
            parent = child;
        }
        let _ = write!(toml, "[[legs]]\nname = \"{leg}\"\njoints = {names:?}\nfoot = \"{leg}_foot\"\nfoot_link = \"{parent}\"\nreference = {reference:?}\n\n");
    }
    urdf += "</robot>";
    toml += &servo_toml;
    std::fs::write(dir.join("robot.urdf"), urdf)?;
    let path = dir.join("robot.toml");
    std::fs::write(&path, toml)?;
    Ok(path)
}
