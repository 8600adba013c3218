//! The MPS writer: any MIP solver can check a model.

use super::{Program, Sense};
use std::fmt::Write as _;

/// The program in free-format MPS with the CPLEX/Gurobi extensions for quadratic
/// programs: `QUADOBJ` (upper triangle of Q, objective `cᵀx + ½xᵀQx`), one `QCMATRIX`
/// per cone written as `Σ u_k² ≤ r²` over auxiliary columns `u_k = a_kᵀx + c_k` (`E`
/// rows), an `L` row with right-hand side r²; and binaries
/// between `MARKER INTORG/INTEND`. The objective constant `c₀` is left out (readers
/// disagree on the sign of an objective offset) and given in a comment: add it to the
/// solver's optimum.
pub fn to_mps(p: &Program, name: &str) -> String {
    let mut s = String::new();
    let row_name = |i: usize| format!("R{i}");
    let cone_name = |i: usize| format!("Q{i}");
    let col = |j: usize| format!("x{j}");
    let _ = writeln!(s, "* {name}: {} variables ({} binary), {} rows, {} cones, {} rotated cones", p.names.len(), p.binaries(), p.rows.len(), p.cones.len(), p.rotated.len());
    let _ = writeln!(s, "* objective constant {:.17e}", p.constant);
    let _ = writeln!(s, "NAME {name}\nROWS\n N obj");
    for (i, r) in p.rows.iter().enumerate() {
        let t = match r.sense {
            Sense::Eq => "E",
            Sense::Le => "L",
            Sense::Ge => "G",
        };
        let _ = writeln!(s, " {t} {}", row_name(i));
    }
    for i in 0..p.cones.len() + p.rotated.len() {
        let _ = writeln!(s, " L {}", cone_name(i));
    }
    // Auxiliary columns: u = a x + c, written as the row u − a x = c.
    let n = p.names.len();
    let mut aux: Vec<(String, f64)> = Vec::new(); // (row name, rhs) per auxiliary column
    let mut by_col: Vec<Vec<(String, f64)>> = vec![Vec::new(); n];
    for (i, r) in p.rows.iter().enumerate() {
        for &(j, v) in &r.terms {
            by_col[j].push((row_name(i), v));
        }
    }
    let mut cone_cols: Vec<Vec<usize>> = Vec::new();
    let all: Vec<&Vec<(Vec<(usize, f64)>, f64)>> = p.cones.iter().map(|c| &c.components).chain(p.rotated.iter().map(|c| &c.components)).collect();
    for (ci, components) in all.iter().enumerate() {
        let mut cols = Vec::new();
        for (k, (terms, constant)) in components.iter().enumerate() {
            let row = format!("U{ci}_{k}");
            for &(j, v) in terms {
                by_col[j].push((row.clone(), -v));
            }
            cols.push(n + aux.len());
            aux.push((row, *constant));
        }
        cone_cols.push(cols);
    }
    for (row, _) in &aux {
        let _ = writeln!(s, " E {row}");
    }
    let _ = writeln!(s, "COLUMNS");
    let mut in_int = false;
    for j in 0..p.names.len() {
        if p.binary[j] != in_int {
            let _ = writeln!(s, " M{j} 'MARKER' '{}'", if p.binary[j] { "INTORG" } else { "INTEND" });
            in_int = p.binary[j];
        }
        let _ = writeln!(s, " {} obj {:.17e}", col(j), p.linear[j]);
        for (r, v) in &by_col[j] {
            let _ = writeln!(s, " {} {r} {v:.17e}", col(j));
        }
    }
    if in_int {
        let _ = writeln!(s, " MEND 'MARKER' 'INTEND'");
    }
    for (k, (row, _)) in aux.iter().enumerate() {
        let _ = writeln!(s, " {} {row} 1", col(n + k));
    }
    let _ = writeln!(s, "RHS");
    for (i, r) in p.rows.iter().enumerate() {
        if r.rhs != 0.0 {
            let _ = writeln!(s, " rhs {} {:.17e}", row_name(i), r.rhs);
        }
    }
    for (i, c) in p.cones.iter().enumerate() {
        let _ = writeln!(s, " rhs {} {:.17e}", cone_name(i), c.radius * c.radius);
    }
    for (row, constant) in &aux {
        if *constant != 0.0 {
            let _ = writeln!(s, " rhs {row} {constant:.17e}");
        }
    }
    let _ = writeln!(s, "BOUNDS");
    for j in 0..p.names.len() {
        let (lo, hi) = (p.lower[j], p.upper[j]);
        if p.binary[j] && lo != hi {
            let _ = writeln!(s, " BV bnd {}", col(j));
        } else if lo == hi {
            // (A binary fixed to 0 or 1 too: BV would free it.)
            let _ = writeln!(s, " FX bnd {} {lo:.17e}", col(j));
        } else {
            match (lo.is_finite(), hi.is_finite()) {
                (false, false) => {
                    let _ = writeln!(s, " FR bnd {}", col(j));
                }
                (true, true) => {
                    let _ = writeln!(s, " LO bnd {} {lo:.17e}\n UP bnd {} {hi:.17e}", col(j), col(j));
                }
                (false, true) => {
                    let _ = writeln!(s, " MI bnd {}\n UP bnd {} {hi:.17e}", col(j), col(j));
                }
                (true, false) => {
                    let _ = writeln!(s, " LO bnd {} {lo:.17e}", col(j));
                }
            }
        }
    }
    for k in 0..aux.len() {
        let _ = writeln!(s, " FR bnd {}", col(n + k));
    }
    if !p.quadratic.is_empty() {
        let _ = writeln!(s, "QUADOBJ");
        for (&(i, j), v) in &p.quadratic {
            let _ = writeln!(s, " {} {} {v:.17e}", col(i), col(j));
        }
    }
    for (i, cols) in cone_cols.iter().enumerate() {
        let _ = writeln!(s, "QCMATRIX {}", cone_name(i));
        for &v in cols {
            let _ = writeln!(s, " {} {} 1", col(v), col(v));
        }
        if let Some(r) = i.checked_sub(p.cones.len()).map(|k| &p.rotated[k]) {
            // − t·y, as the symmetric pair of the full matrix.
            let _ = writeln!(s, " {} {} -0.5\n {} {} -0.5", col(r.t), col(r.y), col(r.y), col(r.t));
        }
    }
    let _ = writeln!(s, "ENDATA");
    s
}

