//! A scenario: robot + world + initial stance + task + duration + success criteria,
//! runnable as it is by `chimney run`.

use crate::world::World;
use crate::WorldError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// A robot shipped in `robots/` by name (e.g. `silvia`), or a path to a robot.toml
    /// relative to this file.
    pub robot: String,
    /// Path of the world file, relative to this file.
    pub world: String,
    /// Seed of every random choice in a run (initial jitter).
    #[serde(default)]
    pub seed: u64,
    /// Simulated time, s.
    pub duration: f64,
    pub stance: Stance,
    pub task: Task,
    pub success: SuccessCriteria,
    #[serde(default)]
    pub physics: PhysicsSettings,
    #[serde(default)]
    pub bus: BusConfig,
    /// What goes wrong on purpose (seeded by `seed`): none by default.
    #[serde(default)]
    pub faults: Faults,
    /// How the controllers watch the servos and react to a failed one.
    #[serde(default)]
    pub controller: ControllerSettings,
    /// How grippers grasp holds in the simulator.
    #[serde(default)]
    pub grasping: GraspSettings,
    /// A load the robot carries on its body (none by default).
    #[serde(default)]
    pub payload: Option<PayloadSpec>,
    /// Where the scenario was read from (set on load).
    #[serde(skip)]
    pub path: PathBuf,
}

/// How the simulator's grippers grasp (section 3.4): a gripper whose finger has been
/// closed for `closing_time` grasps the hold whose grasp face its grasp point is within
/// `reach` of; planners keep `caution` standard deviations below the gripper's predicted
/// adhesion.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GraspSettings {
    /// s.
    #[serde(default = "default_closing_time")]
    pub closing_time: f64,
    /// m, between the grasp sphere's surface and the hold's face.
    #[serde(default = "default_reach")]
    pub reach: f64,
    /// `k` of the cautious bound `mean − k σ`.
    #[serde(default = "default_caution")]
    pub caution: f64,
}

impl Default for GraspSettings {
    fn default() -> Self {
        GraspSettings { closing_time: default_closing_time(), reach: default_reach(), caution: default_caution() }
    }
}

fn default_closing_time() -> f64 {
    0.3
}
fn default_reach() -> f64 {
    0.01
}
fn default_caution() -> f64 {
    2.0
}

/// A payload fixed to the robot's body (section 3.1: SCALER climbs carrying 3.4 kg, Fig
/// 3.4a): a solid box of `mass`, kg, its centre at `position` in the body link's frame, m,
/// filling `size`, m.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PayloadSpec {
    pub mass: f64,
    #[serde(default)]
    pub position: [f64; 3],
    #[serde(default = "default_payload_size")]
    pub size: [f64; 3],
}

fn default_payload_size() -> [f64; 3] {
    [0.1; 3]
}

/// Faults injected into a run, all seeded by the scenario's seed.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Faults {
    /// Probability that a packet on a bus (an instruction, or one servo's status) has one
    /// bit flipped: it then fails its CRC.
    #[serde(default)]
    pub packet_corruption: f64,
    /// Probability that a servo's status packet never arrives.
    #[serde(default)]
    pub lost_status: f64,
    /// When the bus faults begin, s of run time.
    #[serde(default)]
    pub start: f64,
    /// Host-time jitter: each bus cycle's host time grows by an exponentially distributed
    /// delay of this mean, s (a scheduler's wake-up latency).
    #[serde(default)]
    pub bus_jitter: f64,
    /// Present Position read with this much Gaussian noise (standard deviation), rad,
    /// before it is quantised to the encoder's ticks (4096 a revolution).
    #[serde(default)]
    pub encoder_noise: f64,
    /// The IMU's orientation: white noise per axis (standard deviation), rad.
    #[serde(default)]
    pub imu_noise: f64,
    /// A constant bias per axis, each drawn from a normal of this standard deviation, rad.
    #[serde(default)]
    pub imu_bias: f64,
    /// Gyro drift: a random walk of the orientation per axis, rad/√s.
    #[serde(default)]
    pub imu_drift: f64,
    /// The IMU reports the orientation this long ago, s.
    #[serde(default)]
    pub imu_latency: f64,
    /// Servos that fail at a time.
    #[serde(default)]
    pub servos: Vec<ServoFault>,
    /// Regions of a wall whose friction drops at a time.
    #[serde(default)]
    pub friction_drops: Vec<FrictionDrop>,
}

/// One servo's failure.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ServoFault {
    /// The joint (its URDF name); with `id`, only that servo of the joint.
    pub joint: String,
    #[serde(default)]
    pub id: Option<u8>,
    pub kind: ServoFaultKind,
    /// When, s of run time.
    pub at: f64,
}

/// How a servo fails.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ServoFaultKind {
    /// Torque Enable goes to 0 (as after a brown-out reset); it keeps answering.
    TorqueOff,
    /// Its data line is cut: it hears nothing and answers nothing, holding its last goal.
    Silent,
    /// The firmware's overload shutdown: Hardware Error Status bit 5, the alert bit in
    /// every status, torque off.
    Overload,
}

/// A region `[u0, u1] × [v0, v1]` of a wall's face (as a friction patch) whose friction
/// drops to `mu` at `at` s.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FrictionDrop {
    pub wall: String,
    pub u: [f64; 2],
    pub v: [f64; 2],
    pub mu: f64,
    pub at: f64,
}

impl Faults {
    /// Whether any bus fault is asked for.
    pub fn on_the_bus(&self) -> bool {
        self.packet_corruption > 0.0 || self.lost_status > 0.0
    }

    /// Whether the IMU is imperfect.
    pub fn on_the_imu(&self) -> bool {
        self.imu_noise > 0.0 || self.imu_bias > 0.0 || self.imu_drift > 0.0 || self.imu_latency > 0.0
    }

    /// Whether anything at all is injected.
    pub fn any(&self) -> bool {
        self.on_the_bus() || self.on_the_imu() || self.bus_jitter > 0.0 || self.encoder_noise > 0.0 || !self.servos.is_empty() || !self.friction_drops.is_empty()
    }
}

/// What the controllers watch for and do when a servo fails.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerSettings {
    /// Every servo's Torque Enable is read once in this many bus cycles (a share each
    /// cycle); 0 = never (a servo's torque going off is then found only if it latches a
    /// hardware error). Default 3: for SiLVIA the extra sync read (6 servos a bus, 0.4 ms)
    /// fits in the 7 ms cycle the bus model already gives, so the rate stays 142.9 Hz.
    #[serde(default = "default_torque_watch")]
    pub torque_watch: u32,
    /// Bus cycles in a row without a status (after the cycle's retries) before a servo is
    /// declared silent. Default 3: with 1 % of packets corrupted a servo goes unread in a
    /// cycle about once in 10^6; three cycles in a row do not happen by chance.
    #[serde(default = "default_silent_after")]
    pub silent_after: u32,
    /// On a servo found at fault: `hold` (the gait stops, every other servo keeps its
    /// goal, and the run goes on to show whether the robot holds) or `stop` (the run
    /// ends there, servos holding).
    #[serde(default)]
    pub on_servo_fault: OnServoFault,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        ControllerSettings { torque_watch: default_torque_watch(), silent_after: default_silent_after(), on_servo_fault: OnServoFault::Hold }
    }
}

fn default_torque_watch() -> u32 {
    3
}

fn default_silent_after() -> u32 {
    3
}

#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum OnServoFault {
    #[default]
    Hold,
    Stop,
}

/// The initial stance: body pose and a foothold for every leg, pushed into the walls.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Stance {
    /// Body (URDF body link frame) position, m.
    pub body_position: [f64; 3],
    #[serde(default)]
    pub body_yaw_deg: f64,
    /// The body's roll and pitch, degrees (about x, then y; a robot on a wall of holds
    /// faces it), applied before the yaw.
    #[serde(default)]
    pub body_roll_pitch_deg: [f64; 2],
    /// Each foot is commanded this far into its wall, m, along the wall normal.
    pub push: f64,
    /// Time over which the push is ramped in while a hand holds the body still, s
    /// (state 1 of section 4.2).
    #[serde(default = "default_push_ramp")]
    pub push_ramp: f64,
    /// Time over which the hand then lets go, s (state 2: the walls take the weight).
    #[serde(default = "default_release")]
    pub release: f64,
    /// Uniform random offset of the initial body position, ±m per axis (from `seed`).
    #[serde(default)]
    pub jitter: f64,
    /// Foothold per leg name.
    pub feet: BTreeMap<String, FootPlacement>,
    /// If present, each foot is commanded the deflection the force planner (section
    /// 5.1.4) plans for this stance, instead of the uniform `push`.
    pub force_plan: Option<ForcePlanSpec>,
}

/// Settings of the force planner for a stance.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ForcePlanSpec {
    /// Friction safety factor S_μ.
    #[serde(default = "default_s_mu")]
    pub s_mu: f64,
    /// Weight w of the total normal force in the objective, 1/N.
    #[serde(default = "default_weight")]
    pub weight: f64,
    /// Solves about the predicted deflected posture after the first (0: the
    /// dissertation's single linearization).
    #[serde(default = "default_relinearizations")]
    pub relinearizations: usize,
    /// Least normal force of every foot in contact, N (0: the dissertation's `nᵀf ≥ 0`).
    /// A climb needs some: a foot planned nearly unloaded slides under the smallest error.
    #[serde(default)]
    pub min_normal_force: f64,
    /// Shear the controller's force tracking may add to a foot's planned force, N, kept
    /// back from every cone: `‖f_t‖ + tracking ≤ (μ/S_μ) nᵀf` (0: the dissertation's).
    /// A foot on a slick patch then presses harder instead of sliding.
    #[serde(default)]
    pub tracking: f64,
}

fn default_relinearizations() -> usize {
    2
}

fn default_s_mu() -> f64 {
    1.8
}
fn default_weight() -> f64 {
    1e-3
}

/// A foothold: on wall `wall`, where the line through the body point `(x, ·, z)` (body
/// frame, yawed with the body) along the body's y axis meets the wall's face; or on the
/// ground (`ground = true`), straight below the body point `(x, y, ·)`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FootPlacement {
    pub wall: Option<String>,
    #[serde(default)]
    pub ground: bool,
    /// A climbing hold (`World::holds` by name): the foot on its grasp face's middle.
    pub hold: Option<String>,
    pub x: Option<f64>,
    pub y: Option<f64>,
    pub z: Option<f64>,
}

/// Where a foothold is, once its placement is checked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Placement<'a> {
    /// On wall `wall` at body-frame `x`, `z`.
    Wall { wall: &'a str, x: f64, z: f64 },
    /// On the ground below body-frame `x`, `y`.
    Ground { x: f64, y: f64 },
    /// On hold `hold`'s grasp face, at its middle.
    Hold { hold: &'a str },
}

impl FootPlacement {
    /// The placement, or what is wrong with it (the field and why).
    pub fn placement(&self) -> Result<Placement<'_>, (&'static str, &'static str)> {
        let finite = |v: f64| v.is_finite();
        if let Some(h) = &self.hold {
            return match (&self.wall, self.ground, self.x, self.y, self.z) {
                (None, false, None, None, None) => Ok(Placement::Hold { hold: h }),
                _ => Err(("hold", "a foothold on a hold names the hold alone (no wall, ground, x, y or z)")),
            };
        }
        let Some(x) = self.x.filter(|x| finite(*x)) else {
            return Err(("x", "missing: a foothold on a wall or the ground is at a finite body-frame x, m"));
        };
        match (&self.wall, self.ground, self.y, self.z) {
            (Some(_), true, _, _) => Err(("ground", "a foothold is on a wall or on the ground, not both")),
            (Some(w), false, None, Some(z)) if finite(z) => Ok(Placement::Wall { wall: w, x, z }),
            (Some(_), false, Some(_), _) => Err(("y", "a wall foothold is at body-frame x and z (the wall gives y)")),
            (Some(_), false, _, _) => Err(("z", "a wall foothold needs a finite x and z, m (body frame)")),
            (None, true, Some(y), None) if finite(y) => Ok(Placement::Ground { x, y }),
            (None, true, _, Some(_)) => Err(("z", "a ground foothold is at body-frame x and y (the ground gives z)")),
            (None, true, _, _) => Err(("y", "a ground foothold needs a finite x and y, m (body frame)")),
            (None, false, _, _) => Err(("wall", "missing: name the wall the foot stands on, or set ground = true, or name a hold")),
        }
    }
}

#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Task {
    /// Stay braced for the whole duration.
    Hold,
    /// Climb (section 5.1): plan postures toward a goal, plan the forces of every
    /// critical instant, and execute the one-leg gait in the loop.
    Climb(ClimbTask),
}

/// What a climb must do and how it is planned.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ClimbTask {
    /// Goal body pose relative to the start: this much higher, m ...
    #[serde(default)]
    pub height: f64,
    /// ... and shifted this much along x, m, and turned to this yaw, deg.
    #[serde(default)]
    pub goal_x: f64,
    #[serde(default)]
    pub goal_yaw_deg: f64,
    /// Or the posture the climb ends in (instead of `height`, `goal_x`, `goal_yaw_deg`):
    /// body position, m, and a foothold per leg as `[stance.feet]` gives them; each foot's
    /// workspace ball is then about its goal foothold (a climb from the ground onto the
    /// walls, section 5.2.4.3).
    pub goal: Option<TransitionGoal>,
    /// Success: the body rose at least this much, m.
    pub min_climb: f64,
    /// Success: the body went at least this far across, m: its horizontal travel along
    /// the goal's horizontal direction (a walk, section 5.2.4.1; default 0).
    #[serde(default)]
    pub min_advance: f64,
    /// The order the legs move in each round (default LF, RM, LR, RF, LM, RR).
    #[serde(default = "default_order")]
    pub order: Vec<String>,
    /// Success: median relative error of simulated against planned foot forces at the
    /// critical instants at most this.
    #[serde(default = "default_force_error")]
    pub max_force_error: f64,
    /// Posture planner settings (`planners::posture::PostureSettings`: rounds, step
    /// bounds, workspace_radius, weights, margin, gap, max_nodes, formulation).
    #[serde(default)]
    pub posture: toml::Table,
    /// Gait settings (`planners::control::gait::GaitSettings`: unload, lift, swing,
    /// place, push in s; lift_height in m; imu_kp, imu_ki).
    #[serde(default)]
    pub gait: toml::Table,
    /// A transition first (section 5.3): from the stance (on the ground) to `goal` (on
    /// the walls), where the climb then starts.
    pub transition: Option<TransitionTask>,
    /// The coupled position-force planner (section 5.2) instead of the decoupled posture
    /// planner, when present (`planners::coupled::CoupledSettings`: s_mu, min_normal,
    /// max_normal, max_shear, w_force, projection, gap, max_nodes; and `envelope`, a file
    /// of McCormick boxes relative to the scenario, else the heuristic boxes).
    pub coupled: Option<toml::Table>,
}

/// The ground-to-wall transition before a climb (section 5.3).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransitionTask {
    /// The posture it ends in: body position, m, and a foothold per leg (as the stance's).
    pub goal: TransitionGoal,
    /// A contact sequence by hand: per round, the legs that lift, each `LEG` or
    /// `LEG:surface` (the surface it lands on, e.g. `LF:brick-front/top`, `RM:right`);
    /// absent: the planner chooses.
    pub sequence: Option<Vec<Vec<String>>>,
    /// The friction the planner assumes on every surface instead of the world's own
    /// (the hardware planner of Fig 5.15 did not know the bricks were slick).
    pub assumed_mu: Option<f64>,
    /// The planner's settings (`planners::transition::TransitionSettings`: rounds, s_mu,
    /// s_tau, body_step, foot_step, workspace_radius, leg_workspace, max_force, weights,
    /// margin, gap, max_nodes).
    #[serde(default)]
    pub plan: toml::Table,
}

/// Where a transition (or a climb given its goal posture) ends.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransitionGoal {
    pub body_position: [f64; 3],
    pub feet: BTreeMap<String, FootPlacement>,
}

fn default_order() -> Vec<String> {
    ["LF", "RM", "LR", "RF", "LM", "RR"].map(String::from).to_vec()
}
fn default_force_error() -> f64 {
    0.25
}

/// What must hold for a run to succeed. Measured after the stance is loaded (push and
/// gravity ramps done).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SuccessCriteria {
    /// Largest mean body speed over the hold (creep), m/s.
    pub max_creep_speed: f64,
    /// Largest distance any foot may slide along its wall, m.
    pub max_slip: f64,
    /// The body below this height is a fall, m.
    pub min_body_height: f64,
    /// Largest |τ|/τ_max any joint may reach (1.0 = saturating is allowed).
    #[serde(default = "one")]
    pub max_torque_ratio: f64,
}

/// The Dynamixel buses in the loop.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BusConfig {
    /// Controllers reach the servos only through the emulated buses (true), or set the
    /// joint goals directly (false: for comparison).
    #[serde(default = "default_true")]
    pub in_loop: bool,
    /// Time the controller's computer spends per cycle beyond the wire, s.
    #[serde(default = "default_host_overhead")]
    pub host_overhead: f64,
    /// Answer CRC errors and unknown instructions with an error status (the firmware is silent).
    #[serde(default)]
    pub answer_errors: bool,
    /// How long the controller waits for a read's statuses before it gives up on the
    /// missing ones, s (from the request; `chimney control`'s client waits as long). A
    /// read that gets fewer frames than it asked for (a status lost, or so corrupted
    /// that it does not parse as a frame) takes this long on the wire.
    #[serde(default = "default_read_timeout")]
    pub read_timeout: f64,
}

impl Default for BusConfig {
    fn default() -> Self {
        BusConfig { in_loop: true, host_overhead: default_host_overhead(), answer_errors: false, read_timeout: default_read_timeout() }
    }
}

fn default_read_timeout() -> f64 {
    0.02
}

fn default_true() -> bool {
    true
}
fn default_host_overhead() -> f64 {
    0.002
}

/// Simulator settings; the defaults are the ones rapier-notes.md found to hold a braced
/// robot without creep.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSettings {
    /// Time step, s.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Solver iterations (substeps) per step.
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// Projected Gauss-Seidel iterations per substep (contacts and joint limits; the
    /// multibody's servo springs are in its dynamics and need none).
    #[serde(default = "default_pgs_iterations")]
    pub pgs_iterations: usize,
    /// Let rapier reuse a contact's geometry while the pair barely moves. Off: with it on,
    /// a loaded foot slid 7.5 mm down its wall while the body settled, at 38 % of its
    /// friction budget (no speed gain measured).
    #[serde(default)]
    pub contact_recycling: bool,
    /// Solve friction in the position-bias pass too. Needed against creep with contact
    /// recycling on (rapier-notes.md); with recycling off it causes a 0.07-0.09 mm/s creep
    /// instead, and without it the braced robot does not move (measured: 0.0000 mm/s).
    #[serde(default)]
    pub friction_in_bias_pass: bool,
    /// Natural frequency of contact softness, Hz (stiff contacts).
    #[serde(default = "default_contact_frequency")]
    pub contact_frequency: f64,
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// Any body faster than this ends the run as unstable, m/s.
    #[serde(default = "default_max_speed")]
    pub max_speed: f64,
    /// Gear backlash as the robot describes it (robot.toml `backlash`: SiLVIA's is
    /// calibrated to section 4.3), the default; false: every joint without play. The
    /// planners' compliance model has no play: the stance's and the climb's goals are
    /// preloaded against it (half the play the way each servo pushes).
    #[serde(default = "default_true")]
    pub backlash: bool,
    /// Flexible links as the robot describes them (robot.toml `[[structure]]`: SiLVIA's
    /// give the structure 30 % of a limb's compliance, section 4.3), in the simulator and
    /// in the planners' compliance model alike; false (the default): rigid links. Each
    /// flexure is a degree of freedom more for the physics (SiLVIA: 30 instead of 18).
    #[serde(default)]
    pub link_compliance: bool,
    /// How rapier articulates the robot: `robot` (the default), one multibody for the
    /// whole robot, its body the free root; `limbs`, one multibody per leg, rooted at a
    /// small mount held to the body by a fixed impulse joint (sim::mounts). Rapier's
    /// dense mass matrix costs each link the square of its multibody's coordinates, so
    /// `limbs` steps SiLVIA's brace about 1.5x as fast and SCALER's climb 2-3x; but the
    /// mounts' joints are solved with the contacts, not exactly: on SiLVIA's brace the
    /// forces within 1 % of `robot`'s, yet a few accuracy tests miss their bounds by a
    /// little (issue 19's note), so it is not the default.
    #[serde(default)]
    pub articulation: Articulation,
}

/// How rapier articulates the robot (`[physics] articulation`).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Articulation {
    /// One multibody for the whole robot.
    #[default]
    Robot,
    /// One multibody per leg, each held to the body at its first joint's mount.
    Limbs,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            dt: default_dt(),
            substeps: default_substeps(),
            pgs_iterations: default_pgs_iterations(),
            contact_recycling: false,
            friction_in_bias_pass: false,
            contact_frequency: default_contact_frequency(),
            gravity: default_gravity(),
            max_speed: default_max_speed(),
            backlash: true,
            link_compliance: false,
            articulation: Articulation::Robot,
        }
    }
}

fn default_push_ramp() -> f64 {
    0.3
}
fn default_release() -> f64 {
    0.3
}
fn one() -> f64 {
    1.0
}
fn default_dt() -> f64 {
    0.001
}
fn default_substeps() -> usize {
    1
}
fn default_pgs_iterations() -> usize {
    1
}
fn default_contact_frequency() -> f64 {
    1000.0
}
fn default_gravity() -> f64 {
    9.81
}
fn default_max_speed() -> f64 {
    20.0
}

impl Scenario {
    /// Reads and checks a scenario file (not yet its robot or world).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, WorldError> {
        let path = path.as_ref();
        let mut s: Scenario = crate::read_toml(path)?;
        s.path = path.to_path_buf();
        s.validate()?;
        Ok(s)
    }

    /// Folder the scenario's relative paths start from.
    pub fn base_dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }

    /// The world file this scenario names.
    pub fn world_path(&self) -> PathBuf {
        self.base_dir().join(&self.world)
    }

    /// Loads the world file this scenario names, and checks the footholds against it.
    pub fn load_world(&self) -> Result<World, WorldError> {
        let world = World::load(self.world_path())?;
        for (leg, foot) in &self.stance.feet {
            match foot.placement() {
                Ok(Placement::Wall { wall, .. }) if world.wall_index(wall).is_none() => {
                    return Err(WorldError::invalid(&self.path, format!("stance.feet.{leg}.wall"), format!("no wall `{wall}` in {}", self.world_path().display())));
                }
                Ok(Placement::Ground { .. }) if world.ground.is_none() => {
                    return Err(WorldError::invalid(&self.path, format!("stance.feet.{leg}.ground"), format!("{} has no [ground]", self.world_path().display())));
                }
                Ok(Placement::Hold { hold }) if !world.holds.iter().any(|h| h.name == hold) => {
                    return Err(WorldError::invalid(&self.path, format!("stance.feet.{leg}.hold"), format!("no hold `{hold}` in {}", self.world_path().display())));
                }
                _ => {}
            }
        }
        if let Task::Climb(ClimbTask { transition: Some(t), .. }) = &self.task {
            for (leg, foot) in &t.goal.feet {
                let missing = match foot.placement() {
                    Ok(Placement::Wall { wall, .. }) => world.wall_index(wall).is_none().then(|| ("wall", format!("no wall `{wall}` in {}", self.world_path().display()))),
                    Ok(Placement::Ground { .. }) => world.ground.is_none().then(|| ("ground", format!("{} has no [ground]", self.world_path().display()))),
                    Ok(Placement::Hold { .. }) => Some(("hold", "a transition ends on walls or the ground, not holds".to_string())),
                    Err(_) => None,
                };
                if let Some((field, message)) = missing {
                    return Err(WorldError::invalid(&self.path, format!("task.transition.goal.feet.{leg}.{field}"), message));
                }
            }
        }
        Ok(world)
    }

    /// Time at which the stance is loaded and the success criteria start to apply, s.
    pub fn settle_time(&self) -> f64 {
        self.stance.push_ramp + self.stance.release
    }

    pub fn validate(&self) -> Result<(), WorldError> {
        let bad = |field: &str, msg: &str| Err(WorldError::invalid(&self.path, field, msg));
        if !(self.duration > 0.0 && self.duration.is_finite()) {
            return bad("duration", "must be a positive number of seconds");
        }
        let p = &self.physics;
        if !(p.dt > 0.0 && p.dt <= 0.01) {
            return bad("physics.dt", "must be in (0, 0.01] s");
        }
        if p.substeps == 0 || p.substeps > 64 {
            return bad("physics.substeps", "must be in 1..=64");
        }
        let g = &self.grasping;
        if !(g.closing_time >= 0.0 && g.closing_time.is_finite() && g.reach > 0.0 && g.reach.is_finite() && g.caution >= 0.0 && g.caution.is_finite()) {
            return bad("grasping", "closing_time (s) and caution must be >= 0, reach (m) positive");
        }
        if p.pgs_iterations == 0 || p.pgs_iterations > 64 {
            return bad("physics.pgs_iterations", "must be in 1..=64");
        }
        if !(p.contact_frequency > 0.0) {
            return bad("physics.contact_frequency", "must be positive");
        }
        if !(p.max_speed > 0.0) {
            return bad("physics.max_speed", "must be positive");
        }
        if !(p.gravity >= 0.0 && p.gravity <= 100.0) {
            return bad("physics.gravity", "must be in [0, 100] m/s² (down the world's z axis)");
        }
        let st = &self.stance;
        if !(st.push >= 0.0 && st.push < 0.2) {
            return bad("stance.push", "must be in [0, 0.2) m");
        }
        if !(st.push_ramp >= 0.0 && st.release >= 0.0 && st.jitter >= 0.0) {
            return bad("stance", "push_ramp, release and jitter must not be negative");
        }
        if let Some(fp) = &st.force_plan {
            if !(fp.s_mu >= 1.0 && fp.s_mu.is_finite()) {
                return bad("stance.force_plan.s_mu", "must be a number >= 1");
            }
            if !(fp.weight >= 0.0 && fp.weight.is_finite()) {
                return bad("stance.force_plan.weight", "must be >= 0");
            }
            if !(fp.min_normal_force >= 0.0 && fp.min_normal_force.is_finite()) {
                return bad("stance.force_plan.min_normal_force", "must be a force >= 0 N");
            }
        }
        if st.feet.is_empty() {
            return bad("stance.feet", "needs a foothold for at least one leg");
        }
        for (leg, foot) in &st.feet {
            if let Err((field, why)) = foot.placement() {
                return bad(&format!("stance.feet.{leg}.{field}"), why);
            }
        }
        if !(self.bus.read_timeout > 0.0 && self.bus.read_timeout < 1.0) {
            return bad("bus.read_timeout", "must be in (0, 1) s");
        }
        if !(self.bus.host_overhead >= 0.0 && self.bus.host_overhead < 1.0) {
            return bad("bus.host_overhead", "must be in [0, 1) s");
        }
        if let Task::Climb(c) = &self.task {
            if !(c.height.is_finite() && c.min_climb.is_finite()) {
                return bad("task.height", "height and min_climb must be numbers (m)");
            }
            match &c.goal {
                Some(_) if c.height != 0.0 || c.goal_x != 0.0 || c.goal_yaw_deg != 0.0 => {
                    return bad("task.goal", "give the goal posture or height/goal_x/goal_yaw_deg, not both");
                }
                None if c.height == 0.0 && c.goal_x == 0.0 && c.goal_yaw_deg == 0.0 && c.transition.is_none() => {
                    return bad("task.height", "a climb goes somewhere: give height (m), goal_x (m), goal_yaw_deg or the goal posture ([task.goal])");
                }
                _ => {}
            }
            if !(c.min_advance.is_finite() && c.min_advance >= 0.0) {
                return bad("task.min_advance", "the least horizontal travel, m (>= 0)");
            }
            if c.order.is_empty() {
                return bad("task.order", "must name the legs in the order they move");
            }
            if !(c.max_force_error > 0.0) {
                return bad("task.max_force_error", "must be positive");
            }
            if let Some(t) = &c.transition {
                if !t.goal.body_position.iter().all(|v| v.is_finite()) {
                    return bad("task.transition.goal.body_position", "must be three finite numbers, m");
                }
                for (leg, foot) in &t.goal.feet {
                    if let Err((field, why)) = foot.placement() {
                        return bad(&format!("task.transition.goal.feet.{leg}.{field}"), why);
                    }
                }
                if t.goal.feet.keys().ne(st.feet.keys()) {
                    return bad("task.transition.goal.feet", "must give a foothold to exactly the legs [stance.feet] does");
                }
                if let Some(mu) = t.assumed_mu {
                    if !(mu >= 0.0 && mu.is_finite()) {
                        return bad("task.transition.assumed_mu", "a friction coefficient must be finite and >= 0");
                    }
                }
            }
        }
        let f = &self.faults;
        for (field, p) in [("faults.packet_corruption", f.packet_corruption), ("faults.lost_status", f.lost_status)] {
            if !(0.0..=1.0).contains(&p) {
                return bad(field, "must be a probability in [0, 1]");
            }
        }
        // Each a number >= 0 in SI units; all but the start at most 1 (s, rad, rad/√s).
        for (field, v, max) in [
            ("faults.start", f.start, f64::INFINITY),
            ("faults.bus_jitter", f.bus_jitter, 1.0),
            ("faults.encoder_noise", f.encoder_noise, 1.0),
            ("faults.imu_noise", f.imu_noise, 1.0),
            ("faults.imu_bias", f.imu_bias, 1.0),
            ("faults.imu_drift", f.imu_drift, 1.0),
            ("faults.imu_latency", f.imu_latency, 1.0),
        ] {
            if !(v >= 0.0 && v.is_finite()) {
                return bad(field, "must be a number >= 0 (SI units: s, rad, rad/√s)");
            }
            if v > max {
                return bad(field, &format!("{v} is more than {max}: is it in SI units (s, rad)?"));
            }
        }
        for (i, s) in f.servos.iter().enumerate() {
            if !(s.at >= 0.0 && s.at.is_finite()) {
                return bad(&format!("faults.servos[{i}].at"), "must be a time >= 0 s");
            }
        }
        for (i, d) in f.friction_drops.iter().enumerate() {
            if !(d.at >= 0.0 && d.at.is_finite()) {
                return bad(&format!("faults.friction_drops[{i}].at"), "must be a time >= 0 s");
            }
            if !(d.mu >= 0.0 && d.mu.is_finite()) {
                return bad(&format!("faults.friction_drops[{i}].mu"), "must be a friction coefficient >= 0");
            }
            if !(d.u[0] <= d.u[1] && d.v[0] <= d.v[1] && d.u.iter().chain(&d.v).all(|x| x.is_finite())) {
                return bad(&format!("faults.friction_drops[{i}]"), "u and v must be ranges [low, high] of m");
            }
        }
        if !self.bus.in_loop {
            for (field, on) in [
                ("faults.packet_corruption", f.packet_corruption > 0.0),
                ("faults.lost_status", f.lost_status > 0.0),
                ("faults.bus_jitter", f.bus_jitter > 0.0),
                ("faults.encoder_noise", f.encoder_noise > 0.0),
                ("faults.servos", !f.servos.is_empty()),
            ] {
                if on {
                    return bad(field, "acts on the Dynamixel buses: needs [bus] in_loop = true");
                }
            }
        }
        if self.controller.silent_after == 0 {
            return bad("controller.silent_after", "must be at least 1 cycle");
        }
        let c = &self.success;
        if !(c.max_creep_speed >= 0.0 && c.max_slip >= 0.0 && c.max_torque_ratio > 0.0) {
            return bad("success", "max_creep_speed and max_slip must be >= 0, max_torque_ratio > 0");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios");

    #[test]
    fn every_shipped_scenario_loads_with_its_world() {
        let mut n = 0;
        for e in std::fs::read_dir(DIR).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                let s = Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
                s.load_world().unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
        assert!(n >= 1);
    }

    #[test]
    fn a_foothold_on_a_hold_names_the_hold_alone() {
        let place = |t: &str| toml::from_str::<FootPlacement>(t).unwrap();
        assert_eq!(place("hold = \"h3\"").placement(), Ok(Placement::Hold { hold: "h3" }));
        assert_eq!(place("hold = \"h3\"\nx = 0.1").placement().unwrap_err().0, "hold");
        assert_eq!(place("wall = \"left\"\nz = 0.1").placement().unwrap_err().0, "x");
        assert_eq!(place("wall = \"left\"\nx = 0.2\nz = 0.1").placement(), Ok(Placement::Wall { wall: "left", x: 0.2, z: 0.1 }));
    }

    #[test]
    fn a_missing_field_names_the_file_and_field() {
        let dir = std::env::temp_dir().join(format!("chimney-scn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let text = std::fs::read_to_string(format!("{DIR}/brace.toml")).unwrap();
        let broken: String = text.lines().filter(|l| !l.starts_with("duration")).map(|l| format!("{l}\n")).collect();
        let p = dir.join("broken.toml");
        std::fs::write(&p, broken).unwrap();
        let e = Scenario::load(&p).unwrap_err().to_string();
        assert!(e.contains("broken.toml") && e.contains("duration"), "{e}");
    }
}
