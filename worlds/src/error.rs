use std::path::PathBuf;

/// What can be wrong with a world or scenario file. Each variant names the file and,
/// where there is one, the field.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("{path}: cannot read: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: {message}")]
    Toml { path: PathBuf, message: String },
    #[error("{path}: {field}: {message}")]
    Invalid { path: PathBuf, field: String, message: String },
}

impl WorldError {
    pub(crate) fn invalid(path: &std::path::Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        WorldError::Invalid { path: path.into(), field: field.into(), message: message.into() }
    }
}
