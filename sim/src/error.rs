/// Why a run could not start. (A run that starts and fails physically is not an error:
/// it ends with an outcome and a reason, see [`crate::result::Outcome`].)
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Robot(#[from] robots::RobotError),
    #[error(transparent)]
    World(#[from] worlds::WorldError),
    #[error("{path}: {field}: {message}")]
    Stance { path: std::path::PathBuf, field: String, message: String },
    /// The scenario is well formed but asks what the robot cannot do: no plan of it
    /// exists. A run that cannot start for this ends as a failure (exit 1), not as bad
    /// input.
    #[error("{path}: {reason}: {message}")]
    Infeasible { path: std::path::PathBuf, reason: Infeasibility, message: String },
    #[error("{path}: rapier could not load the URDF: {message}")]
    Urdf { path: std::path::PathBuf, message: String },
}

/// Why no plan exists: the kinematics (a target out of reach or beyond a joint limit) or
/// the forces (no forces within the torque limits and friction cones).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Infeasibility {
    Kinematics,
    Force,
}

impl std::fmt::Display for Infeasibility {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Infeasibility::Kinematics => "infeasible-kinematics",
            Infeasibility::Force => "infeasible-force",
        })
    }
}

impl SimError {
    /// A bad `field` of `scenario`'s file (or a command-line flag about it).
    pub fn field(scenario: &worlds::Scenario, field: impl Into<String>, message: impl Into<String>) -> Self {
        SimError::Stance { path: scenario.path.clone(), field: field.into(), message: message.into() }
    }
}
