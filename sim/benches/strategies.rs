//! Learned integer strategies against the exact branch-and-bound (issue 18, item 2;
//! dissertation chapter 7, reported as chapter 8 reports its methods): problems of the
//! step climb's family kept out of the shipped dataset (another seed), each solved
//! exactly and from the K nearest strategies (one convex program each, plus the
//! relaxation for the bound). Prints the share solved, the share within 1 % of the
//! optimum and the times, side by side. Targets: <= 10 ms a plan, >= 95 % within 1 %.
//!
//! Run: `cargo bench -p sim --bench strategies` (`-- N` test problems, default 20).

use planners::strategies::{plan, Dataset, Knn};
use sim::posture_data::Family;
use sim::Loaded;
use std::time::Instant;

fn main() {
    let n: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(20);
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let data = Dataset::read(std::path::Path::new(&format!("{root}/worlds/strategies/climb_step.jsonl"))).unwrap();
    let family = Family::of(Loaded::load(format!("{root}/worlds/scenarios/climb_step.toml")).unwrap()).unwrap();
    let knn = Knn::new(&data);
    let seed = data.header.seed + 1000; // problems the dataset has not seen
    let (mut exact_t, mut learned_t) = (Vec::new(), Vec::new());
    let (mut exact_solved, mut learned_solved, mut within, mut fallbacks, mut exact_nodes) = (0, 0, 0, 0, 0);
    for i in 0..n {
        let theta = family.theta(seed, i);
        let (problem, settings) = family.problem(&theta).unwrap();
        let t = Instant::now();
        let exact = problem.solve(&settings);
        exact_t.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        let learned = plan(&problem, &settings, &knn, &theta, 10, false);
        learned_t.push(t.elapsed().as_secs_f64());
        let exact = match exact {
            Ok(e) => e,
            Err(e) => {
                println!("problem {i}: exact: {e}; learned: {}", match &learned { Ok(l) => format!("{:.6} ({} of {} feasible, gap {:.1e})", l.plan.solution.objective, l.feasible, l.tried, l.plan.solution.gap), Err(e) => e.to_string() });
                continue;
            }
        };
        exact_solved += 1;
        exact_nodes += exact.solution.nodes;
        match learned {
            Ok(l) => {
                learned_solved += 1;
                let rel = (l.plan.solution.objective - exact.solution.objective) / exact.solution.objective.abs();
                if rel <= 0.01 {
                    within += 1;
                }
                println!("problem {i}: exact {:.6} ({} nodes, {:.3} s); learned {:.6} (+{:.2} %, {} of {} feasible, gap to the bound {:.1e}, {:.3} s)", exact.solution.objective, exact.solution.nodes, exact_t[i], l.plan.solution.objective, rel * 100.0, l.feasible, l.tried, l.plan.solution.gap, learned_t[i]);
            }
            Err(e) => {
                fallbacks += 1;
                println!("problem {i}: exact {:.6}; learned: {e}", exact.solution.objective);
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    println!("{} training problems ({} distinct strategies), {n} test problems (seed {seed}):", data.samples.len(), {
        let mut s: Vec<_> = data.samples.iter().filter_map(|s| s.strategy.as_ref()).collect();
        s.sort_by_key(|s| format!("{s:?}"));
        s.dedup();
        s.len()
    });
    println!("  exact branch-and-bound: {exact_solved}/{n} solved, {:.1} nodes a plan, mean {:.3} s, median {:.3} s", exact_nodes as f64 / exact_solved.max(1) as f64, mean(&exact_t), median(&exact_t));
    println!(
        "  KNN, K = 10: {learned_solved}/{exact_solved} solved ({fallbacks} would fall back to the exact), {within} within 1 % of the optimum ({:.0} %), mean {:.3} s, median {:.3} s -> {:.1}x faster than exact; targets: <= 10 ms a plan ({}), >= 95 % within 1 % ({})",
        100.0 * within as f64 / exact_solved.max(1) as f64,
        mean(&learned_t),
        median(&learned_t),
        mean(&exact_t) / mean(&learned_t).max(1e-12),
        if median(&learned_t) <= 0.01 { "met" } else { "NOT met" },
        if within as f64 >= 0.95 * exact_solved as f64 { "met" } else { "NOT met" }
    );
}
