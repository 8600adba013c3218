//! Datasets as JSON lines: a header, then one record a line (the learned strategies' and
//! the envelopes' datasets), read with errors naming the file and the line.

use std::path::{Path, PathBuf};

/// A dataset that cannot be used: the file, the line (1-based; 0: the whole file) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", path.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct DatasetError {
    pub path: PathBuf,
    pub line: usize,
    pub message: String,
}

/// Reads `path`: its header (`what` names it in errors), which `header_ok` checks, and
/// each record after it, which `record_ok` checks against the header. Blank lines are
/// skipped.
pub fn read<H, S>(path: &Path, what: &str, header_ok: impl Fn(&H) -> Result<(), String>, record_ok: impl Fn(&H, &S) -> Result<(), String>) -> Result<(H, Vec<S>), DatasetError>
where
    H: serde::de::DeserializeOwned,
    S: serde::de::DeserializeOwned,
{
    let bad = |line: usize, message: String| DatasetError { path: path.to_path_buf(), line, message };
    let text = std::fs::read_to_string(path).map_err(|e| bad(0, e.to_string()))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, first) = lines.next().ok_or_else(|| bad(0, "empty: no header, no samples".into()))?;
    let header: H = serde_json::from_str(first).map_err(|e| bad(1, format!("not {what}'s header: {e}")))?;
    header_ok(&header).map_err(|m| bad(1, m))?;
    let mut records = Vec::new();
    for (k, line) in lines {
        let s: S = serde_json::from_str(line).map_err(|e| bad(k + 1, e.to_string()))?;
        record_ok(&header, &s).map_err(|m| bad(k + 1, m))?;
        records.push(s);
    }
    Ok((header, records))
}
