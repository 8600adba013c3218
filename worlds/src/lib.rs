//! Where the robot is and what it must do.
//!
//! A [`World`] (ground, walls, tubes, meshes, stairs, steps, obstacles, friction patches, holds) is the one source of
//! world geometry: the simulator builds its colliders from it and the planners take
//! their contact regions from [`World::contact_surfaces`]. A [`Scenario`] names a
//! robot and a world, an initial stance, a task, a duration and success criteria.

// `!(x > 0.0)` is deliberate: it rejects NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

mod error;
pub mod fuzzing;
mod geometry;
mod holds;
mod mesh;
pub mod outline;
mod rng;
mod scenario;
mod surfaces;
mod stairs;
mod sweep;
mod tube;
mod world;

pub use error::WorldError;
pub use geometry::{Face, Pose};
pub use holds::{Hold, HoldField, HoldSurface};
pub use rng::SplitMix64;
pub use scenario::{BusConfig, ClimbTask, ControllerSettings, Faults, FootPlacement, ForcePlanSpec, GraspSettings, PayloadSpec, Placement, FrictionDrop, OnServoFault, PhysicsSettings, Articulation, Scenario, ServoFault, ServoFaultKind, Stance, SuccessCriteria, Task, TransitionGoal, TransitionTask};
pub use surfaces::{ContactSurface, SurfaceKind};
pub use sweep::{ParamRange, RandomSampling, Sweep, SweepMode, SweepParams, SweepPoint};
pub use mesh::Mesh;
pub use stairs::Stairs;
pub use tube::Tube;
pub use world::{Chimney, Ground, Obstacle, FrictionPatch, Step, Wall, WallShape, World};

/// Reads a TOML file into `T`, naming the file in every error.
pub(crate) fn read_toml<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> Result<T, WorldError> {
    let text = std::fs::read_to_string(path).map_err(|source| WorldError::Io { path: path.into(), source })?;
    toml::from_str(&text).map_err(|e| WorldError::Toml { path: path.into(), message: e.to_string() })
}
