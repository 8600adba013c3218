use std::path::PathBuf;

/// Everything that can be wrong with a robot description. Each variant names the file
/// and, where there is one, the field.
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
}

impl RobotError {
    pub(crate) fn invalid(path: &std::path::Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        RobotError::Invalid { path: path.to_path_buf(), field: field.into(), message: message.into() }
    }
}
