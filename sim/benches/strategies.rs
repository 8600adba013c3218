//! Learned integer strategies against the exact branch-and-bound (issue 18, item 2;
//! dissertation chapter 7, reported as chapter 8 reports its methods): problems of the
//! step climb's family kept out of the shipped dataset (another seed), each solved
//! exactly, from the K nearest strategies (one convex program each, plus the relaxation
//! for the bound) and by ReDUCE (the reduced programs of the clusters the forest votes
//! for most: two, the default; one, the dissertation's; one at a wider radius). Prints the
//! share solved, the share within 1 % of the optimum and the times, side by side.
//! Where the learners fall short it says why: the dataset's best (every distinct strategy
//! of the dataset solved on the problem: what a perfect choice among them would give),
//! the K at which the KNN's order first reaches a strategy within 1 %, and a learning
//! curve (KNN from the dataset's first 150 and 300 problems). The KNN columns measure
//! by the metric learned from the dataset (a scenario's default, `planners::strategies::
//! metric`); one column by θ's spread alone, the chapter's Euclidean distance.
//! Targets: <= 10 ms a plan, >= 95 % within 1 %.
//!
//! Run: `cargo bench -p sim --bench strategies` (`-- N` test problems, default 20).

use planners::strategies::reduce::{self, Reduce, ReduceSettings};
use planners::strategies::metric::{self, MetricSettings};
use planners::strategies::{plan, Dataset, Knn, KnnSettings, LearnedPlan, StrategySolver};
use sim::posture_data::Family;
use sim::Loaded;
use std::time::Instant;

/// One learned method's tally.
#[derive(Default)]
struct Column {
    times: Vec<f64>,
    solved: usize,
    within: usize,
    none: usize,
    nodes: usize,
}

impl Column {
    fn add(&mut self, learned: Result<LearnedPlan, planners::PlannerError>, t: f64, optimum: f64) -> String {
        self.times.push(t);
        match learned {
            Ok(l) => {
                self.solved += 1;
                self.nodes += l.plan.solution.nodes;
                let rel = (l.plan.solution.objective - optimum) / optimum.abs();
                if rel <= 0.01 {
                    self.within += 1;
                }
                format!("{:.6} (+{:.2} %, {} of {} feasible, {} nodes, gap to the bound {:.1e}, {:.3} s)", l.plan.solution.objective, rel * 100.0, l.feasible, l.tried, l.plan.solution.nodes, l.plan.solution.gap, t)
            }
            Err(e) => {
                self.none += 1;
                format!("{e}")
            }
        }
    }

    fn report(&self, name: &str, exact: usize, exact_mean: f64) {
        println!(
            "  {name}: {}/{exact} solved ({} would fall back to the exact), {} within 1 % of the optimum ({:.0} %), {:.1} nodes a plan, mean {:.3} s, median {:.3} s -> {:.1}x faster than exact; targets: <= 10 ms a plan ({}), >= 95 % within 1 % ({})",
            self.solved,
            self.none,
            self.within,
            100.0 * self.within as f64 / exact.max(1) as f64,
            self.nodes as f64 / self.solved.max(1) as f64,
            mean(&self.times),
            median(&self.times),
            exact_mean / mean(&self.times).max(1e-12),
            if median(&self.times) <= 0.01 { "met" } else { "NOT met" },
            if self.within as f64 >= 0.95 * exact as f64 { "met" } else { "NOT met" }
        );
    }
}

/// The neighbours of the KNN columns without the relaxation's bound.
const UNBOUNDED: [usize; 4] = [10, 8, 3, 1];

/// The learning curve: KNN (K = 10, no bound) from the dataset's first this many
/// problems, beside the whole dataset's column.
const SUBSETS: [usize; 2] = [150, 300];

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(0.0)
}

fn main() {
    let n: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(20);
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let data = Dataset::read(std::path::Path::new(&format!("{root}/worlds/strategies/climb_step.jsonl"))).unwrap();
    let family = Family::of(Loaded::load(format!("{root}/worlds/scenarios/climb_step.toml")).unwrap()).unwrap();
    // The nearest by the metric learned from the dataset (a scenario's default), and by
    // θ's spread alone (section 7.2.2.2's Euclidean distance).
    let t = Instant::now();
    let metric = metric::fit(&data, &MetricSettings::default());
    let metric_time = t.elapsed().as_secs_f64();
    let knn = Knn::with_scale(&data, metric.scale.clone());
    let spread_knn = Knn::new(&data);
    let t = Instant::now();
    let model = Reduce::fit(&data, &ReduceSettings::default()).unwrap();
    let fit_time = t.elapsed().as_secs_f64();
    // The forest's one cluster (the dissertation's ReDUCE), and with a wider DBSCAN
    // radius: larger clusters, more regions left open.
    let one = Reduce::fit(&data, &ReduceSettings { clusters: 1, ..ReduceSettings::default() }).unwrap();
    let wide_settings = ReduceSettings { radius: ReduceSettings::default().radius + 1, clusters: 1, ..ReduceSettings::default() };
    let wide = Reduce::fit(&data, &wide_settings).unwrap();
    let seed = data.header.seed + 1000; // problems the dataset has not seen
    let (mut exact_t, mut exact_solved, mut exact_nodes) = (Vec::new(), 0, 0);
    let (mut knn_col, mut reduce_col, mut one_col, mut wide_col) = (Column::default(), Column::default(), Column::default(), Column::default());
    let mut unbounded_cols: Vec<Column> = UNBOUNDED.iter().map(|_| Column::default()).collect();
    let mut binaries = Vec::new();
    let subsets: Vec<Dataset> = SUBSETS.iter().map(|&m| Dataset { samples: data.samples[..m.min(data.samples.len())].to_vec(), ..data.clone() }).collect();
    let subset_knns: Vec<Knn> = subsets.iter().map(|d| Knn::with_scale(d, metric::fit(d, &MetricSettings::default()).scale)).collect();
    let mut subset_cols: Vec<Column> = SUBSETS.iter().map(|_| Column::default()).collect();
    // The dataset's best: every distinct strategy of the dataset solved on the problem,
    // the best kept (a perfect choice among the dataset's strategies), and the rank in
    // the KNN's order of the first within 1 % of the optimum (the K a KNN would need).
    let (mut oracle_within, mut ranks, mut spread_ranks) = (0usize, Vec::new(), Vec::new());
    let mut spread_col = Column::default();
    // Each proposal's convex program solved by a solver set up for it alone, and by one
    // kept solver a problem (set up for the first, the others written into its data).
    let (mut own_t, mut kept_t, mut strategies) = (0.0, 0.0, 0usize);
    let (mut seeded_t, mut grown, mut seeded_grown) = (0.0, 0usize, 0usize);
    for i in 0..n {
        let theta = family.theta(seed, i);
        let (problem, settings) = family.problem(&theta).unwrap();
        binaries.push(problem.program(&settings).unwrap().binaries());
        let t = Instant::now();
        let exact = problem.solve(&settings);
        let te = t.elapsed().as_secs_f64();
        let proposals = knn.propose(&theta, 10);
        let t = Instant::now();
        let own: Vec<_> = proposals.iter().map(|st| problem.solve_strategy(&settings, st, None).ok().flatten().map(|p| p.solution.objective)).collect();
        own_t += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut solver = StrategySolver::new(&problem, &settings, proposals[0]).unwrap();
        let kept: Vec<_> = proposals.iter().map(|st| solver.solve(st).ok().flatten().map(|p| p.solution.objective)).collect();
        kept_t += t.elapsed().as_secs_f64();
        grown += solver.grown();
        // Seeded with the proposals' stored active rows, as a learned plan's solvers are.
        let samples = knn.propose_samples(&theta, 10);
        let seed: std::collections::BTreeSet<&str> = samples.iter().flat_map(|s| s.active.iter().flatten().map(String::as_str)).collect();
        let seed: Vec<&str> = seed.into_iter().collect();
        let t = Instant::now();
        let mut seeded = StrategySolver::seeded(&problem, &settings, proposals[0], &seed).unwrap();
        let from_seed: Vec<_> = proposals.iter().map(|st| seeded.solve(st).ok().flatten().map(|p| p.solution.objective)).collect();
        seeded_t += t.elapsed().as_secs_f64();
        seeded_grown += seeded.grown();
        strategies += proposals.len();
        for (o, k) in own.iter().zip(&from_seed) {
            assert_eq!(o.is_some(), k.is_some(), "problem {i}: a strategy feasible to one solver only");
            if let (Some(o), Some(k)) = (o, k) {
                assert!((o - k).abs() <= 1e-6 * o.abs().max(1.0), "problem {i}: {o} by its own solver, {k} by the seeded one");
            }
        }
        for (o, k) in own.iter().zip(&kept) {
            assert_eq!(o.is_some(), k.is_some(), "problem {i}: a strategy feasible to one solver only");
            if let (Some(o), Some(k)) = (o, k) {
                assert!((o - k).abs() <= 1e-6 * o.abs().max(1.0), "problem {i}: {o} by its own solver, {k} by the kept one");
            }
        }
        let t = Instant::now();
        let learned = plan(&problem, &settings, &knn, &theta, &KnnSettings { fallback: false, ..KnnSettings::default() });
        let tk = t.elapsed().as_secs_f64();
        // Without the relaxation's bound (online replanning), at K = 10, 3 and 1.
        let unbounded: Vec<_> = UNBOUNDED
            .iter()
            .map(|&neighbours| {
                let t = Instant::now();
                let l = plan(&problem, &settings, &knn, &theta, &KnnSettings { neighbours, bound: false, fallback: false });
                (l, t.elapsed().as_secs_f64())
            })
            .collect();
        let subset_plans: Vec<_> = subset_knns
            .iter()
            .map(|k| {
                let t = Instant::now();
                let l = plan(&problem, &settings, k, &theta, &KnnSettings { bound: false, fallback: false, ..KnnSettings::default() });
                (l, t.elapsed().as_secs_f64())
            })
            .collect();
        let t = Instant::now();
        let spread_plan = plan(&problem, &settings, &spread_knn, &theta, &KnnSettings { bound: false, fallback: false, ..KnnSettings::default() });
        let tm = t.elapsed().as_secs_f64();
        let all = knn.propose(&theta, usize::MAX);
        let mut solver = StrategySolver::new(&problem, &settings, all[0]).unwrap();
        let values: Vec<Option<f64>> = all.iter().map(|st| solver.solve(st).ok().flatten().map(|p| p.solution.objective)).collect();
        let t = Instant::now();
        let reduced = reduce::plan(&problem, &settings, &model, &theta, false);
        let tr = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let reduced_one = reduce::plan(&problem, &settings, &one, &theta, false);
        let to = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let reduced_wide = reduce::plan(&problem, &settings, &wide, &theta, false);
        let tw = t.elapsed().as_secs_f64();
        let exact = match exact {
            Ok(e) => e,
            Err(e) => {
                println!("problem {i}: exact: {e}; learned: {}", learned.map(|l| l.plan.solution.objective.to_string()).unwrap_or_else(|e| e.to_string()));
                continue;
            }
        };
        exact_t.push(te);
        exact_solved += 1;
        exact_nodes += exact.solution.nodes;
        let optimum = exact.solution.objective;
        println!("problem {i}: exact {optimum:.6} ({} nodes, {te:.3} s)", exact.solution.nodes);
        println!("  KNN {}", knn_col.add(learned, tk, optimum));
        for ((l, t), (&k, col)) in unbounded.into_iter().zip(UNBOUNDED.iter().zip(&mut unbounded_cols)) {
            println!("  KNN, K = {k}, no bound {}", col.add(l, t, optimum));
        }
        for ((l, t), (&m, col)) in subset_plans.into_iter().zip(SUBSETS.iter().zip(&mut subset_cols)) {
            println!("  KNN, K = 10, no bound, the first {m} problems {}", col.add(l, t, optimum));
        }
        let best = values.iter().flatten().copied().fold(f64::INFINITY, f64::min);
        let rank = values.iter().position(|v| v.is_some_and(|v| (v - optimum) / optimum.abs() <= 0.01)).map(|r| r + 1);
        if rank.is_some() {
            oracle_within += 1;
        }
        ranks.push(rank);
        let value: std::collections::HashMap<&planners::posture::Strategy, Option<f64>> = all.iter().copied().zip(values.iter().copied()).collect();
        let spread_rank = spread_knn.propose(&theta, usize::MAX).iter().position(|st| value[st].is_some_and(|v| (v - optimum) / optimum.abs() <= 0.01)).map(|r| r + 1);
        spread_ranks.push(spread_rank);
        println!("  KNN, K = 10, no bound, by θ's spread alone {} (the first within 1 % the {} nearest)", spread_col.add(spread_plan, tm, optimum), spread_rank.map_or("none".to_string(), |r| format!("{r}th")));
        println!("  the dataset's best of {} strategies: {best:.6} (+{:.2} %), the first within 1 % the {} nearest", all.len(), 100.0 * (best - optimum) / optimum.abs(), rank.map_or("none".to_string(), |r| format!("{r}th")));
        println!("  ReDUCE {}", reduce_col.add(reduced, tr, optimum));
        println!("  ReDUCE, one cluster {}", one_col.add(reduced_one, to, optimum));
        println!("  ReDUCE, radius {} {}", wide_settings.radius, wide_col.add(reduced_wide, tw, optimum));
    }
    let distinct = {
        let mut s: Vec<_> = data.samples.iter().filter_map(|s| s.strategy.as_ref()).collect();
        s.sort_by_key(|s| format!("{s:?}"));
        s.dedup();
        s.len()
    };
    println!("{} training problems ({distinct} distinct strategies), {n} test problems (seed {seed}):", data.samples.len());
    let open: Vec<usize> = model.clusters.iter().map(|c| c.open_choices()).collect();
    println!("  ReDUCE model: {} clusters ({:?} members), open region choices {:?} (the whole programs have {}-{} binaries), fitted in {:.3} s", model.clusters.len(), model.clusters.iter().map(|c| c.members.len()).collect::<Vec<_>>(), open, binaries.iter().min().unwrap_or(&0), binaries.iter().max().unwrap_or(&0), fit_time);
    println!("  exact branch-and-bound: {exact_solved}/{n} solved, {:.1} nodes a plan, mean {:.3} s, median {:.3} s", exact_nodes as f64 / exact_solved.max(1) as f64, mean(&exact_t), median(&exact_t));
    println!(
        "  a strategy's convex program, one thread: {:.2} ms by a solver set up for it alone (every row), {:.2} ms by one kept solver a problem ({:.2}x; its lazy rows grew {grown} times), {:.2} ms by one seeded with the proposals' active rows ({:.2}x; grew {seeded_grown} times); {strategies} strategies",
        1e3 * own_t / strategies.max(1) as f64,
        1e3 * kept_t / strategies.max(1) as f64,
        own_t / kept_t.max(1e-12),
        1e3 * seeded_t / strategies.max(1) as f64,
        own_t / seeded_t.max(1e-12)
    );
    knn_col.report("KNN, K = 10", exact_solved, mean(&exact_t));
    for (k, col) in UNBOUNDED.iter().zip(&unbounded_cols) {
        col.report(&format!("KNN, K = {k}, no relaxation bound"), exact_solved, mean(&exact_t));
    }
    reduce_col.report(&format!("ReDUCE (the forest's {} most voted clusters, each its reduced program, the best kept), radius {}", ReduceSettings::default().clusters, ReduceSettings::default().radius), exact_solved, mean(&exact_t));
    one_col.report("ReDUCE, the forest's one cluster", exact_solved, mean(&exact_t));
    println!("  ReDUCE model, radius {}: {} clusters, open region choices up to {}", wide_settings.radius, wide.clusters.len(), wide.clusters.iter().map(|c| c.open_choices()).max().unwrap_or(0));
    wide_col.report(&format!("ReDUCE, radius {}, one cluster", wide_settings.radius), exact_solved, mean(&exact_t));
    for (m, col) in SUBSETS.iter().zip(&subset_cols) {
        col.report(&format!("KNN, K = 10, no relaxation bound, the dataset's first {m} problems"), exact_solved, mean(&exact_t));
    }
    let need = |ranks: &[Option<usize>], share: f64| {
        let mut found: Vec<usize> = ranks.iter().flatten().copied().collect();
        found.sort_unstable();
        let k = found.get(((share * exact_solved as f64).ceil() as usize).saturating_sub(1)).map_or("more than the dataset has".to_string(), |k| k.to_string());
        (found, k)
    };
    let (found, k90) = need(&ranks, 0.90);
    println!(
        "  the learned metric: weights {:?} on θ's spread-scaled components {:?}; the dataset's problems finding their own strategy among their 10 nearest: {} of {} by the spread alone, {} weighted; fitted in {metric_time:.3} s",
        metric.weights, data.header.theta, metric.matched_unweighted, metric.judged, metric.matched
    );
    println!(
        "  the dataset's best strategy (all its distinct strategies solved): {oracle_within}/{exact_solved} within 1 % of the optimum ({:.0} %); by the learned metric the first within 1 % is the K-th nearest, K = {found:?}; K for 90 %: {k90}, for 95 %: {}",
        100.0 * oracle_within as f64 / exact_solved.max(1) as f64,
        need(&ranks, 0.95).1
    );
    let (found, k90) = need(&spread_ranks, 0.90);
    println!("  by θ's spread alone: K = {found:?}; K for 90 %: {k90}, for 95 %: {}", need(&spread_ranks, 0.95).1);
    spread_col.report("KNN, K = 10, no relaxation bound, by θ's spread alone", exact_solved, mean(&exact_t));
}
