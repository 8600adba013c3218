//! A small mixed-integer convex program and its solver: a branch-and-bound over Clarabel
//! relaxations (pure Rust), and an MPS writer so that any MIP solver can check a model.
//!
//! The program: minimize `½ xᵀQx + cᵀx + c₀` over bounded variables, some binary,
//! subject to linear rows (`=`, `≤`, `≥`) and second-order cones `‖x_S‖ ≤ r` with
//! constant radius. Branching follows `shared/reference/solver-notes.md`: the binary with
//! the largest fractional value, its "1" child first, and a rounding heuristic that picks
//! the largest binary of each one-hot group for an early incumbent; nodes are explored
//! best bound first, so the reported gap is a proof.

use crate::PlannerError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use std::collections::{BTreeMap, BinaryHeap};
use std::fmt::Write as _;
use std::time::Instant;

/// `=`, `≤` or `≥`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    Eq,
    Le,
    Ge,
}

/// `Σ aₖ x_k (sense) rhs`.
#[derive(Debug, Clone)]
pub struct Row {
    pub name: String,
    pub terms: Vec<(usize, f64)>,
    pub sense: Sense,
    pub rhs: f64,
}

/// `‖(a₁ᵀx + c₁, …, a_kᵀx + c_k)‖₂ ≤ radius`.
#[derive(Debug, Clone)]
pub struct Cone {
    pub name: String,
    /// Each component: its terms and constant.
    pub components: Vec<(Vec<(usize, f64)>, f64)>,
    pub radius: f64,
}

/// `Σ (a_kᵀx + c_k)² ≤ t·y` with `t, y ≥ 0` (a rotated cone; `‖Δ‖²/y ≤ t` is the
/// perspective of a squared step).
#[derive(Debug, Clone)]
pub struct RotatedCone {
    pub name: String,
    pub t: usize,
    pub y: usize,
    pub components: Vec<(Vec<(usize, f64)>, f64)>,
}

/// A mixed-integer second-order cone program.
#[derive(Debug, Clone, Default)]
pub struct Program {
    pub names: Vec<String>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub binary: Vec<bool>,
    pub rows: Vec<Row>,
    pub cones: Vec<Cone>,
    pub rotated: Vec<RotatedCone>,
    /// Upper-triangle entries `(i ≤ j, Q_ij)` of `Q` (summed when repeated).
    pub quadratic: BTreeMap<(usize, usize), f64>,
    pub linear: Vec<f64>,
    pub constant: f64,
    /// Sets of binaries of which exactly one is 1 (for the rounding heuristic).
    pub one_hot: Vec<Vec<usize>>,
    /// Binaries branched on before all others while any is fractional (empty: none
    /// first). The transition planner branches on its contact sequence first.
    pub branch_first: Vec<usize>,
}

impl Program {
    /// Adds a variable; returns its index.
    pub fn var(&mut self, name: impl Into<String>, lower: f64, upper: f64) -> usize {
        self.names.push(name.into());
        self.lower.push(lower);
        self.upper.push(upper);
        self.binary.push(false);
        self.linear.push(0.0);
        self.names.len() - 1
    }

    pub fn binary_var(&mut self, name: impl Into<String>) -> usize {
        let v = self.var(name, 0.0, 1.0);
        self.binary[v] = true;
        v
    }

    pub fn row(&mut self, name: impl Into<String>, terms: Vec<(usize, f64)>, sense: Sense, rhs: f64) {
        let terms = terms.into_iter().filter(|t| t.1 != 0.0).collect();
        self.rows.push(Row { name: name.into(), terms, sense, rhs });
    }

    pub fn cone(&mut self, name: impl Into<String>, components: Vec<(Vec<(usize, f64)>, f64)>, radius: f64) {
        self.cones.push(Cone { name: name.into(), components, radius });
    }

    pub fn rotated_cone(&mut self, name: impl Into<String>, t: usize, y: usize, components: Vec<(Vec<(usize, f64)>, f64)>) {
        self.rotated.push(RotatedCone { name: name.into(), t, y, components });
    }

    /// Adds `weight · (Σ aₖ x_k + c)²` to the objective.
    pub fn add_square(&mut self, terms: &[(usize, f64)], c: f64, weight: f64) {
        // ½ xᵀQx holds w·aₖ·aₗ·xₖxₗ once for k = l and twice (kl and lk) otherwise: Q_kl = 2w·aₖ·aₗ.
        for (p, &(k, a)) in terms.iter().enumerate() {
            for &(l, b) in &terms[p..] {
                *self.quadratic.entry((k.min(l), k.max(l))).or_default() += 2.0 * weight * a * b;
            }
            self.linear[k] += 2.0 * weight * a * c;
        }
        self.constant += weight * c * c;
    }

    /// The objective at `x`.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let quad: f64 = self.quadratic.iter().map(|(&(i, j), q)| if i == j { 0.5 * q * x[i] * x[i] } else { q * x[i] * x[j] }).sum();
        quad + self.linear.iter().zip(x).map(|(c, x)| c * x).sum::<f64>() + self.constant
    }

    pub fn binaries(&self) -> usize {
        self.binary.iter().filter(|b| **b).count()
    }
}

/// Branch-and-bound settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchSettings {
    /// Stop when `(incumbent − bound) ≤ gap · |incumbent|`.
    pub gap: f64,
    pub max_nodes: usize,
    /// A binary within this of 0 or 1 counts as integral.
    pub integrality: f64,
}

impl Default for BranchSettings {
    fn default() -> Self {
        BranchSettings { gap: 1e-6, max_nodes: 20_000, integrality: 1e-6 }
    }
}

/// The best solution found and what proves it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MipSolution {
    #[serde(skip)]
    pub x: Vec<f64>,
    pub objective: f64,
    /// The best lower bound: `objective` is optimal within `gap` of it.
    pub bound: f64,
    /// Relative optimality gap `(objective − bound) / |objective|`.
    pub gap: f64,
    /// Branch-and-bound nodes (relaxations) solved, heuristic solves included.
    pub nodes: usize,
    /// Whether the search finished (gap within the setting) rather than hit a limit.
    pub proven: bool,
    /// Nodes whose relaxation the solver could not finish (even on a retry): set aside,
    /// their parents' bounds kept in `bound`.
    pub lost: usize,
    /// Wall time, s (not serialized: results are deterministic).
    #[serde(skip)]
    pub time: f64,
}

struct Relaxation {
    x: Vec<f64>,
    value: f64,
}

/// Interior-point tolerances of each relaxation: well inside the 1e-4 gap a search
/// closes at, looser than Clarabel's 1e-8 defaults (fewer iterations per node).
const TOL: f64 = 1e-7;

/// Solves the continuous relaxation with variable bounds `lower`, `upper`.
fn relax(p: &Program, lower: &[f64], upper: &[f64]) -> Result<Option<Relaxation>, PlannerError> {
    let n = p.names.len();
    let (mut ri, mut rj, mut rv, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut push = |terms: &[(usize, f64)], rhs: f64, b: &mut Vec<f64>| {
        let r = b.len();
        for &(j, v) in terms {
            ri.push(r);
            rj.push(j);
            rv.push(v);
        }
        b.push(rhs);
    };
    // Zero cone: equalities and fixed variables.
    for row in p.rows.iter().filter(|r| r.sense == Sense::Eq) {
        push(&row.terms, row.rhs, &mut b);
    }
    for j in 0..n {
        if lower[j] == upper[j] {
            push(&[(j, 1.0)], lower[j], &mut b);
        }
    }
    let zeros = b.len();
    for row in &p.rows {
        match row.sense {
            Sense::Le => push(&row.terms, row.rhs, &mut b),
            Sense::Ge => push(&row.terms.iter().map(|&(j, v)| (j, -v)).collect::<Vec<_>>(), -row.rhs, &mut b),
            Sense::Eq => {}
        }
    }
    for j in 0..n {
        if lower[j] == upper[j] {
            continue;
        }
        if upper[j].is_finite() {
            push(&[(j, 1.0)], upper[j], &mut b);
        }
        if lower[j].is_finite() {
            push(&[(j, -1.0)], -lower[j], &mut b);
        }
    }
    let nonneg = b.len() - zeros;
    let mut cones = vec![SupportedConeT::ZeroConeT(zeros), SupportedConeT::NonnegativeConeT(nonneg)];
    for c in &p.cones {
        // s = (r, Ax + c) = b − A_cl x  ⇒  A_cl = (0, −A), b = (r, c).
        push(&[], c.radius, &mut b);
        for (terms, k) in &c.components {
            push(&terms.iter().map(|&(j, v)| (j, -v)).collect::<Vec<_>>(), *k, &mut b);
        }
        cones.push(SupportedConeT::SecondOrderConeT(1 + c.components.len()));
    }
    for c in &p.rotated {
        // ‖(t − y, 2a)‖ ≤ t + y  ⇔  ‖a‖² ≤ t·y.
        push(&[(c.t, -1.0), (c.y, -1.0)], 0.0, &mut b);
        push(&[(c.t, -1.0), (c.y, 1.0)], 0.0, &mut b);
        for (terms, k) in &c.components {
            push(&terms.iter().map(|&(j, v)| (j, -2.0 * v)).collect::<Vec<_>>(), 2.0 * k, &mut b);
        }
        cones.push(SupportedConeT::SecondOrderConeT(2 + c.components.len()));
    }
    let a = CscMatrix::new_from_triplets(b.len(), n, ri, rj, rv);
    let (qi, qj, qv): (Vec<_>, Vec<_>, Vec<_>) = {
        let mut t = (Vec::new(), Vec::new(), Vec::new());
        for (&(i, j), &v) in &p.quadratic {
            t.0.push(i);
            t.1.push(j);
            t.2.push(v);
        }
        t
    };
    let pm = CscMatrix::new_from_triplets(n, n, qi, qj, qv);
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: TOL,
        tol_gap_rel: TOL,
        tol_feas: TOL,
        tol_ktratio: 1e-5,
        presolve_enable: false,
        ..DefaultSettings::default()
    };
    // A solve that stalls (InsufficientProgress: measured on some of the step climb's
    // family) is tried once more with ten times the regularization and more iterations.
    let retry = DefaultSettings { static_regularization_constant: 1e-7, max_iter: 400, equilibrate_max_iter: 30, ..settings.clone() };
    let mut last = String::new();
    for settings in [settings, retry] {
        let mut solver = DefaultSolver::new(&pm, &p.linear, &a, &b, &cones, settings).map_err(|e| PlannerError::Relaxation(format!("{e:?}")))?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                let x = solver.solution.x.clone();
                return Ok(Some(Relaxation { value: p.objective(&x), x }));
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => return Ok(None),
            other => last = format!("{other:?}"),
        }
    }
    Err(PlannerError::Relaxation(last))
}

struct Node {
    bound: f64,
    depth: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    x: Vec<f64>,
}

impl PartialEq for Node {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == std::cmp::Ordering::Equal
    }
}
impl Eq for Node {}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Node {
    /// Max-heap order: the lowest bound first, then the deepest.
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.bound.total_cmp(&self.bound).then(self.depth.cmp(&o.depth))
    }
}

/// `p`'s continuous relaxation (binaries in [0, 1]): its value, a lower bound, and its
/// solution.
pub fn relaxation(p: &Program) -> Result<(f64, Vec<f64>), PlannerError> {
    relax(p, &p.lower, &p.upper)?.map(|r| (r.value, r.x)).ok_or(PlannerError::ProgramInfeasible)
}

/// Solves `p` to proven optimality (within `settings.gap`) by branch-and-bound.
pub fn solve(p: &Program, settings: &BranchSettings) -> Result<MipSolution, PlannerError> {
    solve_from(p, settings, None)
}

/// [`solve`] starting from an incumbent: a feasible point of `p` (integral) and its
/// objective, which prunes every node whose bound it beats from the start.
pub fn solve_from(p: &Program, settings: &BranchSettings, incumbent: Option<(f64, Vec<f64>)>) -> Result<MipSolution, PlannerError> {
    let started = Instant::now();
    let tol = settings.integrality;
    let mut nodes = 0usize;
    let mut best: Option<(f64, Vec<f64>)> = incumbent;
    let fractional = |x: &[f64]| -> Option<usize> {
        // The binary with the largest value among those not yet integral.
        // (Most-fractional and first-index branching were no better here.)
        let open = |j: &usize| p.binary[*j] && x[*j] > tol && x[*j] < 1.0 - tol;
        p.branch_first.iter().copied().filter(open).max_by(|&a, &b| x[a].total_cmp(&x[b])).or_else(|| (0..x.len()).filter(open).max_by(|&a, &b| x[a].total_cmp(&x[b])))
    };
    let close = |best: &Option<(f64, Vec<f64>)>, bound: f64| best.as_ref().is_some_and(|(v, _)| v - bound <= settings.gap * v.abs().max(1e-9));

    let root = relax(p, &p.lower, &p.upper)?;
    nodes += 1;
    let Some(root) = root else { return Err(PlannerError::ProgramInfeasible) };
    let mut heap = BinaryHeap::new();
    let round = |x: &[f64], lower: &[f64], upper: &[f64], nodes: &mut usize, best: &mut Option<(f64, Vec<f64>)>| -> Result<(), PlannerError> {
        // Rounding heuristic: the largest binary of each one-hot group to 1, the rest to 0.
        let (mut lo, mut hi) = (lower.to_vec(), upper.to_vec());
        for g in &p.one_hot {
            let pick = *g.iter().filter(|&&j| upper[j] > 0.5).max_by(|&&a, &&b| x[a].total_cmp(&x[b])).unwrap_or(&g[0]);
            for &j in g {
                let v = if j == pick { 1.0 } else { 0.0 };
                lo[j] = v;
                hi[j] = v;
            }
        }
        for j in 0..x.len() {
            if p.binary[j] && lo[j] != hi[j] {
                let v = x[j].round();
                lo[j] = v;
                hi[j] = v;
            }
        }
        *nodes += 1;
        // (A heuristic: a solve the solver cannot finish is no incumbent, not a failure.)
        if let Ok(Some(r)) = relax(p, &lo, &hi) {
            if best.as_ref().is_none_or(|(v, _)| r.value < *v) {
                *best = Some((r.value, r.x));
            }
        }
        Ok(())
    };
    if fractional(&root.x).is_none() {
        best = Some((root.value, root.x.clone()));
    } else if best.is_some() {
        heap.push(Node { bound: root.value, depth: 0, lower: p.lower.clone(), upper: p.upper.clone(), x: root.x });
    } else {
        round(&root.x, &p.lower, &p.upper, &mut nodes, &mut best)?;
        heap.push(Node { bound: root.value, depth: 0, lower: p.lower.clone(), upper: p.upper.clone(), x: root.x });
    }
    let mut bound = root.value;
    // Until an incumbent exists, dive: the deepest node first ("1" children on top);
    // then best bound first.
    let mut stack: Vec<Node> = Vec::new();
    let mut since_rounding = 0usize;
    let (mut lost, mut lost_bound) = (0usize, f64::INFINITY);
    let mut pruned_bound = f64::INFINITY;
    let mut closed = false;
    if best.is_none() {
        stack.extend(heap.pop());
    }
    loop {
        let node = if best.is_none() {
            match stack.pop() {
                Some(n) => n,
                None => break,
            }
        } else {
            heap.extend(stack.drain(..));
            match heap.pop() {
                Some(n) => n,
                None => break,
            }
        };
        bound = node.bound;
        if close(&best, node.bound) {
            heap.clear();
            closed = true;
            break;
        }
        if nodes >= settings.max_nodes {
            heap.push(node);
            break;
        }
        let j = fractional(&node.x).expect("only fractional nodes are queued");
        let mut children = Vec::new();
        // Both children's relaxations at once, on two threads.
        let bounds = [1.0, 0.0].map(|value| {
            let (mut lo, mut hi) = (node.lower.clone(), node.upper.clone());
            lo[j] = value;
            hi[j] = value;
            (value, lo, hi)
        });
        let solved: Vec<Result<Option<Relaxation>, PlannerError>> = std::thread::scope(|scope| {
            let handles: Vec<_> = bounds.iter().map(|(_, lo, hi)| scope.spawn(move || relax(p, lo, hi))).collect();
            handles.into_iter().map(|h| h.join().expect("a relaxation thread panicked")).collect()
        });
        nodes += 2;
        for ((value, lo, hi), r) in bounds.into_iter().zip(solved) {
            let r = match r {
                // A child whose relaxation the solver cannot finish is set aside: its
                // subtree's bound is at least its parent's, which the result keeps.
                Err(PlannerError::Relaxation(_)) => {
                    lost += 1;
                    lost_bound = lost_bound.min(node.bound);
                    continue;
                }
                r => r?,
            };
            let Some(r) = r else { continue };
            if best.as_ref().is_some_and(|(v, _)| r.value >= *v - settings.gap * v.abs().max(1e-9)) {
                // Pruned within the gap: its subtree is bounded by its relaxation.
                pruned_bound = pruned_bound.min(r.value.max(node.bound));
                continue;
            }
            if fractional(&r.x).is_none() {
                if best.as_ref().is_none_or(|(v, _)| r.value < *v) {
                    best = Some((r.value, r.x));
                }
            } else {
                // The rounding heuristic on every fourth "1" child.
                since_rounding += 1;
                if value == 1.0 && since_rounding >= 4 {
                    since_rounding = 0;
                    round(&r.x, &lo, &hi, &mut nodes, &mut best)?;
                }
                children.push(Node { bound: r.value.max(node.bound), depth: node.depth + 1, lower: lo, upper: hi, x: r.x });
            }
        }
        // The "1" child ends on top of the stack.
        children.reverse();
        if best.is_none() {
            stack.extend(children);
        } else {
            heap.extend(children);
        }
    }
    heap.extend(stack);
    let time = started.elapsed().as_secs_f64();
    let Some((objective, x)) = best else {
        return if heap.is_empty() { Err(PlannerError::ProgramInfeasible) } else { Err(PlannerError::NodeLimit { nodes, time }) };
    };
    // With the heap empty every subtree was searched, found infeasible, or pruned within
    // the gap (bounded by its relaxation) — unless the search stopped at a node that
    // closed the gap, whose bound is then the least left.
    let bound = if heap.is_empty() { if closed { bound.min(objective) } else { pruned_bound.min(objective) } } else { heap.iter().map(|n| n.bound).fold(f64::INFINITY, f64::min).min(objective) }.min(lost_bound);
    let gap = (objective - bound).max(0.0) / objective.abs().max(1e-9);
    Ok(MipSolution { x, objective, bound, gap, nodes, lost, proven: (heap.is_empty() && lost == 0) || gap <= settings.gap, time })
}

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn squares_expand_to_the_quadratic_form() {
        let mut p = Program::default();
        let x = p.var("x", -10.0, 10.0);
        let y = p.var("y", -10.0, 10.0);
        p.add_square(&[(x, 1.0), (y, -2.0)], 0.5, 3.0);
        for (a, b) in [(0.3, -1.2), (2.0, 4.0), (-1.0, 0.0)] {
            let want = 3.0 * (a - 2.0 * b + 0.5f64).powi(2);
            assert!((p.objective(&[a, b]) - want).abs() < 1e-12);
        }
    }

    /// A knapsack-like program whose optimum is known by enumeration.
    #[test]
    fn branch_and_bound_matches_enumeration() {
        let mut p = Program::default();
        let w = [0.3, 0.7, 0.45, 0.2, 0.9, 0.55];
        let xs: Vec<usize> = (0..6).map(|i| p.binary_var(format!("b{i}"))).collect();
        let t = p.var("t", -5.0, 5.0);
        // Minimize (Σ wᵢ bᵢ − 1.3)² + 0.1 t² − 0.05 t, with Σ bᵢ ≤ 3 and ‖(t, b0)‖ ≤ 2.
        p.add_square(&xs.iter().zip(w).map(|(&x, w)| (x, w)).collect::<Vec<_>>(), -1.3, 1.0);
        p.add_square(&[(t, 1.0)], 0.0, 0.1);
        p.linear[t] -= 0.05;
        p.row("card", xs.iter().map(|&x| (x, 1.0)).collect(), Sense::Le, 3.0);
        p.cone("ball", vec![(vec![(t, 1.0)], 0.0), (vec![(xs[0], 1.0)], 0.0)], 2.0);
        let sol = solve(&p, &BranchSettings::default()).unwrap();
        let mut best = f64::INFINITY;
        for mask in 0..64u32 {
            if mask.count_ones() > 3 {
                continue;
            }
            let s: f64 = (0..6).filter(|i| mask >> i & 1 == 1).map(|i| w[i]).sum();
            let tv: f64 = 0.25; // argmin of 0.1 t² − 0.05 t, inside the ball
            best = best.min((s - 1.3).powi(2) + 0.1 * tv * tv - 0.05 * tv);
        }
        assert!((sol.objective - best).abs() < 1e-6, "{} vs {best}", sol.objective);
        assert!(sol.proven && sol.gap <= 1e-6);
        assert!(sol.bound <= sol.objective + 1e-9);
    }

    #[test]
    fn an_infeasible_program_says_so() {
        let mut p = Program::default();
        let a = p.binary_var("a");
        let b = p.binary_var("b");
        p.row("both", vec![(a, 1.0), (b, 1.0)], Sense::Ge, 1.5);
        p.row("one", vec![(a, 1.0), (b, 1.0)], Sense::Le, 1.2);
        assert!(matches!(solve(&p, &BranchSettings::default()), Err(PlannerError::ProgramInfeasible)));
    }
}
