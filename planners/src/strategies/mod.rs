//! Learned integer strategies for the posture planner (dissertation chapter 7, section
//! 7.2.2.2): a dataset of solved posture problems, each its parameters θ (the terrain and
//! the goal) and its optimal strategy (each foot's region at each round); online, the K
//! problems nearest a new θ propose their strategies, each is a convex program (the
//! regions fixed, [`PostureProblem::solve_strategy`]), and the best feasible one is the
//! plan, with its gap to the relaxation's bound. The exact branch-and-bound runs only
//! when asked, or when no proposal is feasible.
//!
//! [`reduce`] is the other learned model of the chapter (section 7.2.2.1): a random
//! forest points θ to a cluster of the dataset's strategies, and the program keeps only
//! that cluster's region choices.
//!
//! A dataset is JSON lines: a header (what problem family it is for), then one solved
//! problem a line, written as they finish (a generation that stops resumes where it
//! was). `chimney posture-data` makes one.

pub mod forest;
mod kept;
pub mod metric;
pub mod reduce;
mod solver;

pub use solver::StrategySolver;

use crate::posture::{PosturePlan, PostureProblem, PostureSettings, Strategy};
use crate::PlannerError;
use std::path::{Path, PathBuf};

/// The first line of a dataset: which problems its strategies are for.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    /// [`FORMAT`].
    pub format: String,
    pub robot: String,
    /// The climb scenario whose terrain and goal are varied.
    pub scenario: String,
    pub rounds: usize,
    pub feet: usize,
    /// The names of θ's components.
    pub theta: Vec<String>,
    /// Seed of the sampled problems.
    pub seed: u64,
}

pub const FORMAT: &str = "chimney-posture-strategies/1";

/// One solved problem.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    pub index: usize,
    pub theta: Vec<f64>,
    /// Its optimal strategy and objective (`None`: the problem has no plan).
    pub strategy: Option<Strategy>,
    pub objective: Option<f64>,
    pub nodes: usize,
    pub proven: bool,
    /// The lazy rows (reachable boxes, step bounds; by name) its plan meets or nearly
    /// meets, as [`active_rows`] finds them: its active set among them, which seeds the
    /// strategy solvers of the problems it is near (section 7.1.2's stored active sets).
    /// `None` in a dataset written before they were kept (`chimney posture-data` fills
    /// them in).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub active: Option<Vec<String>>,
}

/// The lazy rows of `strategy`'s program (on `problem`) its plan meets within
/// [`crate::mip::near_lazy_rows`]'s reach, by name; `None` when it has no plan there.
pub fn active_rows(problem: &PostureProblem, settings: &PostureSettings, strategy: &Strategy) -> Result<Option<Vec<String>>, PlannerError> {
    let mut solver = StrategySolver::new(problem, settings, strategy)?;
    let Some(plan) = solver.solve(strategy)? else { return Ok(None) };
    let prog = solver.program();
    Ok(Some(crate::mip::near_lazy_rows(prog, &plan.solution.x).into_iter().map(|r| prog.rows[r].name.clone()).collect()))
}

pub use crate::jsonl::DatasetError;

#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub path: PathBuf,
    pub header: Header,
    pub samples: Vec<Sample>,
}

impl Dataset {
    /// Reads a dataset (the header checked, every sample's θ the header's length and
    /// finite, its strategy the header's rounds and feet).
    pub fn read(path: &Path) -> Result<Dataset, DatasetError> {
        let header_ok = |h: &Header| if h.format == FORMAT { Ok(()) } else { Err(format!("format `{}`, expected `{FORMAT}`", h.format)) };
        let (header, samples) = crate::jsonl::read(path, "a dataset", header_ok, |header: &Header, s: &Sample| {
            if s.theta.len() != header.theta.len() {
                return Err(format!("theta has {} values, the header names {}", s.theta.len(), header.theta.len()));
            }
            if let Some(i) = s.theta.iter().position(|v| !v.is_finite()) {
                return Err(format!("theta.{} ({}) is not a finite number", header.theta[i], s.theta[i]));
            }
            if let Some(st) = &s.strategy {
                if st.regions.len() != header.rounds || st.regions.iter().any(|r| r.len() != header.feet) {
                    return Err(format!("a strategy of {} rounds, the header says {} rounds of {} feet", st.regions.len(), header.rounds, header.feet));
                }
            }
            Ok(())
        })?;
        Ok(Dataset { path: path.to_path_buf(), header, samples })
    }

    /// That it is for `robot`'s problems of `rounds` rounds, `feet` feet and parameters
    /// `theta`, and holds at least one strategy.
    pub fn check_fits(&self, robot: &str, rounds: usize, feet: usize, theta: &[String]) -> Result<(), DatasetError> {
        let bad = |message: String| DatasetError { path: self.path.clone(), line: 1, message };
        let h = &self.header;
        if h.robot != robot {
            return Err(bad(format!("a dataset of robot `{}`, not `{robot}`", h.robot)));
        }
        if (h.rounds, h.feet) != (rounds, feet) {
            return Err(bad(format!("strategies of {} rounds of {} feet; this problem has {rounds} of {feet}", h.rounds, h.feet)));
        }
        if h.theta != theta {
            return Err(bad(format!("parameters {:?}; this problem's are {theta:?}", h.theta)));
        }
        if !self.samples.iter().any(|s| s.strategy.is_some()) {
            return Err(DatasetError { path: self.path.clone(), line: 0, message: "no solved problem in it".into() });
        }
        Ok(())
    }
}

/// K-nearest-neighbour proposals: the strategies of the solved problems nearest θ, each
/// component scaled by its spread over the dataset.
pub struct Knn<'a> {
    data: &'a Dataset,
    scale: Vec<f64>,
}

impl<'a> Knn<'a> {
    /// Each component of θ scaled by its spread over the dataset.
    pub fn new(data: &'a Dataset) -> Self {
        Knn { data, scale: metric::spread_scale(data) }
    }

    /// Each component of θ scaled by `scale` (a [`metric::Metric`]'s), one a component.
    pub fn with_scale(data: &'a Dataset, scale: Vec<f64>) -> Self {
        assert_eq!(scale.len(), data.header.theta.len(), "a scale a component of θ");
        Knn { data, scale }
    }

    /// Up to `k` distinct strategies, of the nearest solved problems first.
    pub fn propose(&self, theta: &[f64], k: usize) -> Vec<&'a Strategy> {
        self.propose_samples(theta, k).into_iter().map(|s| s.strategy.as_ref().expect("a solved problem")).collect()
    }

    /// The solved problems of [`Knn::propose`]'s strategies (the nearest of each).
    pub fn propose_samples(&self, theta: &[f64], k: usize) -> Vec<&'a Sample> {
        let d = |s: &Sample| s.theta.iter().zip(theta).zip(&self.scale).map(|((a, b), w)| ((a - b) * w).powi(2)).sum::<f64>();
        let mut near: Vec<(&Sample, f64)> = self.data.samples.iter().filter(|s| s.strategy.is_some()).map(|s| (s, d(s))).collect();
        near.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.index.cmp(&b.0.index)));
        let mut out: Vec<&Sample> = Vec::new();
        for (s, _) in near {
            if !out.iter().any(|o| o.strategy == s.strategy) {
                out.push(s);
                if out.len() == k {
                    break;
                }
            }
        }
        out
    }
}

/// A plan from learned strategies, and how it was found. Its solution's `time` is the
/// whole learned plan's wall time (proposals, relaxation, and the exact search if it ran),
/// not the chosen strategy's solve alone.
#[derive(Debug, Clone)]
pub struct LearnedPlan {
    pub plan: PosturePlan,
    /// Strategies tried, and how many of them were feasible here.
    pub tried: usize,
    pub feasible: usize,
    /// Whether the exact branch-and-bound made it (no proposal was feasible).
    pub exact: bool,
}

/// How [`plan`] proposes and judges: how many neighbours, whether the relaxation bounds
/// the gap, whether the exact search runs when no proposal is feasible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnnSettings {
    /// The K nearest problems whose strategies are proposed.
    pub neighbours: usize,
    /// Whether the whole program's relaxation is solved too, for the bound the plan's
    /// gap is stated against (and its rounding, one more proposal). It is the largest
    /// part of a plan's time (the step climb's: ~50 ms, against ~6 ms a proposal); without
    /// it the plan's bound is unknown (−∞, gap ∞, not proven).
    pub bound: bool,
    /// Whether the exact branch-and-bound plans when no proposal is feasible (else the
    /// error).
    pub fallback: bool,
}

impl Default for KnnSettings {
    fn default() -> Self {
        KnnSettings { neighbours: 10, bound: true, fallback: true }
    }
}

/// The best plan for `problem` (θ = `theta`) of the `k.neighbours` nearest strategies,
/// of their vote (each foot's region at each round the one most of them choose) and, with
/// `k.bound`, of the relaxation's rounding, each a convex program, its gap measured
/// against the relaxation's bound; the exact branch-and-bound if none is feasible (or
/// the error, without `k.fallback`).
///
/// Two threads share the work, each on one kept solver ([`StrategySolver`]): with
/// `k.bound`, one solves the relaxation (for the bound) and its rounding while the other
/// solves the proposals; without, each solves every other proposal. Which thread solves
/// which is fixed, each solve is single-threaded and deterministic, and the best is
/// picked in proposal order, so a plan is the same bit for bit each time.
pub fn plan(problem: &PostureProblem, settings: &PostureSettings, knn: &Knn, theta: &[f64], k: &KnnSettings) -> Result<LearnedPlan, PlannerError> {
    let started = std::time::Instant::now();
    let samples = knn.propose_samples(theta, k.neighbours);
    let near: Vec<&Strategy> = samples.iter().map(|s| s.strategy.as_ref().expect("a solved problem")).collect();
    let mut proposals: Vec<Strategy> = near.iter().map(|s| (*s).clone()).collect();
    // The solvers hold from the start the rows the proposals' own plans met.
    let seed: std::collections::BTreeSet<&str> = samples.iter().flat_map(|s| s.active.iter().flatten().map(String::as_str)).collect();
    let seed: Vec<&str> = seed.into_iter().collect();
    if let Some(vote) = vote(&near) {
        if !proposals.contains(&vote) {
            proposals.push(vote);
        }
    }
    // Each thread's solver is for the structure of the first proposal that fits the
    // problem (see `StrategySolver::new`); without one, each strategy is set up on its own.
    let solver = || proposals.iter().find_map(|st| StrategySolver::seeded(problem, settings, st, &seed).ok());
    let solve = |solver: &mut Option<StrategySolver>, st: &Strategy| match solver {
        Some(s) => s.solve(st).ok().flatten(),
        None => problem.solve_strategy(settings, st, None).ok().flatten(),
    };
    // Which thread solves which proposal is fixed: a kept solver's plans depend on what
    // it solved before (`StrategySolver::new`). With the bound, this thread solves the
    // relaxation (the larger part: ~55-65 ms on the step climb against ~2-3 ms a proposal)
    // and its rounding, the other every proposal; without, each takes every other one.
    let shares = if k.bound { 1 } else { 2 };
    let share = |t: usize, solver: &mut Option<StrategySolver>| proposals.iter().enumerate().skip(t).step_by(shares).map(|(i, st)| (i, solve(solver, st))).collect::<Vec<_>>();
    let (relaxed, rounded, mut plans) = std::thread::scope(|scope| {
        let other = scope.spawn(|| share(0, &mut solver()));
        let relaxed = if k.bound { problem.relaxation(settings).ok() } else { None };
        let mut mine = solver();
        // The relaxation's rounding, when no proposal is it: the last proposal.
        let rounded = relaxed.as_ref().filter(|(_, r)| !proposals.contains(r)).map(|(_, r)| (r.clone(), solve(&mut mine, r)));
        let mut plans = if k.bound { Vec::new() } else { share(1, &mut mine) };
        plans.extend(other.join().expect("a strategy's solve panicked"));
        (relaxed, rounded, plans)
    });
    plans.sort_by_key(|(i, _)| *i);
    let mut plans: Vec<Option<PosturePlan>> = plans.into_iter().map(|(_, p)| p).collect();
    if let Some((strategy, plan)) = rounded {
        proposals.push(strategy);
        plans.push(plan);
    }
    let feasible = plans.iter().filter(|p| p.is_some()).count();
    // The lowest objective; ties to the earliest proposal (the nearest).
    let best = plans.into_iter().flatten().fold(None::<PosturePlan>, |b, p| match b {
        Some(b) if b.solution.objective <= p.solution.objective => Some(b),
        _ => Some(p),
    });
    match best {
        Some(mut plan) => {
            // (No relaxation, or none solved: nothing bounds the optimum from below.)
            let bound = relaxed.map_or(f64::NEG_INFINITY, |(bound, _)| bound);
            plan.solution.against_bound(bound, settings.gap);
            plan.solution.time = started.elapsed().as_secs_f64();
            Ok(LearnedPlan { plan, tried: proposals.len(), feasible, exact: false })
        }
        None if k.fallback => {
            let mut plan = problem.solve(settings)?;
            plan.solution.time = started.elapsed().as_secs_f64();
            Ok(LearnedPlan { plan, tried: proposals.len(), feasible, exact: true })
        }
        None => Err(PlannerError::Strategy(format!("none of the {} proposed strategies is feasible here", proposals.len()))),
    }
}

/// Each foot's region at each round the one most of `strategies` choose (ties: the
/// nearest's).
fn vote(strategies: &[&Strategy]) -> Option<Strategy> {
    let first = strategies.first()?;
    let regions = (0..first.regions.len())
        .map(|j| {
            (0..first.regions[j].len())
                .map(|i| {
                    let mut best = (&first.regions[j][i], 0);
                    for s in strategies {
                        let name = &s.regions[j][i];
                        let n = strategies.iter().filter(|o| &o.regions[j][i] == name).count();
                        if n > best.1 {
                            best = (name, n);
                        }
                    }
                    best.0.clone()
                })
                .collect()
        })
        .collect();
    Some(Strategy { regions })
}
