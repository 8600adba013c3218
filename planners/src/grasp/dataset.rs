//! Shear datasets (CSV): lines starting with `#` are comments, then a header naming the
//! columns `alpha,beta,gamma,lambda,shear` (any order, others ignored), then one
//! measured grasp a line: gripper angles to the surface (rad), the surface's friction
//! coefficient, the shear adhesion (N). The shipped one is synthetic
//! ([`crate::grasp::synthetic`]); users replace it with their measurements.

use super::gp::ShearSample;
use std::path::Path;

/// The columns a shear dataset must have.
pub const COLUMNS: [&str; 5] = ["alpha", "beta", "gamma", "lambda", "shear"];

/// A dataset that cannot be read: the file, the line (1-based, 0 for the whole file)
/// and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", path.display(), if *line > 0 { format!(":{line}") } else { String::new() })]
pub struct DatasetError {
    pub path: std::path::PathBuf,
    pub line: usize,
    pub message: String,
}

/// Reads a shear dataset.
pub fn read(path: &Path) -> Result<Vec<ShearSample>, DatasetError> {
    let bad = |line: usize, message: String| DatasetError { path: path.to_path_buf(), line, message };
    let text = std::fs::read_to_string(path).map_err(|e| bad(0, e.to_string()))?;
    parse(&text).map_err(|(line, message)| bad(line, message))
}

/// Parses a dataset's text; errors are `(line, message)`.
pub fn parse(text: &str) -> Result<Vec<ShearSample>, (usize, String)> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (header_line, header) = lines.next().ok_or((0, format!("no header line: expected columns {}", COLUMNS.join(","))))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let index: Vec<usize> = COLUMNS
        .iter()
        .map(|c| names.iter().position(|n| n == c).ok_or((header_line, format!("no column `{c}` (the header has {names:?}; a dataset needs {})", COLUMNS.join(",")))))
        .collect::<Result<_, _>>()?;
    let mut out = Vec::new();
    for (line, l) in lines {
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != names.len() {
            return Err((line, format!("{} fields, the header has {}", fields.len(), names.len())));
        }
        let mut v = [0.0; 5];
        for (k, &i) in index.iter().enumerate() {
            let x: f64 = fields[i].parse().map_err(|_| (line, format!("column `{}`: `{}` is not a number", COLUMNS[k], fields[i])))?;
            if !x.is_finite() {
                return Err((line, format!("column `{}`: {x} is not a finite number", COLUMNS[k])));
            }
            v[k] = x;
        }
        if v[4] < 0.0 {
            return Err((line, format!("column `shear`: {} N is negative (an adhesion limit is a magnitude)", v[4])));
        }
        out.push(ShearSample { state: [v[0], v[1], v[2], v[3]], shear: v[4] });
    }
    if out.len() < 3 {
        return Err((0, format!("{} samples: a Gaussian process needs at least 3", out.len())));
    }
    Ok(out)
}

/// The dataset as CSV text, under the comment lines `header`.
pub fn write(samples: &[ShearSample], header: &[String]) -> String {
    let mut s: String = header.iter().map(|h| format!("# {h}\n")).collect();
    s += &COLUMNS.join(",");
    s.push('\n');
    for x in samples {
        s += &format!("{:.6},{:.6},{:.6},{:.6},{:.4}\n", x.state[0], x.state[1], x.state[2], x.state[3], x.shear);
    }
    s
}
