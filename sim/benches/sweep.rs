//! The 400-point α × μ plan-only sweep of worlds/sweeps/alpha_mu.toml (issue 6).
//! Target: at most 10 s on 2 cores. Also the simulate-mode time per point, and as the
//! baseline measured in the same run, one point alone (plan mode).
//!
//! Run: `cargo bench -p sim --bench sweep`

use sim::batch::{evaluate, run_batch, BatchOptions, Shard};
use std::time::Instant;
use worlds::{Sweep, SweepMode};

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/sweeps/alpha_mu.toml");
    let sweep = Sweep::load(path).unwrap();
    let dir = std::env::temp_dir().join(format!("chimney-sweep-bench-{}", std::process::id()));
    let jobs = std::thread::available_parallelism().map_or(1, |n| n.get());
    let t = Instant::now();
    let s = run_batch(&sweep, &BatchOptions { jobs, shard: Shard::ALL, out_dir: dir.join("plan"), max_points: None, progress: false }).unwrap();
    let plan_time = t.elapsed().as_secs_f64();
    assert_eq!(s.ran, 400);
    let base = sim::Loaded::load(sweep.scenario_path()).unwrap();
    let points = sweep.points();
    let t = Instant::now();
    for p in points.iter().take(50) {
        std::hint::black_box(evaluate(&base, &sweep, p));
    }
    let one = t.elapsed().as_secs_f64() / 50.0;
    let mut sim_sweep = sweep.clone();
    sim_sweep.mode = SweepMode::Simulate;
    let feasible = points.iter().find(|p| p.values[0].1 == 0.0 && p.values[1].1 > 0.9).unwrap();
    let t = Instant::now();
    let r = evaluate(&base, &sim_sweep, feasible);
    let sim_time = t.elapsed().as_secs_f64();
    println!("alpha x mu plan-only sweep, 400 points, {jobs} jobs: {plan_time:.3} s ({:.2} ms a point; one point alone {:.2} ms) -> target <= 10 s {}", plan_time / 400.0 * 1e3, one * 1e3, if plan_time <= 10.0 { "met" } else { "NOT met" });
    println!("simulate mode: {sim_time:.2} s a point ({:?}, {} s of sim time)", r.outcome, base.scenario.duration);
    let _ = std::fs::remove_dir_all(&dir);
}
