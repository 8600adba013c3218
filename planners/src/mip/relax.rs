//! A node's continuous relaxation, solved by Clarabel, in two ways:
//!
//! - [`relax`]: the program assembled and a solver set up for this node alone (a fixed
//!   variable is a row of the zero cone), as every node was solved before the kept
//!   solvers;
//! - [`KeptSolver`]: one solver set up once for the root's structure and kept (its
//!   equilibration, its KKT matrix's ordering and symbolic factorization), each node
//!   written into it by Clarabel's data updates (`update_A`/`update_b`/`update_q`/
//!   `update_P`, presolve off). A binary the node fixes to `v` is substituted: its
//!   column leaves `A` and `P` (its bound rows stay, so it stays a bounded, decoupled
//!   variable), `b` and `q` take its value; a bound the node moves only rewrites its
//!   row's `b`.
//!
//! A kept solver also solves other programs of its root's structure
//! ([`KeptSolver::solve_like`]: the same variables, the same terms in every row and
//! cone, the same finite bounds; other values), all its data rewritten: the strategies
//! of one posture problem, each its own convex program ([`super::Resolver`]).
//!
//! Both solve the same program to the same tolerances; their optima agree within them,
//! not bit for bit (different scalings).

use super::{Program, Sense};
use crate::PlannerError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// A relaxation's optimum: the point and the program's objective there.
pub(crate) struct Relaxation {
    pub(crate) x: Vec<f64>,
    pub(crate) value: f64,
}

/// Interior-point tolerances of each relaxation. Clarabel stops when its duality gap is
/// within `tol_gap_abs`, or within `tol_gap_rel` of its objective; its objective has no
/// constant `c₀`, so where `c₀` is large (a goal's `w ‖p − g‖²` expanded, g a metre or
/// two away, w 100: c₀ ≈ 1242 for the obstacle climb's posture plan, its optimum 0.35)
/// a relative gap of its own means an absolute one `|c₀|` times larger. The relative
/// tolerance is therefore scaled by `1 / max(1, |c₀|)`: a gap of about `TOL` in
/// objective units, well inside the 1e-4 relative gap a search closes at. (Unscaled, the
/// obstacle plan's nodes stopped 1.2e-4 from their optima; 1e-6 was tried then and a
/// proof went wrong by 1e-4, its bound above the true optimum.)
const TOL: f64 = 1e-7;

/// The gap an AlmostSolved relaxation (Clarabel's reduced tolerances, taken when it
/// stalls short of `TOL`) may end with, scaled the same way: 1e-5 in objective units,
/// a tenth of the 1e-4 relative gap of a 0.1 objective.
const REDUCED_TOL: f64 = 1e-5;

fn settings(p: &Program) -> DefaultSettings<f64> {
    DefaultSettings {
        verbose: false,
        tol_gap_abs: TOL,
        tol_gap_rel: TOL / p.constant.abs().max(1.0),
        reduced_tol_gap_abs: REDUCED_TOL,
        reduced_tol_gap_rel: REDUCED_TOL / p.constant.abs().max(1.0),
        tol_feas: TOL,
        tol_ktratio: 1e-5,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        ..DefaultSettings::default()
    }
}

/// Without iterative refinement of the KKT solves: the same termination tests (on the
/// true residuals), each iteration ~25 % cheaper. Measured on the step climb's family
/// (a strategy's program: 144 variables, 12 iterations): 2.2 ms a solve against 3.0 ms,
/// the optima within 1e-8; but the obstacle climb's whole relaxation stalls
/// (InsufficientProgress) without it. So only for the strategies' solvers, whose stalls
/// are solved again with it ([`KeptSolver::solve_like`]'s fallback).
fn unrefined_settings(p: &Program) -> DefaultSettings<f64> {
    DefaultSettings { iterative_refinement_enable: false, ..settings(p) }
}

/// A solve that stalls (InsufficientProgress: measured on some of the step climb's
/// family) is tried once more with ten times the regularization and more iterations.
fn retry_settings(p: &Program) -> DefaultSettings<f64> {
    DefaultSettings { static_regularization_constant: 1e-7, max_iter: 400, equilibrate_max_iter: 30, ..settings(p) }
}

/// The program in Clarabel's form, `min ½xᵀPx + qᵀx` s.t. `b − Ax ∈ K`, for variable
/// bounds `lower`, `upper`.
struct Assembled {
    pm: CscMatrix<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    /// Per variable: its `x ≤ u` and `−x ≤ −l` rows, if it has them.
    upper_row: Vec<Option<usize>>,
    lower_row: Vec<Option<usize>>,
}

/// With `keep`, only the rows it marks (a reduced program: see [`super::Resolver`]).
fn assemble(p: &Program, lower: &[f64], upper: &[f64], keep: Option<&[bool]>) -> Assembled {
    let n = p.names.len();
    let kept = |r: usize| keep.is_none_or(|k| k[r]);
    let (mut ri, mut rj, mut rv, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut push = |terms: &[(usize, f64)], rhs: f64, b: &mut Vec<f64>| {
        let r = b.len();
        for &(j, v) in terms {
            ri.push(r);
            rj.push(j);
            rv.push(v);
        }
        b.push(rhs);
        r
    };
    // Zero cone: equalities and fixed variables.
    for (_, row) in p.rows.iter().enumerate().filter(|(r, row)| row.sense == Sense::Eq && kept(*r)) {
        push(&row.terms, row.rhs, &mut b);
    }
    for j in 0..n {
        if lower[j] == upper[j] {
            push(&[(j, 1.0)], lower[j], &mut b);
        }
    }
    let zeros = b.len();
    for (_, row) in p.rows.iter().enumerate().filter(|(r, _)| kept(*r)) {
        match row.sense {
            Sense::Le => _ = push(&row.terms, row.rhs, &mut b),
            Sense::Ge => _ = push(&row.terms.iter().map(|&(j, v)| (j, -v)).collect::<Vec<_>>(), -row.rhs, &mut b),
            Sense::Eq => {}
        }
    }
    let (mut upper_row, mut lower_row) = (vec![None; n], vec![None; n]);
    for j in 0..n {
        if lower[j] == upper[j] {
            continue;
        }
        if upper[j].is_finite() {
            upper_row[j] = Some(push(&[(j, 1.0)], upper[j], &mut b));
        }
        if lower[j].is_finite() {
            lower_row[j] = Some(push(&[(j, -1.0)], -lower[j], &mut b));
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
    let (mut qi, mut qj, mut qv) = (Vec::new(), Vec::new(), Vec::new());
    for (&(i, j), &v) in &p.quadratic {
        qi.push(i);
        qj.push(j);
        qv.push(v);
    }
    let pm = CscMatrix::new_from_triplets(n, n, qi, qj, qv);
    Assembled { pm, a, b, cones, upper_row, lower_row }
}

/// What one solve ended with.
enum Outcome {
    Solved(Vec<f64>),
    Infeasible,
    Failed(String),
}

fn outcome(solver: &DefaultSolver<f64>) -> Outcome {
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Outcome::Solved(solver.solution.x.clone()),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Outcome::Infeasible,
        other => Outcome::Failed(format!("{other:?}")),
    }
}

/// Solves the continuous relaxation with variable bounds `lower`, `upper`, setting a
/// solver up for it alone.
/// Its interior-point iterations are added to `iterations` (retries included).
pub(crate) fn relax(p: &Program, lower: &[f64], upper: &[f64], iterations: &mut u64) -> Result<Option<Relaxation>, PlannerError> {
    relax_rows(p, lower, upper, None, iterations)
}

/// [`relax`] of the program reduced to the rows `keep` marks (all without it).
pub(crate) fn relax_rows(p: &Program, lower: &[f64], upper: &[f64], keep: Option<&[bool]>, iterations: &mut u64) -> Result<Option<Relaxation>, PlannerError> {
    let d = assemble(p, lower, upper, keep);
    let mut last = String::new();
    for settings in [settings(p), retry_settings(p)] {
        let mut solver = DefaultSolver::new(&d.pm, &p.linear, &d.a, &d.b, &d.cones, settings).map_err(|e| PlannerError::Relaxation(format!("{e:?}")))?;
        solver.solve();
        *iterations += u64::from(solver.info.iterations);
        match outcome(&solver) {
            Outcome::Solved(x) => return Ok(Some(Relaxation { value: p.objective(&x), x })),
            Outcome::Infeasible => return Ok(None),
            Outcome::Failed(why) => last = why,
        }
    }
    Err(PlannerError::Relaxation(last))
}

/// One Clarabel solver kept across the nodes of a search (see the module's text).
pub(crate) struct KeptSolver {
    solver: DefaultSolver<f64>,
    root: Assembled,
    root_lower: Vec<f64>,
    root_upper: Vec<f64>,
    /// The rows it was set up with (all without it).
    keep: Option<Vec<bool>>,
    /// Whether its solves refine their KKT solutions ([`unrefined_settings`]).
    refine: bool,
    /// Per variable: the entries of `P`'s upper triangle in its row or column, as
    /// (index into `P`'s values, the other variable).
    p_entries: Vec<Vec<(usize, usize)>>,
    /// Whether the data in the solver is not the root's (the last node changed it).
    dirty: bool,
    /// Programs [`KeptSolver::solve_like`] wrote into this solver's data.
    pub(crate) rewritten: usize,
    /// Interior-point iterations of every solve it made (those it left to [`relax`]
    /// included).
    pub(crate) iterations: u64,
}

impl KeptSolver {
    /// A solver for `p` with its own bounds (the search's root).
    pub(crate) fn new(p: &Program) -> Result<KeptSolver, PlannerError> {
        KeptSolver::with_rows(p, None, true)
    }

    /// A solver for `p` reduced to the rows `keep` marks (all without it), without
    /// iterative refinement unless `refine` ([`unrefined_settings`]); the programs it
    /// solves like `p` ([`KeptSolver::solve_like`]) are reduced alike.
    pub(crate) fn with_rows(p: &Program, keep: Option<Vec<bool>>, refine: bool) -> Result<KeptSolver, PlannerError> {
        let root = assemble(p, &p.lower, &p.upper, keep.as_deref());
        let settings = if refine { settings(p) } else { unrefined_settings(p) };
        let solver = DefaultSolver::new(&root.pm, &p.linear, &root.a, &root.b, &root.cones, settings).map_err(|e| PlannerError::Relaxation(format!("{e:?}")))?;
        let n = p.names.len();
        let mut p_entries = vec![Vec::new(); n];
        for col in 0..n {
            for k in root.pm.colptr[col]..root.pm.colptr[col + 1] {
                let row = root.pm.rowval[k];
                p_entries[col].push((k, row));
                if row != col {
                    p_entries[row].push((k, col));
                }
            }
        }
        Ok(KeptSolver { solver, root, root_lower: p.lower.clone(), root_upper: p.upper.clone(), keep, refine, p_entries, dirty: false, rewritten: 0, iterations: 0 })
    }

    /// The optimum of `q`'s relaxation, a program of the root's structure (its
    /// assembled `A` and `P` of the root's sparsity, the same cones and bound rows), by
    /// rewriting all the solver's data; a program of another structure, or one the kept
    /// solver stalls on, is solved by [`relax`].
    pub(crate) fn solve_like(&mut self, q: &Program) -> Result<Option<Relaxation>, PlannerError> {
        let keep = self.keep.as_deref();
        let d = assemble(q, &q.lower, &q.upper, keep);
        let r = &self.root;
        let same = d.a.colptr == r.a.colptr && d.a.rowval == r.a.rowval && d.pm.colptr == r.pm.colptr && d.pm.rowval == r.pm.rowval && d.cones == r.cones && d.upper_row == r.upper_row && d.lower_row == r.lower_row;
        if !same {
            return relax_rows(q, &q.lower, &q.upper, keep, &mut self.iterations);
        }
        self.dirty = true; // (the root's data is not in the solver any more)
        self.rewritten += 1;
        let s = &mut self.solver;
        let err = |e| PlannerError::Relaxation(format!("data update: {e:?}"));
        s.update_A(&d.a.nzval).map_err(err)?;
        s.update_P(&d.pm.nzval).map_err(err)?;
        s.update_q(&q.linear).map_err(err)?;
        s.update_b(&d.b).map_err(err)?;
        s.solve();
        self.iterations += u64::from(s.info.iterations);
        // Unrefined, only a full solve is taken: one at Clarabel's reduced tolerances
        // (AlmostSolved) is solved again, refined.
        let almost = !self.refine && s.solution.status == SolverStatus::AlmostSolved;
        match outcome(s) {
            Outcome::Solved(_) if almost => relax_rows(q, &q.lower, &q.upper, self.keep.as_deref(), &mut self.iterations),
            Outcome::Solved(x) => Ok(Some(Relaxation { value: q.objective(&x), x })),
            Outcome::Infeasible => Ok(None),
            Outcome::Failed(_) => relax_rows(q, &q.lower, &q.upper, self.keep.as_deref(), &mut self.iterations),
        }
    }

    /// The relaxation with bounds `lower`, `upper`. A node whose bounds this solver's
    /// structure cannot express (a bound the root did not have) is solved by [`relax`];
    /// so is one the kept solver stalls on (with its retry settings).
    pub(crate) fn solve(&mut self, p: &Program, lower: &[f64], upper: &[f64]) -> Result<Option<Relaxation>, PlannerError> {
        let r = &self.root;
        let (mut av, mut b, mut q, mut pv) = (r.a.nzval.clone(), r.b.clone(), p.linear.clone(), r.pm.nzval.clone());
        let (mut fixed, mut changed) = (Vec::new(), false);
        for j in 0..lower.len() {
            let (lo, hi) = (lower[j], upper[j]);
            if lo == self.root_lower[j] && hi == self.root_upper[j] {
                continue;
            }
            changed = true;
            if self.root_lower[j] == self.root_upper[j] {
                return relax_rows(p, lower, upper, self.keep.as_deref(), &mut self.iterations);
            }
            if lo == hi {
                // Substituted: its column out of A (but for its bound rows) and P.
                for k in r.a.colptr[j]..r.a.colptr[j + 1] {
                    let row = r.a.rowval[k];
                    if Some(row) == r.upper_row[j] || Some(row) == r.lower_row[j] {
                        continue;
                    }
                    b[row] -= av[k] * lo;
                    av[k] = 0.0;
                }
                for &(k, other) in &self.p_entries[j] {
                    if other != j {
                        q[other] += pv[k] * lo;
                    }
                    pv[k] = 0.0;
                }
                q[j] = 0.0;
                fixed.push((j, lo));
                continue;
            }
            match (hi == self.root_upper[j], r.upper_row[j]) {
                (true, _) => {}
                (false, Some(row)) => b[row] = hi,
                (false, None) => return relax_rows(p, lower, upper, self.keep.as_deref(), &mut self.iterations),
            }
            match (lo == self.root_lower[j], r.lower_row[j]) {
                (true, _) => {}
                (false, Some(row)) => b[row] = -lo,
                (false, None) => return relax_rows(p, lower, upper, self.keep.as_deref(), &mut self.iterations),
            }
        }
        if changed || self.dirty {
            // Dirty until every update is in (one that fails leaves the data mixed).
            self.dirty = true;
            let s = &mut self.solver;
            let err = |e| PlannerError::Relaxation(format!("data update: {e:?}"));
            s.update_A(&av).map_err(err)?;
            s.update_P(&pv).map_err(err)?;
            s.update_q(&q).map_err(err)?;
            s.update_b(&b).map_err(err)?;
            self.dirty = changed;
        }
        self.solver.solve();
        self.iterations += u64::from(self.solver.info.iterations);
        match outcome(&self.solver) {
            Outcome::Solved(mut x) => {
                for (j, v) in fixed {
                    x[j] = v;
                }
                Ok(Some(Relaxation { value: p.objective(&x), x }))
            }
            Outcome::Infeasible => Ok(None),
            Outcome::Failed(_) => relax_rows(p, lower, upper, self.keep.as_deref(), &mut self.iterations),
        }
    }
}
