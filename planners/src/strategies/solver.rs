//! One problem's strategies on one kept Clarabel solver (issue 18).
//!
//! With every region chosen, two strategies' programs differ only in the values of their
//! feet's region rows: each foot has as many as its widest reachable region needs
//! ([`PostureProblem::strategy_program`]), with the same terms. So
//! - the program is built once and each next strategy's region rows written into it
//!   ([`PostureProblem::write_strategy`]; the reachable boxes and step rows, most of the
//!   program, are not built again);
//! - a solver set up for one strategy's program solves every other by rewriting its data
//!   ([`Resolver`]): the setup (equilibration, the KKT matrix's ordering and symbolic
//!   factorization, and the assembly before it) once a thread, not once a strategy;
//! - the solver holds only the lazy rows (reachable boxes, step bounds) the strategies
//!   so far needed, generated as they need them, starting from those the proposals' own
//!   plans met (a dataset's [`super::Sample::active`]): ~250-400 of the 1,536 rows on
//!   the step climb's family;
//! - without iterative refinement (see `mip::relax`).
//!
//! Measured on the step climb's family (6 rounds, 144 variables; `cargo bench -p sim
//! --bench strategies`, its line "a strategy's convex program", one thread, the ten
//! nearest strategies of each of 40 problems): 7.5 ms a strategy set up alone with every
//! row (12 interior-point iterations); 2.3 ms on one seeded solver a problem (the rows
//! grew 86 times in 400 strategies, each time the strategy solved again by a solver set
//! up anew; 188 times unseeded, 2.5 ms). Half of a solve is now qdldl's factorization:
//! each round's 24 variables couple to the next's through the boxes, so the KKT system
//! factors as a block band, which no row left out thins.

use crate::mip::{Program, Resolver};
use crate::posture::{Layout, PosturePlan, PostureProblem, PostureSettings, Strategy};
use crate::PlannerError;

/// Solves the strategies of one posture problem, each its own convex program.
pub struct StrategySolver<'a> {
    problem: &'a PostureProblem,
    settings: &'a PostureSettings,
    resolver: Resolver,
    /// The last strategy's program, rewritten for each next one
    /// ([`PostureProblem::write_strategy`]).
    prog: Program,
    lay: Layout,
}

impl<'a> StrategySolver<'a> {
    /// A solver for the programs of `first`'s structure (every strategy's of this
    /// problem). A strategy's plan depends on the strategies the solver solved before
    /// (which rows it holds, which its setup was for): the same strategies in the same
    /// order give the same plans bit for bit, another order the same within the
    /// interior-point tolerance.
    pub fn new(problem: &'a PostureProblem, settings: &'a PostureSettings, first: &Strategy) -> Result<Self, PlannerError> {
        StrategySolver::seeded(problem, settings, first, &[])
    }

    /// As [`StrategySolver::new`], holding from the start the lazy rows named `seed`
    /// (a dataset's [`super::Sample::active`]; names this problem's programs do not have
    /// are ignored).
    pub fn seeded(problem: &'a PostureProblem, settings: &'a PostureSettings, first: &Strategy, seed: &[&str]) -> Result<Self, PlannerError> {
        let (prog, lay) = problem.strategy_program(settings, first)?;
        let rows = if seed.is_empty() {
            Vec::new()
        } else {
            let index: std::collections::HashMap<&str, usize> = prog.rows.iter().enumerate().map(|(r, row)| (row.name.as_str(), r)).collect();
            seed.iter().filter_map(|n| index.get(n).copied()).collect()
        };
        Ok(StrategySolver { problem, settings, resolver: Resolver::seeded(&prog, &rows), prog, lay })
    }

    /// The plan of `strategy`, as [`PostureProblem::solve_strategy`] gives it (its bound
    /// its own objective): `Ok(None)` when its program has no solution here, an error
    /// when the strategy does not fit the problem.
    pub fn solve(&mut self, strategy: &Strategy) -> Result<Option<PosturePlan>, PlannerError> {
        self.problem.write_strategy(&mut self.prog, &mut self.lay, self.settings, strategy)?;
        match self.resolver.solve(&self.prog) {
            Ok(sol) => Ok(Some(self.problem.plan_of(self.settings, &self.prog, &self.lay, sol))),
            Err(PlannerError::ProgramInfeasible) => Ok(None),
            Err(e) => Err(PlannerError::PosturePlan(Box::new(e))),
        }
    }

    /// How many strategies were solved in the kept solver's data (all but those whose
    /// program had another structure).
    pub fn rewritten(&self) -> usize {
        self.resolver.rewritten()
    }

    /// The program of the strategy it solved last (of the first, before any).
    pub fn program(&self) -> &Program {
        &self.prog
    }

    /// How many times a strategy needed lazy rows the solver did not hold ([`Resolver`]).
    pub fn grown(&self) -> usize {
        self.resolver.grown()
    }

    /// How many of a strategy's program's rows the kept solver holds.
    pub fn rows(&self) -> usize {
        self.resolver.rows()
    }
}
