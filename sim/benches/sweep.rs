//! The 400-point α × μ plan-only sweep of worlds/sweeps/alpha_mu.toml (issue 6).
//! Target: at most 10 s on 2 cores. Also the simulate-mode time per point, and as the
//! baseline measured in the same run, one point alone (plan mode), and a simulate-mode
//! batch's efficiency on every core against one job (issue 19: > 90 %).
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
    // Batch throughput (issue 19): 8 simulate-mode points that all hold (parallel walls,
    // μ 0.8-1.0: each costs the same) on 1 job, then on every core; efficiency =
    // speed-up / jobs (target > 90 %).
    let n = 8;
    sim_sweep.params.alpha_deg = None;
    sim_sweep.params.mu = Some(worlds::ParamRange { from: 0.8, to: 1.0, steps: n });
    let timed = |j: usize| {
        let t = Instant::now();
        let s = run_batch(&sim_sweep, &BatchOptions { jobs: j, shard: Shard::ALL, out_dir: dir.join(format!("sim{j}")), max_points: Some(n), progress: false }).unwrap();
        assert_eq!(s.ran, n);
        t.elapsed().as_secs_f64()
    };
    let (t1, tn) = (timed(1), timed(jobs));
    let efficiency = t1 / tn / jobs as f64;
    println!(
        "simulate-mode batch, {n} points: 1 job {t1:.2} s ({:.2} points/s), {jobs} jobs {tn:.2} s ({:.2} points/s): efficiency {:.0} % -> target > 90 % {}",
        n as f64 / t1,
        n as f64 / tn,
        efficiency * 100.0,
        if efficiency > 0.9 { "met" } else { "NOT met" }
    );
    let _ = std::fs::remove_dir_all(&dir);
}
