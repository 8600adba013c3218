//! The simulated world and hardware: rapier physics hosting the robot and the walls,
//! compliant P-controlled servos, sensors, and the scenario loop behind `chimney run`.
//!
//! This is the only crate that knows rapier. The data flow of one run:
//! `Scenario` → [`loaded::Loaded`] (with its robot and world) → [`Setup`] (constant:
//! the [`stance`] and the task's plan, [`tasks::TaskPlan`]) → [`run::Run`] (mutable: the
//! [`physics::Physics`], servos, the [`drive`] that carries the task's commands, the
//! [`metrics::Monitor`] judging every step; [`observers`] watch) → the task judges →
//! [`RunResult`].

#![allow(clippy::needless_range_loop, clippy::type_complexity)]

pub mod articulation;
pub mod batch;
pub mod cli;
pub mod control;
mod convert;
pub mod dataset_job;
pub mod drive;
pub mod envelope_cli;
pub mod envelope_data;
pub mod error;
pub mod faults;
pub mod grasp;
pub mod hand;
pub mod hardware;
pub mod imu;
pub mod linkages;
pub mod mounts;
pub mod loaded;
pub mod metrics;
pub mod observers;
pub mod options;
#[cfg(unix)]
pub mod outside;
pub mod physics;
pub mod plot;
pub mod posture_data;
pub mod result;
pub mod robot_bodies;
pub mod run;
pub mod sensors;
pub mod servo;
pub mod setup;
pub mod stance;
pub mod structure;
pub mod tasks;

pub use error::SimError;
pub use loaded::Loaded;
pub use result::RunResult;
pub use run::{run, run_scenario, Run, RunOptions};
pub use setup::Setup;
