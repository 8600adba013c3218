//! One problem's strategies on one kept Clarabel solver (issue 18).
//!
//! With every region chosen, two strategies' programs differ only in the values of their
//! feet's region rows: each foot has as many as its widest reachable region needs
//! ([`PostureProblem::strategy_program`]), with the same terms. So a solver set up for
//! one strategy's program solves every other by rewriting its data ([`Resolver`]): the
//! setup (equilibration, the KKT matrix's ordering and symbolic factorization, and the
//! assembly before it) once a thread, not once a strategy. And it holds only the lazy
//! rows (reachable boxes, step bounds) the strategies so far needed, generated as they
//! need them: ~300 of the 1,752 rows on the step climb's family ([`Resolver`]).
//!
//! Measured on the step climb's family (6 rounds, 144 variables; `cargo bench -p sim
//! --bench strategies`, its line "a strategy's convex program"): with every row, a strategy's program
//! solved in ~7 ms (12 interior-point iterations); with the generated rows and without
//! iterative refinement, ~2.5 ms when the rows it needs are in, ~6 ms when they grow
//! (a solver set up anew for them; about one strategy in three).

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
