//! What a robot is: its URDF, its `robot.toml` (servos, bus IDs, gains, legs, feet),
//! the servo firmware law that turns register values into joint stiffness, and the
//! leg kinematics of any chain or closed linkage (forward kinematics, foot Jacobian,
//! inverse kinematics).
//!
//! Nothing here knows about the simulator: planners and the simulator both read a
//! [`RobotModel`], which is constant for the life of a run.

// `!(x > 0.0)` is deliberate: it rejects NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

pub mod chain;
pub mod body_joint;
pub mod gripper;
mod description;
mod error;
pub mod fuzzing;
pub mod generated;
mod kinematics;
pub mod linkage;
mod model;
mod oriented;
pub mod payload;
mod servo;
mod structure;
mod summary;

pub use description::{BodyJointSpec, BusSpec, FtSensorSpec, InvalidInertia, JointSpec, LawSpec, DEFAULT_SLIDE_TICK, LoopSpec, WorldContact, LegSpec, RobotDescription, ServoModelSpec, StructureSpec};
pub use error::RobotError;
pub use kinematics::{force_from_torques, Analytic, LegFrames, LegKinematics, TRACKING};
pub use model::{find_robot, FtSensor, known_robots, massless, rigid_group, rigid_inertia, shared_robots_dir, Joint, Leg, RobotModel, MAX_LEGS, MAX_LEG_JOINTS, ROBOTS_DIR};
pub use linkage::{Linkage, LoopClosure};
pub use payload::{Payload, PAYLOAD_LINK};
pub use structure::Flexure;
pub use servo::{radians_to_ticks, ticks_to_radians, ServoLaw, CENTER_TICK, GOAL_PWM_FULL, KP_PER_REGISTER_PER_STALL, TICKS_PER_REV};
