//! The simulated world and hardware: rapier physics hosting the robot and the walls,
//! compliant P-controlled servos, sensors, and the scenario loop behind `chimney run`.
//!
//! This is the only crate that knows rapier. The data flow of one run:
//! `Scenario` → [`stance`] (footholds, inverse kinematics) → for a climb, [`climb`]
//! (posture plan, force plans, gait) → [`physics::Physics`]
//! (rapier world from the `RobotModel` and `World`) → [`run::run_scenario`] (step,
//! measure with [`sensors`], judge with [`metrics`]) → [`run::RunResult`].

#![allow(clippy::needless_range_loop, clippy::type_complexity)]

pub mod batch;
pub mod climb;
pub mod cli;
mod convert;
pub mod dynamixel;
pub mod error;
pub mod metrics;
pub mod physics;
pub mod plot;
#[cfg(feature = "rerun")]
pub mod record;
pub mod run;
pub mod sensors;
pub mod servo;
pub mod stance;

pub use error::SimError;
pub use run::{run, run_scenario, RunOptions, RunResult, Setup};
