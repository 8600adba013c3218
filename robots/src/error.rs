use std::path::PathBuf;

/// Everything that can be wrong with a robot: its description (each variant names the
/// file and, where there is one, the field) and a kinematic target it cannot reach.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    #[error("{path}: cannot read: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("{path}: not a valid URDF: {message}")]
    Urdf { path: PathBuf, message: String },
    #[error("{path}: {field}: {message}")]
    Invalid { path: PathBuf, field: String, message: String },
    #[error("unknown robot `{name}`: known robots are {known:?} (or give a path to a robot.toml)")]
    Unknown { name: String, known: Vec<String> },
    /// Inverse kinematics: the target is farther or nearer than the leg reaches.
    #[error("leg {leg}: foot target {target:?} (body frame, m) is out of reach: {distance:.4} m from the femur joint, reach is {min_reach:.4}..{max_reach:.4} m")]
    OutOfReach { leg: String, target: [f64; 3], distance: f64, min_reach: f64, max_reach: f64 },
    /// Numerical inverse kinematics: no seed reached the target within the limits.
    #[error("limb {limb}: target {target:?} (m, the chain's root frame) is out of reach within the joint limits: the closest any seed came is {miss:.4} m")]
    Unreachable { limb: String, target: [f64; 3], miss: f64 },
    /// Inverse kinematics: the target needs a joint beyond its limits.
    #[error("leg {leg}: joint {joint} would need {angle:.4} rad, outside its limits [{lower}, {upper}] rad")]
    JointLimit { leg: String, joint: String, angle: f64, lower: f64, upper: f64 },
}

impl RobotError {
    pub(crate) fn invalid(path: &std::path::Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        RobotError::Invalid { path: path.to_path_buf(), field: field.into(), message: message.into() }
    }
}
