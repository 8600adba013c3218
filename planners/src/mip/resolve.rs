//! One Clarabel solver for many convex programs of one structure, their lazy rows
//! generated as solutions need them (issue 18).
//!
//! The programs: the same variables, the same terms in every row and cone, the same
//! finite bounds, other values (the strategies of one posture problem, each its own
//! convex program). The solver is set up once (its equilibration, its KKT matrix's
//! ordering and symbolic factorization) for the first, every later one written into it
//! by data updates ([`super::relax::KeptSolver::solve_like`]).
//!
//! Most of a posture program's rows are its reachable boxes and step bounds
//! ([`super::Row::lazy`]), and few solutions touch them: on the step climb's family,
//! 6-8 of the 1,068 box rows hold with equality at a strategy's optimum, none of the 288
//! step rows. So the solver holds every eager row and only the lazy rows the programs
//! so far needed, found by constraint generation: a solution that violates a lazy row
//! left out is set aside, the rows it violates or nearly meets join, and the program is
//! solved again by a solver set up for the grown rows, until none is violated. On the
//! step climb's family the rows grow a few times over a problem's ten proposals, to
//! ~250-400 of 1,536 (fewer times when seeded with rows similar programs needed:
//! [`Resolver::seeded`]).
//!
//! Exact, not a heuristic: the reduced program is a relaxation of the whole one (fewer
//! rows), so its optimum, once it meets every row left out, is the whole program's.
//! A reduced program without a solution means the whole one has none.
//!
//! Deterministic: a program's solution depends on the programs the solver solved before
//! it (which rows it holds, which program its solver was set up for), so the same
//! programs in the same order give the same solutions bit for bit; those of another
//! order agree within the interior-point tolerance.

use super::relax::{relax_rows, KeptSolver, Relaxation};
use super::{MipSolution, Program, Sense};
use crate::PlannerError;

/// A lazy row counts as violated when it misses by more than this, times
/// `max(1, |rhs|)`: Clarabel's own feasibility tolerance on the rows it has (see
/// `relax::TOL`).
const VIOLATION: f64 = 1e-7;

/// A lazy row whose slack at a solution is below this (in the row's units: metres or
/// radians in the posture program) joins the rows kept when any row is added, so that
/// the next programs, a little different, find it already in. Only a heuristic: which
/// rows are kept changes no optimum.
const NEAR: f64 = 0.02;

pub struct Resolver {
    /// Set up for `keep` (none before the first program, or after `keep` grew).
    kept: Option<KeptSolver>,
    /// The rows it solves with: every eager row, and the lazy rows the programs so far
    /// needed.
    keep: Vec<bool>,
    /// Interior-point iterations and programs rewritten of the solvers set aside.
    iterations: u64,
    rewritten: usize,
    /// How many times `keep` grew.
    grown: usize,
}

impl Resolver {
    /// A solver for programs of `p`'s structure (set up at the first).
    pub fn new(p: &Program) -> Resolver {
        Resolver::seeded(p, &[])
    }

    /// As [`Resolver::new`], holding from the start the lazy rows `seed` (indices into
    /// `p.rows`; those out of range ignored): the rows a similar program's solution met
    /// or nearly met ([`near_lazy_rows`]), so that the first programs need not find them.
    pub fn seeded(p: &Program, seed: &[usize]) -> Resolver {
        let mut keep: Vec<bool> = p.rows.iter().map(|r| !r.lazy).collect();
        for &r in seed {
            if let Some(k) = keep.get_mut(r) {
                *k = true;
            }
        }
        Resolver { kept: None, keep, iterations: 0, rewritten: 0, grown: 0 }
    }

    /// The optimum of `p`'s continuous relaxation (`p` itself when it has no binaries),
    /// every lazy row met: a solution proven by its own bound, or
    /// [`PlannerError::ProgramInfeasible`]. A program of another structure is solved by
    /// solvers of its own (with all its rows if it has another number of rows).
    pub fn solve(&mut self, p: &Program) -> Result<MipSolution, PlannerError> {
        if p.binaries() > 0 {
            return Err(PlannerError::Relaxation(format!("a program of {} binaries given to a convex programs' solver", p.binaries())));
        }
        let started = std::time::Instant::now();
        let before = self.iterations();
        let r = if p.rows.len() != self.keep.len() {
            relax_rows(p, &p.lower, &p.upper, None, &mut self.iterations)?
        } else {
            loop {
                let kept = match &mut self.kept {
                    Some(k) => k,
                    None => self.kept.insert(KeptSolver::with_rows(p, Some(self.keep.clone()), false)?),
                };
                let before = kept.rewritten;
                let solved = kept.solve_like(p)?;
                if kept.rewritten == before {
                    // Another structure (solved by a solver of its own): its rows are
                    // generated apart, the kept solver and its rows left as they are.
                    break self.apart(p, solved)?;
                }
                let Some(r) = solved else { break None };
                if !add_needed(p, &r.x, &mut self.keep) {
                    break Some(r);
                }
                // Set aside; a solver for the grown rows is set up for this program.
                let old = self.kept.take().expect("solved by it");
                self.iterations += old.iterations;
                self.rewritten += old.rewritten;
                self.grown += 1;
            }
        };
        let r: Relaxation = r.ok_or(PlannerError::ProgramInfeasible)?;
        let iterations = self.iterations() - before;
        Ok(MipSolution { objective: r.value, bound: r.value, gap: 0.0, nodes: 1, proven: true, lost: 0, iterations, time: started.elapsed().as_secs_f64(), x: r.x })
    }

    /// Generates the lazy rows of `p`, a program of another structure than the kept
    /// solver's, from `solved` (its solve with the kept rows), each round by a solver of
    /// its own.
    fn apart(&mut self, p: &Program, mut solved: Option<Relaxation>) -> Result<Option<Relaxation>, PlannerError> {
        let mut keep = self.keep.clone();
        loop {
            let Some(r) = solved else { return Ok(None) };
            if !add_needed(p, &r.x, &mut keep) {
                return Ok(Some(r));
            }
            solved = relax_rows(p, &p.lower, &p.upper, Some(&keep), &mut self.iterations)?;
        }
    }

    fn iterations(&self) -> u64 {
        self.iterations + self.kept.as_ref().map_or(0, |k| k.iterations)
    }

    /// How many solves were made in a kept solver's data (of its structure; the first
    /// on a solver set up for it counts too, and each solve again after the rows grew),
    /// not by one set up for a program of another structure.
    pub fn rewritten(&self) -> usize {
        self.rewritten + self.kept.as_ref().map_or(0, |k| k.rewritten)
    }

    /// How many times a program needed lazy rows the solver did not have (each time a
    /// solver set up anew with them).
    pub fn grown(&self) -> usize {
        self.grown
    }

    /// How many of a program's rows it solves with.
    pub fn rows(&self) -> usize {
        self.keep.iter().filter(|k| **k).count()
    }
}

/// The lazy rows of `p` that `x` meets within [`NEAR`] (or violates): its active set
/// among them, widened, to seed a solver of similar programs ([`Resolver::seeded`]).
pub fn near_lazy_rows(p: &Program, x: &[f64]) -> Vec<usize> {
    (0..p.rows.len()).filter(|&r| p.rows[r].lazy && slack(p, r, x) < NEAR).collect()
}

/// Row `r`'s slack at `x` (negative: violated; an equality's, minus its miss).
fn slack(p: &Program, r: usize, x: &[f64]) -> f64 {
    let row = &p.rows[r];
    let ax: f64 = row.terms.iter().map(|&(j, v)| v * x[j]).sum();
    match row.sense {
        Sense::Le => row.rhs - ax,
        Sense::Ge => ax - row.rhs,
        Sense::Eq => -(ax - row.rhs).abs(),
    }
}

/// Marks in `keep` the lazy rows `x` violates and, if any, those it nearly meets (see
/// [`NEAR`]); whether it violated any.
fn add_needed(p: &Program, x: &[f64], keep: &mut [bool]) -> bool {
    let out: Vec<(usize, f64)> = (0..p.rows.len()).filter(|&r| !keep[r]).map(|r| (r, slack(p, r, x))).collect();
    let violated = out.iter().any(|&(r, s)| s < -VIOLATION * p.rows[r].rhs.abs().max(1.0));
    if violated {
        for (r, s) in out {
            if s < NEAR {
                keep[r] = true;
            }
        }
    }
    violated
}
