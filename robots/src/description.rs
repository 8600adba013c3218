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
    /// What to do with a link whose inertia is not physical (not positive definite, or
    /// breaking the triangle inequality, as some public URDFs have): refuse the robot
    /// (the default), or `repair` it: a solid box of the link's collision bounds, or,
    /// with no collision shapes, its principal moments raised to meet the inequality.
    /// `RobotModel::repaired_inertias` lists what was replaced.
    #[serde(default)]
    pub invalid_inertia: InvalidInertia,
    /// The body's own joints (SCALER's, section 3.1: "the SCALER robot body also has 1
    /// degree of freedom"): actuated joints between the body link and some legs, each
    /// held by its servo at `angle`. Those legs' kinematics start beyond them, at that
    /// angle (the planners take the body joints as rigid there: their compliance is not
    /// in the model); `<mimic>` joints of a body joint move with it.
    #[serde(default)]
    pub body_joints: Vec<BodyJointSpec>,
    /// Six-axis force/torque sensors (SCALER's wrists, section 3.1): each measures the
    /// wrench on a link and everything beyond it.
    #[serde(default)]
    pub ft_sensors: Vec<FtSensorSpec>,
    /// Limbs that end in a gripper (section 3.4).
    #[serde(default)]
    pub grippers: Vec<crate::gripper::GripperSpec>,
    /// Which of the robot's collision shapes touch the world in the simulator: `all`
    /// (the default), or `feet` only, where the URDF's other shapes are stand-ins that
    /// must not (a mesh's bounding box around a leg that would hit a wall before its foot).
    #[serde(default)]
    pub world_contact: WorldContact,
}

/// One of the body's own joints (robot.toml `body_joints`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyJointSpec {
    /// The URDF joint (with a servo in `[joints]`).
    pub joint: String,
    /// Where its servo holds it, rad (or m); 0 if absent.
    #[serde(default)]
    pub angle: f64,
}

/// One force/torque sensor (robot.toml `ft_sensors`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FtSensorSpec {
    pub name: String,
    /// The URDF link on the sensor's tool side: the sensor carries it and what hangs
    /// from it.
    pub link: String,
    /// The sensor's origin in that link's frame, m (its axes are the link's); the
    /// link's origin if absent.
    pub origin: Option<[f64; 3]>,
}

/// robot.toml `world_contact`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WorldContact {
    #[default]
    All,
    Feet,
}

/// robot.toml `invalid_inertia`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InvalidInertia {
    #[default]
    Refuse,
    Repair,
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

/// Electrical and mechanical facts of one servo model: a Dynamixel (its model number,
/// firmware, stall torque and no-load speed), or an actuator that is not one (a hobby
/// servo, a quasi-direct drive), described by its law alone.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoModelSpec {
    /// Dynamixel model number (control table address 0).
    pub model_number: Option<u16>,
    /// Firmware protocol version, e.g. "2.0".
    pub firmware: Option<String>,
    /// Stall torque of one servo at the supply voltage used, N·m.
    pub stall_torque: Option<f64>,
    /// No-load speed, rad/s.
    pub no_load_speed: Option<f64>,
    /// Stall current at the same voltage, A (Present Current follows torque linearly).
    #[serde(default = "default_stall_current")]
    pub stall_current: f64,
    /// An actuator that is not a Dynamixel: its joint law.
    pub law: Option<LawSpec>,
}

/// The law of an actuator that is not a Dynamixel, for the whole joint:
/// `τ = clamp(stiffness·(goal − q) − damping·q̇, ±torque_limit)`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawSpec {
    /// N·m/rad (N/m for a prismatic joint).
    pub stiffness: f64,
    /// N·m·s/rad.
    pub damping: f64,
    /// N·m.
    pub torque_limit: f64,
    /// For a sliding joint: its length per Goal/Present Position tick on the bus (its law
    /// bridge's unit), m. Default [`DEFAULT_SLIDE_TICK`], or longer where the joint's
    /// limits need it to fit the 4096 ticks (2048 at zero). A turning joint's bridge
    /// counts 4096 ticks a turn, as a Dynamixel does.
    pub tick: Option<f64>,
}

/// A sliding joint's length per position tick on its law bridge when robot.toml gives
/// none: 20 µm, so the 4096 ticks span ±41 mm about the joint's zero.
pub const DEFAULT_SLIDE_TICK: f64 = 2e-5;

fn default_stall_current() -> f64 {
    5.2
}

/// One leg (a limb ending in a foot): its actuated joints from the body out, and its foot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegSpec {
    pub name: String,
    /// The URDF joints that move the leg, from the body to the foot: every revolute,
    /// continuous or prismatic joint of the chain, in order, but the `<mimic>` ones
    /// (they follow their masters). Fixed joints on the way are merged.
    pub joints: Vec<String>,
    /// Name of the foot: the name of the sphere `<collision>` on `foot_link` (or, none
    /// having it, the link's only sphere), or of the sphere chimney adds there at
    /// `foot_point` when the URDF has none.
    pub foot: String,
    /// URDF link that carries the foot sphere: the end of the chain from the body.
    pub foot_link: String,
    /// Centre of the foot sphere in `foot_link`'s frame, m, with `foot_radius` (m): for a
    /// URDF whose foot is not a sphere collision.
    pub foot_point: Option<[f64; 3]>,
    pub foot_radius: Option<f64>,
    /// Joint angles of the leg when it has no foothold (folded clear of the walls), rad;
    /// zeros if absent.
    pub rest: Option<Vec<f64>>,
    /// The posture whose branch numerical inverse kinematics keeps (knee up or down),
    /// rad; `rest` if absent. Unused where the leg has SiLVIA's closed form.
    pub reference: Option<Vec<f64>>,
    /// Loop closures inside the leg (a 5-bar linkage): the URDF is a tree, these close it.
    #[serde(default)]
    pub loops: Vec<LoopSpec>,
    /// The leg's passive joints: revolute joints of its loops that no servo drives (the
    /// closures fix them). With loops, `joints` lists the actuated joints of the chains
    /// to the foot and to each closure, in that order.
    #[serde(default)]
    pub passive: Vec<String>,
}

/// One loop closure: a point of one link that coincides with a point of another.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopSpec {
    /// The two URDF links that meet.
    pub links: [String; 2],
    /// The point on each, in its link's frame, m; both links' origins if absent.
    pub points: Option<[[f64; 3]; 2]>,
    /// For a planar loop (a 5-bar), the axis its joints turn about, in the first link's
    /// frame: the simulator then holds the points together in the plane only (the
    /// out-of-plane direction is held by the linkage itself, and a constraint there
    /// would be redundant). Absent: the points are held together in all directions.
    pub axis: Option<[f64; 3]>,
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
    /// Position P Gain register value (control table address 84); Dynamixels only.
    pub p_gain: Option<u16>,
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
