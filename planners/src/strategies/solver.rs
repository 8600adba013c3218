//! One problem's strategies on one kept Clarabel solver (issue 18).
//!
//! With every region chosen, two strategies' programs differ only in the values of their
//! feet's region rows: each foot has as many as its widest reachable region needs
//! ([`PostureProblem::strategy_program`]), with the same terms. So a solver set up for
//! one strategy's program solves every other by rewriting its data ([`Resolver`]): the
//! setup (equilibration, the KKT matrix's ordering and symbolic factorization, and the
//! assembly before it) once a thread, not once a strategy. Measured on the step climb's
//! family (6 rounds, 144 variables, 1,752 rows): a strategy's program is set up in about
//! 2 ms and solved in about 5 ms (12-14 interior-point iterations).

use crate::mip::Resolver;
use crate::posture::{PosturePlan, PostureProblem, PostureSettings, Strategy};
use crate::PlannerError;

/// Solves the strategies of one posture problem, each its own convex program.
pub struct StrategySolver<'a> {
    problem: &'a PostureProblem,
    settings: &'a PostureSettings,
    resolver: Resolver,
}

impl<'a> StrategySolver<'a> {
    /// A solver set up for `first`'s program. Two set up for one strategy give every
    /// strategy the same plan, bit for bit, whatever each solved before (the solve
    /// starts afresh from the data; only the setup is kept).
    pub fn new(problem: &'a PostureProblem, settings: &'a PostureSettings, first: &Strategy) -> Result<Self, PlannerError> {
        let (prog, _) = problem.strategy_program(settings, first)?;
        Ok(StrategySolver { problem, settings, resolver: Resolver::new(&prog)? })
    }

    /// The plan of `strategy`, as [`PostureProblem::solve_strategy`] gives it (its bound
    /// its own objective): `Ok(None)` when its program has no solution here, an error
    /// when the strategy does not fit the problem.
    pub fn solve(&mut self, strategy: &Strategy) -> Result<Option<PosturePlan>, PlannerError> {
        let (prog, lay) = self.problem.strategy_program(self.settings, strategy)?;
        match self.resolver.solve(&prog) {
            Ok(sol) => Ok(Some(self.problem.plan_of(self.settings, &prog, &lay, sol))),
            Err(PlannerError::ProgramInfeasible) => Ok(None),
            Err(e) => Err(PlannerError::PosturePlan(Box::new(e))),
        }
    }

    /// How many strategies were solved in the kept solver's data (all but those whose
    /// program had another structure).
    pub fn rewritten(&self) -> usize {
        self.resolver.rewritten()
    }
}
