/// Why a run could not start. (A run that starts and fails physically is not an error:
/// it ends with an outcome and a reason, see [`crate::run::Outcome`].)
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Robot(#[from] robots::RobotError),
    #[error(transparent)]
    World(#[from] worlds::WorldError),
    #[error("{path}: {field}: {message}")]
    Stance { path: std::path::PathBuf, field: String, message: String },
    #[error("{path}: rapier could not load the URDF: {message}")]
    Urdf { path: std::path::PathBuf, message: String },
}
