//! ReDUCE's reduced-scale programs (dissertation section 7.2.2.1, after its reference
//! [178]; used in section 8.1.3 with a random forest): the dataset's optimal strategies
//! are clustered (DBSCAN, the distance between two strategies the share of the feet and
//! rounds where they stand in different regions), each cluster keeps, for each foot at
//! each round, only the regions its members stand in, and a random forest learns θ → the
//! cluster. Online the forest points a new problem to a cluster, and the posture program
//! is solved with only that cluster's choices left: a smaller mixed-integer program
//! (a foot and round all the cluster's members agree on is fixed; the others keep a few
//! regions), proven within the cluster by the same branch-and-bound, its gap stated
//! against the whole program's relaxation bound.
//!
//! The forest ranks the clusters by its votes ([`super::forest`]): the plan tries the
//! `clusters` most voted for, each a reduced program, and keeps the best.
//!
//! Weighed: smartcore (DBSCAN and CART trees in one crate, pure Rust) against linfa
//! (DBSCAN in linfa-clustering, but no random forest in its released crates).

use super::{Dataset, LearnedPlan};
use crate::mip::{self, BranchSettings};
use crate::posture::{PostureProblem, PostureSettings};
use crate::PlannerError;
use smartcore::algorithm::neighbour::KNNAlgorithmName;
use smartcore::cluster::dbscan::{DBSCANParameters, DBSCAN};
use super::forest::Forest;
use smartcore::linalg::basic::matrix::DenseMatrix;
use smartcore::metrics::distance::Distances;

/// How the model is fitted.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReduceSettings {
    /// DBSCAN's radius: in how many entries (a foot's region at a round) two strategies
    /// may differ and still be neighbours. (On the step climb's dataset, 598 strategies
    /// of 36 entries: 2 chains 531 of them into one cluster, leaving it nearly the whole
    /// program; 1, the default, makes 48 of up to 94, 12-33 choices left open.)
    pub radius: usize,
    /// DBSCAN's core: how many strategies (itself included) within the radius make a
    /// strategy a core of its cluster.
    pub min_samples: usize,
    /// Trees of the random forest (150 in section 8.1.3).
    pub trees: u16,
    /// Seed of the forest's bootstrap samples and split candidates.
    pub seed: u64,
    /// Clusters a plan tries, the forest's most voted for first (each a reduced
    /// program); the best plan is kept.
    pub clusters: usize,
}

impl Default for ReduceSettings {
    fn default() -> Self {
        ReduceSettings { radius: 1, min_samples: 3, trees: 150, seed: 0, clusters: 2 }
    }
}

/// A cluster of the dataset's strategies.
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// Its samples (their `index`).
    pub members: Vec<usize>,
    /// Round `j + 1`'s foot `i`'s regions some member stands in (by name, sorted): the
    /// choices the reduced program keeps.
    pub regions: Vec<Vec<Vec<String>>>,
}

impl Cluster {
    /// Region choices the reduced program leaves open (a foot and round with one region
    /// is fixed and counts none).
    pub fn open_choices(&self) -> usize {
        self.regions.iter().flatten().map(|r| if r.len() > 1 { r.len() } else { 0 }).sum()
    }
}

/// The fitted model: the clusters and the classifier θ → cluster.
pub struct Reduce {
    pub clusters: Vec<Cluster>,
    /// `None` when there is one cluster.
    forest: Option<Forest>,
    theta_len: usize,
    /// Clusters a plan tries ([`ReduceSettings::clusters`]).
    tries: usize,
}

fn failed(what: &str, e: impl std::fmt::Display) -> PlannerError {
    PlannerError::Strategy(format!("ReDUCE: {what}: {e}"))
}

impl Reduce {
    /// [`Reduce::fit`]'s model, fitted once a process for each dataset and settings (a
    /// sweep's points share it; see [`super::kept`]).
    pub fn fitted(data: &Dataset, s: &ReduceSettings) -> Result<std::sync::Arc<Reduce>, PlannerError> {
        static KEPT: super::kept::Kept<ReduceSettings, Reduce> = super::kept::Kept::new();
        KEPT.get(data, s, || Reduce::fit(data, s))
    }

    /// Clusters the dataset's solved problems and fits the forest (deterministic: the
    /// same dataset and settings give the same model).
    pub fn fit(data: &Dataset, s: &ReduceSettings) -> Result<Reduce, PlannerError> {
        let solved: Vec<&super::Sample> = data.samples.iter().filter(|x| x.strategy.is_some()).collect();
        if solved.is_empty() {
            return Err(PlannerError::Strategy(format!("ReDUCE: {} holds no solved problem", data.path.display())));
        }
        let strategy = |x: &super::Sample| x.strategy.clone().expect("filtered");
        let rounds = data.header.rounds;
        let feet = data.header.feet;
        // Each entry (a foot at a round) coded by its region's place in that entry's
        // vocabulary: two strategies' Hamming distance counts where they differ.
        let mut vocabulary: Vec<Vec<String>> = vec![Vec::new(); rounds * feet];
        let rows: Vec<Vec<f64>> = solved
            .iter()
            .map(|x| {
                let st = strategy(x);
                (0..rounds * feet)
                    .map(|e| {
                        let name = &st.regions[e / feet][e % feet];
                        let words = &mut vocabulary[e];
                        let k = words.iter().position(|w| w == name).unwrap_or_else(|| {
                            words.push(name.clone());
                            words.len() - 1
                        });
                        k as f64
                    })
                    .collect()
            })
            .collect();
        let n = rows.len();
        let coded = DenseMatrix::from_2d_vec(&rows).map_err(|e| failed("the strategies", e))?;
        let eps = (s.radius as f64 + 0.5) / (rounds * feet) as f64;
        let params = DBSCANParameters::default().with_distance(Distances::hamming()).with_eps(eps).with_min_samples(s.min_samples.max(1)).with_algorithm(KNNAlgorithmName::LinearSearch);
        let dbscan: DBSCAN<f64, u32, DenseMatrix<f64>, Vec<u32>, _> = DBSCAN::fit(&coded, params).map_err(|e| failed("DBSCAN", e))?;
        // Each strategy labelled by the fitted model (the cluster most of its neighbours
        // within the radius are in; 0: noise, k: the k-th cluster): smartcore keeps the
        // fit's own labels private.
        let labels: Vec<u32> = dbscan.predict(&coded).map_err(|e| failed("DBSCAN", e))?;
        let differ = |a: &[f64], b: &[f64]| a.iter().zip(b).filter(|(x, y)| x != y).count();
        // A strategy labelled noise joins its nearest clustered one's cluster
        // (ties: the earlier); with no cluster at all, all are one.
        let mut label: Vec<Option<u32>> = labels.iter().map(|&l| (l > 0).then_some(l)).collect();
        if label.iter().all(|l| l.is_none()) {
            label = vec![Some(1); n];
        }
        let joined: Vec<u32> = (0..n)
            .map(|a| {
                label[a].unwrap_or_else(|| {
                    (0..n).filter_map(|b| label[b].map(|l| (differ(&rows[a], &rows[b]), b, l))).min().expect("a clustered strategy").2
                })
            })
            .collect();
        // Clusters numbered in order of their first member.
        let mut order: Vec<u32> = Vec::new();
        for &l in &joined {
            if !order.contains(&l) {
                order.push(l);
            }
        }
        let class: Vec<u32> = joined.iter().map(|l| order.iter().position(|o| o == l).expect("listed") as u32).collect();
        let clusters: Vec<Cluster> = (0..order.len())
            .map(|c| {
                let members: Vec<usize> = (0..n).filter(|&a| class[a] as usize == c).collect();
                let regions = (0..rounds)
                    .map(|j| {
                        (0..feet)
                            .map(|i| {
                                let mut names: Vec<String> = members.iter().map(|&a| strategy(solved[a]).regions[j][i].clone()).collect();
                                names.sort();
                                names.dedup();
                                names
                            })
                            .collect()
                    })
                    .collect();
                Cluster { members: members.iter().map(|&a| solved[a].index).collect(), regions }
            })
            .collect();
        let forest = if clusters.len() > 1 {
            let thetas: Vec<Vec<f64>> = solved.iter().map(|x| x.theta.clone()).collect();
            Some(Forest::fit(&thetas, &class, s.trees.max(1) as usize, s.seed)?)
        } else {
            None
        };
        Ok(Reduce { clusters, forest, theta_len: data.header.theta.len(), tries: s.clusters.max(1) })
    }

    /// The cluster the forest points θ to (the most votes).
    pub fn classify(&self, theta: &[f64]) -> Result<usize, PlannerError> {
        Ok(self.ranked(theta)?.first().copied().unwrap_or(0))
    }

    /// The clusters by the forest's votes for θ, most first (those with no vote left
    /// out; the one cluster when there is one).
    pub fn ranked(&self, theta: &[f64]) -> Result<Vec<usize>, PlannerError> {
        if theta.len() != self.theta_len || theta.iter().any(|v| !v.is_finite()) {
            return Err(PlannerError::Strategy(format!("ReDUCE: θ {theta:?}: {} finite values expected", self.theta_len)));
        }
        match &self.forest {
            None => Ok(vec![0]),
            Some(f) => f.ranked(theta),
        }
    }
}

/// The plan for `problem` (θ = `theta`) from the clusters the forest votes for most
/// ([`ReduceSettings::clusters`] of them): for each, the posture program with only the
/// cluster's region choices, proven within them (the settings' gap and node budget);
/// the best of them, its gap to the whole program's relaxation bound; the exact
/// branch-and-bound if no reduced program has a plan (or the error, if `fallback` is
/// false).
pub fn plan(problem: &PostureProblem, settings: &PostureSettings, model: &Reduce, theta: &[f64], fallback: bool) -> Result<LearnedPlan, PlannerError> {
    let started = std::time::Instant::now();
    let ranked = model.ranked(theta)?;
    let feet = problem.start.contacts.len();
    if let Some(c) = model.clusters.iter().find(|c| c.regions.len() != settings.rounds || c.regions.iter().any(|r| r.len() != feet)) {
        return Err(PlannerError::Strategy(format!(
            "ReDUCE: the model's strategies are {} rounds of {} feet; this problem plans {} rounds of {feet}",
            c.regions.len(),
            c.regions.first().map_or(0, |r| r.len()),
            settings.rounds
        )));
    }
    let bound = problem.relaxation(settings).ok().map(|r| r.0);
    let branch = BranchSettings { gap: settings.gap, max_nodes: settings.max_nodes, node_solver: settings.node_solver, branching: settings.branching, ..BranchSettings::default() };
    let mut best: Option<(mip::MipSolution, mip::Program, crate::posture::Layout)> = None;
    let (mut tried, mut feasible, mut last_error) = (0, 0, None);
    for &c in ranked.iter().take(model.tries) {
        let cluster = &model.clusters[c];
        let (mut prog, lay) = problem.build(settings)?;
        for j in 1..=settings.rounds {
            for (i, group) in lay.choice[j].iter().enumerate() {
                let keep = &cluster.regions[j - 1][i];
                for &(r, h) in group {
                    if let Some(v) = h {
                        if !keep.contains(&problem.regions[r].name) {
                            prog.upper[v] = 0.0;
                        }
                    }
                }
            }
        }
        tried += 1;
        match mip::solve(&prog, &branch) {
            Ok(sol) => {
                feasible += 1;
                if best.as_ref().is_none_or(|(b, _, _)| sol.objective < b.objective) {
                    best = Some((sol, prog, lay));
                }
            }
            Err(e @ (PlannerError::ProgramInfeasible | PlannerError::NodeLimit { .. })) => last_error = Some((c, cluster.open_choices(), e)),
            Err(e) => return Err(PlannerError::PosturePlan(Box::new(e))),
        }
    }
    match best {
        Some((mut sol, prog, lay)) => {
            if let Some(b) = bound {
                sol.against_bound(b, settings.gap);
            }
            let mut plan = problem.plan_of(settings, &prog, &lay, sol);
            plan.solution.time = started.elapsed().as_secs_f64();
            Ok(LearnedPlan { plan, tried, feasible, exact: false })
        }
        None if fallback => {
            let mut plan = problem.solve(settings)?;
            plan.solution.time = started.elapsed().as_secs_f64();
            Ok(LearnedPlan { plan, tried, feasible: 0, exact: true })
        }
        None => Err(match last_error {
            Some((c, open, PlannerError::ProgramInfeasible)) => PlannerError::Strategy(format!("ReDUCE: cluster {c}'s reduced program ({open} open region choices) has no plan here")),
            Some((_, _, e)) => PlannerError::PosturePlan(Box::new(e)),
            None => PlannerError::Strategy("ReDUCE: no cluster to try".into()),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::posture::Strategy;
    use crate::strategies::{Header, Sample, FORMAT};

    /// Two families of strategies, told apart by θ's first component: two clusters, the
    /// forest sends each side's θ to its own, and each cluster keeps exactly its members'
    /// regions.
    #[test]
    fn strategies_cluster_and_the_forest_points_theta_to_its_cluster() {
        let st = |a: &str, b: &str| Strategy { regions: vec![vec![a.to_string(), "w".to_string()], vec![b.to_string(), "w".to_string()]] };
        let mut samples = Vec::new();
        for k in 0..40 {
            let low = k % 2 == 0;
            let x = if low { 0.1 } else { 0.9 } + 0.001 * k as f64;
            // Within a family, the second round alternates between two regions.
            let s = if low { st("a", if k % 4 == 0 { "a" } else { "b" }) } else { st("c", "d") };
            samples.push(Sample { index: k, theta: vec![x, (k % 5) as f64], strategy: Some(s), objective: Some(1.0), nodes: 1, proven: true, active: None });
        }
        let header = Header { format: FORMAT.into(), robot: "r".into(), scenario: "s".into(), rounds: 2, feet: 2, theta: vec!["x".into(), "y".into()], seed: 0 };
        let data = Dataset { path: "mem.jsonl".into(), header, samples };
        let model = Reduce::fit(&data, &ReduceSettings { radius: 1, min_samples: 3, trees: 20, seed: 1, clusters: 2 }).unwrap();
        assert_eq!(model.clusters.len(), 2, "{:?}", model.clusters);
        let low = &model.clusters[0];
        assert_eq!(low.members, (0..40).step_by(2).collect::<Vec<_>>());
        assert_eq!(low.regions, vec![vec![vec!["a".to_string()], vec!["w".to_string()]], vec![vec!["a".to_string(), "b".to_string()], vec!["w".to_string()]]]);
        assert_eq!(low.open_choices(), 2);
        assert_eq!(model.clusters[1].open_choices(), 0);
        assert_eq!(model.classify(&[0.2, 3.0]).unwrap(), 0);
        assert_eq!(model.classify(&[0.8, 3.0]).unwrap(), 1);
        assert!(model.classify(&[f64::NAN, 0.0]).is_err() && model.classify(&[0.5]).is_err());
    }
}
