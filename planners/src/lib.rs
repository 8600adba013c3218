//! What the robot's computer runs: the compliance model, and the planners and
//! controllers built on it. Planners see the robot only through `robots` and the world
//! only through `worlds`; they never depend on the simulator.

// Index loops over joints and axes read as the formulas do; nested plan tables are named in place.
#![allow(clippy::needless_range_loop, clippy::type_complexity)]

pub mod compliance;
pub mod contact;
pub mod control;
pub mod coupled;
mod error;
pub mod force;
pub mod friction;
pub mod grasp;
pub mod horizon;
pub mod jsonl;
pub mod mip;
pub mod posture;
pub mod reach;
pub mod strategies;
pub mod torque_map;
pub mod transition;

pub use error::PlannerError;
