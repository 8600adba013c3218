//! The serde form of `robot.toml`: what the URDF cannot say about a robot.

use serde::Deserialize;
use std::collections::BTreeMap;

/// The whole `robot.toml`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotDescription {
    /// Human name of the robot.
    pub name: String,
    /// URDF file, relative to the `robot.toml`.
    pub urdf: String,
    /// The URDF link that is the body (the multibody root).
    pub body_link: String,
    /// Servo models by name, e.g. `MX-106`.
    pub servo_models: BTreeMap<String, ServoModelSpec>,
    /// Legs in order; their names label feet in results.
    pub legs: Vec<LegSpec>,
    /// One entry per actuated URDF joint.
    pub joints: BTreeMap<String, JointSpec>,
    /// The Dynamixel buses (RS-485 chains) the servos hang on.
    #[serde(default)]
    pub buses: Vec<BusSpec>,
    /// Link flexures: the structure's compliance (section 4.3; none = rigid links).
    #[serde(default)]
    pub structure: Vec<StructureSpec>,
}

/// One link's flexure: a passive spring where the link bends (see `robots::Flexure`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureSpec {
    /// The URDF link, one of a leg's.
    pub link: String,
    /// Where it bends, in the link's frame, m.
    pub at: [f64; 3],
    /// The axis it bends about, in the link's frame (any length but zero).
    pub axis: [f64; 3],
    /// Bending stiffness, N·m/rad.
    pub stiffness: f64,
    /// Damping, N·m·s/rad; default 1 ms × stiffness.
    pub damping: Option<f64>,
}

/// One RS-485 chain.
#[derive(Debug, Clone, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BusSpec {
    pub name: String,
    /// Bits per second.
    pub baud: u32,
    /// Return Delay Time register (2 µs units) the servos are configured with.
    #[serde(default)]
    pub return_delay_time: u8,
}

/// Electrical and mechanical facts of one servo model.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoModelSpec {
    /// Dynamixel model number (control table address 0).
    pub model_number: u16,
    /// Firmware protocol version, e.g. "2.0".
    pub firmware: String,
    /// Stall torque of one servo at the supply voltage used, N·m.
    pub stall_torque: f64,
    /// No-load speed, rad/s.
    pub no_load_speed: f64,
    /// Stall current at the same voltage, A (Present Current follows torque linearly).
    #[serde(default = "default_stall_current")]
    pub stall_current: f64,
}

fn default_stall_current() -> f64 {
    5.2
}

/// One leg: its three joints from body to foot, and its foot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegSpec {
    pub name: String,
    /// Coxa, femur, tibia joint names (URDF joints).
    pub joints: [String; 3],
    /// Name of the foot: the name of the sphere `<collision>` on `foot_link`.
    pub foot: String,
    /// URDF link that carries the foot sphere.
    pub foot_link: String,
    /// Joint angles of the leg when it has no foothold (folded clear of the walls), rad.
    #[serde(default)]
    pub rest: [f64; 3],
}

/// One actuated joint: the servos that drive it and how they are set.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Key into `servo_models`.
    pub servo: String,
    /// Dynamixel bus IDs of the servos that drive this joint together (their torques add).
    pub ids: Vec<u8>,
    /// Name of the bus (`[[buses]]`) the servos are on; the first bus if absent.
    pub bus: Option<String>,
    /// Position P Gain register value (control table address 84).
    pub p_gain: u16,
    /// Torque limit of the joint (all its servos together), N·m.
    pub torque_limit: f64,
    /// Joint limits `[lower, upper]`, rad.
    pub limits: [f64; 2],
    /// Goal PWM register (address 100); 885 = 100 %, the default.
    #[serde(default = "default_goal_pwm")]
    pub goal_pwm: u16,
    /// Gear backlash: the play of the gear train, rad (section 4.3), a dead band of the
    /// position error (`ServoLaw::effective_error`). 0 = none.
    #[serde(default)]
    pub backlash: f64,
}

fn default_goal_pwm() -> u16 {
    crate::servo::GOAL_PWM_FULL
}
