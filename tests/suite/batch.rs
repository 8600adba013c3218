//! Sweeps: the same results whatever the parallelism, sharding or interruptions; clear
//! errors; the map; and Fig 5.7's physics: more friction never makes a posture infeasible.

use crate::common;

use sim::batch::{merge, run_batch, BatchOptions, PointOutcome, PointResult, Shard};
use std::path::{Path, PathBuf};
use worlds::Sweep;

fn small_sweep(dir: &Path, mode: &str) -> Sweep {
    alpha_mu_sweep(dir, "brace.toml", mode, [0.1, 0.9, 3.0])
}

/// A sweep of `scenario` (in worlds/scenarios) over α 0, 20, 40° and μ `[from, to, steps]`.
fn alpha_mu_sweep(dir: &Path, scenario: &str, mode: &str, [from, to, steps]: [f64; 3]) -> Sweep {
    let scenario = common::root().join("worlds/scenarios").join(scenario);
    let text = format!(
        "name = 'small'\nscenario = '{}'\nmode = '{mode}'\n[params]\nalpha_deg = {{ from = 0.0, to = 40.0, steps = 3 }}\nmu = {{ from = {from:?}, to = {to:?}, steps = {} }}\n",
        scenario.display(),
        steps as usize
    );
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    Sweep::load(&path).unwrap()
}

fn options(out: PathBuf, jobs: usize, shard: Shard) -> BatchOptions {
    BatchOptions { jobs, shard, out_dir: out, max_points: None, progress: false }
}

/// Results without the wall time, by index.
fn strip(mut r: Vec<PointResult>) -> Vec<PointResult> {
    r.sort_by_key(|p| p.index);
    for p in &mut r {
        p.wall_time = 0.0;
    }
    r
}

#[test]
fn jobs_shards_and_merges_give_the_same_results() {
    let dir = common::scratch("batch-same");
    let sweep = small_sweep(&dir, "plan");
    let one = strip(run_batch(&sweep, &options(dir.join("j1"), 1, Shard::ALL)).unwrap().results);
    let two = strip(run_batch(&sweep, &options(dir.join("j2"), 2, Shard::ALL)).unwrap().results);
    assert_eq!(one.len(), 9);
    assert_eq!(one, two);
    for k in 0..3 {
        let s = run_batch(&sweep, &options(dir.join("shards"), 2, Shard { index: k, count: 3 })).unwrap();
        assert_eq!(s.ran, 3);
    }
    let merged = strip(merge(&[dir.join("shards")], &dir.join("merged")).unwrap());
    assert_eq!(one, merged);
    assert_eq!(strip(sim::batch::read_results(&dir.join("merged/results.jsonl"))), one);
    // Both outcomes occur: the sweep is not trivial.
    assert!(one.iter().any(|r| r.outcome == PointOutcome::Feasible) && one.iter().any(|r| r.outcome != PointOutcome::Feasible));
}

#[test]
fn an_interrupted_and_resumed_sweep_gives_the_same_results() {
    let dir = common::scratch("batch-resume");
    let sweep = small_sweep(&dir, "plan");
    let whole = strip(run_batch(&sweep, &options(dir.join("whole"), 2, Shard::ALL)).unwrap().results);
    let mut first = options(dir.join("parts"), 2, Shard::ALL);
    first.max_points = Some(4);
    let part = run_batch(&sweep, &first).unwrap();
    assert_eq!((part.ran, part.results.len()), (4, 4));
    // A line cut short by the interruption is ignored and its point run again.
    let jsonl = dir.join("parts/results.jsonl");
    let mut text = std::fs::read_to_string(&jsonl).unwrap();
    text.push_str("{\"index\": 8, \"mode\": \"pl");
    std::fs::write(&jsonl, text).unwrap();
    let rest = run_batch(&sweep, &options(dir.join("parts"), 2, Shard::ALL)).unwrap();
    assert_eq!((rest.skipped, rest.ran), (4, 5));
    assert_eq!(strip(rest.results), whole);
    // And the file holds them all: the first new line is not glued to the cut one.
    assert_eq!(strip(sim::batch::read_results(&jsonl)), whole);
}

#[test]
fn sweep_values_are_checked_like_scenario_values() {
    let dir = common::scratch("batch-values");
    for (params, field) in [
        ("torque_limit = { from = -5.0, to = 10.0, steps = 3 }", "params.torque_limit.from"),
        ("p_gain = { from = 100.0, to = 20000.0, steps = 3 }", "params.p_gain.to"),
        ("mu = { from = -0.1, to = 1.0, steps = 3 }", "params.mu.from"),
        ("alpha_deg = { from = 0.0, to = 90.0, steps = 3 }", "params.alpha_deg.to"),
        ("imu_noise = { from = 0.0, to = 5.0, steps = 3 }", "params.imu_noise.to"),
        ("bus_jitter = { from = -0.001, to = 0.001, steps = 3 }", "params.bus_jitter.from"),
        ("seed = { from = -1.0, to = 3.0, steps = 5 }", "params.seed.from"),
        ("mu = { from = 0.1, to = 1.0, steps = 100000 }\npayload = { from = 0.0, to = 1.0, steps = 100000 }\np_gain = { from = 1.0, to = 900.0, steps = 100000 }", "params"),
    ] {
        let path = dir.join("bad.toml");
        std::fs::write(&path, format!("name = 'bad'\nscenario = 'x.toml'\nmode = 'plan'\n[params]\n{params}\n")).unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_chimney")).args(["batch", path.to_str().unwrap()]).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{field}: {e}");
        assert!(e.contains("bad.toml") && e.contains(field) && !e.contains("panicked"), "{field}: {e}");
    }
}

#[test]
fn a_point_whose_worker_panics_is_an_error_not_a_gap() {
    let dir = common::scratch("batch-panic");
    let sweep = small_sweep(&dir, "plan");
    let point = &sweep.points()[4];
    let r = sim::batch::guard(&sweep, point, || panic!("index out of bounds"));
    assert_eq!(r.outcome, PointOutcome::Error);
    assert_eq!(r.index, point.index);
    assert!(r.reason.contains("panicked") && r.reason.contains("index out of bounds"), "{}", r.reason);
    assert_eq!(r.params.len(), 2);
}

#[test]
fn a_simulated_sweep_judges_success_and_failure() {
    let dir = common::scratch("batch-sim");
    let scenario = common::root().join("worlds/scenarios/brace.toml");
    let text = format!("name = 'sim'\nscenario = '{}'\nmode = 'simulate'\n[params]\nmu = {{ from = 0.15, to = 1.0, steps = 2 }}\n", scenario.display());
    std::fs::write(dir.join("sim.toml"), text).unwrap();
    let mut sweep = Sweep::load(dir.join("sim.toml")).unwrap();
    sweep.path = dir.join("sim.toml");
    let r = strip(run_batch(&sweep, &options(dir.join("out"), 2, Shard::ALL)).unwrap().results);
    assert_eq!(r[0].outcome, PointOutcome::Failure, "mu 0.15 slides: {}", r[0].reason);
    assert_eq!(r[1].outcome, PointOutcome::Success, "mu 1.0 holds: {}", r[1].reason);
    assert!(r[1].metrics["creep_speed"] < 1e-4);
}

#[test]
fn a_bad_parameter_name_is_a_clear_error() {
    let dir = common::scratch("batch-bad");
    let path = dir.join("bad.toml");
    std::fs::write(&path, "name = 'bad'\nscenario = 'x.toml'\nmode = 'plan'\n[params]\nfriction = { from = 0.1, to = 1.0, steps = 3 }\n").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_chimney")).args(["batch", path.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("bad.toml") && e.contains("friction") && e.contains("mu"), "{e}");
}

#[test]
fn the_fig_5_7_sweep_draws_a_map_and_friction_is_monotone() {
    let dir = common::scratch("batch-fig57");
    let sweep = Sweep::load(common::root().join("worlds/sweeps/alpha_mu.toml")).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_chimney"))
        .args(["batch", "worlds/sweeps/alpha_mu.toml", "--jobs", "2", "--out"])
        .arg(dir.join("out"))
        .current_dir(common::root())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let results = sim::batch::read_results(&dir.join("out/results.jsonl"));
    assert_eq!(results.len(), sweep.points().len());
    assert_eq!(results.len(), 400);
    // The PNG is there, with the right size (IHDR width and height).
    let png = std::fs::read(dir.join("out/map.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
    assert_eq!((w, h), (sim::plot::WIDTH, sim::plot::HEIGHT));
    // And the SVG, readable without the README: the sweep's name, the axes, their tick
    // values and a legend of the outcomes.
    let svg = std::fs::read_to_string(dir.join("out/map.svg")).unwrap();
    for text in ["alpha_mu: 400 points, planned", "α, walls&apos; angle (°)", "μ, friction coefficient", "\n55\n", "\n0.5\n", "\nfeasible\n", "infeasible: force", "infeasible: kinematics"] {
        assert!(svg.contains(text), "the map lacks `{text}`");
    }
    // At fixed alpha, feasibility is monotone in mu.
    let mut alphas: Vec<f64> = results.iter().map(|r| r.params["alpha_deg"]).collect();
    alphas.sort_by(f64::total_cmp);
    alphas.dedup();
    let mut kinds = std::collections::BTreeSet::new();
    for a in alphas {
        let mut row: Vec<&PointResult> = results.iter().filter(|r| r.params["alpha_deg"] == a).collect();
        row.sort_by(|x, y| x.params["mu"].total_cmp(&y.params["mu"]));
        let first = row.iter().position(|r| r.outcome == PointOutcome::Feasible);
        if let Some(i) = first {
            assert!(row[i..].iter().all(|r| r.outcome == PointOutcome::Feasible), "alpha {a}: feasibility lost at higher mu");
        }
        kinds.extend(row.iter().map(|r| r.outcome));
    }
    // Fig 5.7 has all three regions.
    assert!(kinds.contains(&PointOutcome::Feasible) && kinds.contains(&PointOutcome::InfeasibleForce) && kinds.contains(&PointOutcome::InfeasibleKinematics), "{kinds:?}");
}

#[test]
fn shards_come_from_the_cluster_environment() {
    assert_eq!(Shard::parse("2/8").unwrap(), Shard { index: 2, count: 8 });
    assert!(Shard::parse("8/8").is_err() && Shard::parse("x").is_err());
}

#[test]
fn every_shipped_sweep_loads_and_names_its_points() {
    for entry in std::fs::read_dir(common::root().join("worlds/sweeps")).unwrap() {
        let path = entry.unwrap().path();
        let sweep = Sweep::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let base = sim::Loaded::load(sweep.scenario_path()).unwrap();
        let points = sweep.points();
        assert!(!points.is_empty(), "{}", path.display());
        // Every parameter applies to the base scenario.
        sim::batch::apply(&base, &points[points.len() - 1]).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

/// A climb's sweep in plan mode plans every point as `chimney run` would (posture plan
/// with this point's footholds, the force plans of every instant, the schedule): more
/// friction never makes a climb infeasible, and the three verdicts are where the physics
/// puts them (walls at 40° out of the stance's reach, μ 0.2 below what S_μ = 1.8 needs).
#[test]
fn a_climb_sweep_plans_every_point_and_friction_is_monotone() {
    let dir = common::scratch("batch-climb");
    let sweep = alpha_mu_sweep(&dir, "climb_parallel.toml", "plan", [0.2, 1.0, 5.0]);
    let results = strip(run_batch(&sweep, &options(dir.join("out"), 2, Shard::ALL)).unwrap().results);
    assert_eq!(results.len(), 15);
    let at = |a: f64, m: f64| results.iter().find(|r| (r.params["alpha_deg"] - a).abs() < 1e-9 && (r.params["mu"] - m).abs() < 1e-9).unwrap();
    for a in [0.0, 20.0, 40.0] {
        let row: Vec<PointOutcome> = [0.2, 0.4, 0.6, 0.8, 1.0].iter().map(|&m| at(a, m).outcome).collect();
        println!("alpha {a}: {row:?}");
        if let Some(i) = row.iter().position(|o| *o == PointOutcome::Feasible) {
            assert!(row[i..].iter().all(|o| *o == PointOutcome::Feasible), "alpha {a}: feasibility lost at higher mu: {row:?}");
        }
    }
    for a in [0.0, 20.0] {
        let r = at(a, 1.0);
        assert_eq!(r.outcome, PointOutcome::Feasible, "{}", r.reason);
        assert!(r.metrics["planned_climb"] >= 0.5 && r.metrics["s_mu"] >= 1.8 - 1e-6 && r.metrics["posture_nodes"] >= 1.0, "{:?}", r.metrics);
        assert_eq!(at(a, 0.2).outcome, PointOutcome::InfeasibleForce, "{}", at(a, 0.2).reason);
    }
    assert!([0.2, 1.0].iter().all(|&m| at(40.0, m).outcome == PointOutcome::InfeasibleKinematics), "{}", at(40.0, 1.0).reason);
}
