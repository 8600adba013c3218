//! Climbing benchmarks (issue 7).
//! - The posture plan of the 8-round obstacle scenario, and the whole plan (posture plan,
//!   the force plans of its 96 critical instants and the start). Dissertation Table
//!   5.1 (Gurobi, i7-8750H): 420 ms and 1.38 s. Targets: at most 100 ms and 150 ms.
//! - The wall time of each simulated climb, and its real-time factor, in each
//!   articulation (one multibody for the robot, one per leg; issue 19: >= 10x).
//!
//! - The obstacle plan's exported model (MPS) solved by SCIP in the same run, for an
//!   outside reference (issue 18), where `CHIMNEY_PYTHON` names a Python with pyscipopt
//!   (`.ci/run` installs one in ~/.cache/chimney/venv); `-- --scip-limit S` sets its time
//!   limit (default 300 s).
//!
//! Run: `cargo bench -p sim --bench climb` (`-- plan` for the planning part only).

use sim::{run, Loaded, RunOptions, Setup};
use std::time::Instant;

fn scenario(name: &str) -> Loaded {
    Loaded::load(format!("{}/../worlds/scenarios/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn plan(name: &str) -> (f64, f64, sim::tasks::climb::ClimbPlan) {
    let setup = scenario(name);
    let worlds::Task::Climb(task) = &setup.scenario.task else { unreachable!() };
    let stance = sim::stance::plan_stance(&setup.robot, &setup.world, &setup.scenario, &[]).unwrap();
    let grippers = sim::grasp::fit_grippers(&setup.robot, &setup.world).unwrap();
    let t = Instant::now();
    let p = sim::tasks::climb::plan_climb(&setup.robot, &setup.world, &setup.scenario, task, &stance, &grippers).unwrap();
    let whole = t.elapsed().as_secs_f64();
    (p.plan.solution.time, whole, p)
}

/// The obstacle climb's posture problem and settings, its task changed by `edit` (the
/// world has no holds: no grippers to fit).
fn obstacle_problem(edit: impl FnOnce(&mut worlds::ClimbTask)) -> (planners::posture::PostureProblem, planners::posture::PostureSettings) {
    let setup = scenario("climb_obstacle.toml");
    let worlds::Task::Climb(task) = &setup.scenario.task else { unreachable!() };
    let mut task = task.clone();
    edit(&mut task);
    let stance = sim::stance::plan_stance(&setup.robot, &setup.world, &setup.scenario, &[]).unwrap();
    let (problem, settings, _, _) = sim::tasks::climb::posture_problem(&setup.robot, &setup.world, &setup.scenario, &task, &stance, &[]).unwrap();
    (problem, settings)
}

fn main() {
    let plan_only = std::env::args().any(|a| a == "plan");
    // Median of 3 (each plan is deterministic; only the time varies).
    let mut runs: Vec<(f64, f64, sim::tasks::climb::ClimbPlan)> = (0..3).map(|_| plan("climb_obstacle.toml")).collect();
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    runs.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (posture, whole, p) = &runs[1];
    let sol = &p.plan.solution;
    println!(
        "obstacle posture plan (path formulation), {} rounds, {} variables ({} binary), {} constraints: {:.3} s, {} nodes, objective {:.6}, gap {:.1e} ({}) -> {:.1}x the 100 ms target, {:.2}x Gurobi's 420 ms",
        p.plan.rounds.len() - 1,
        p.plan.variables,
        p.plan.binaries,
        p.plan.constraints,
        posture,
        sol.nodes,
        sol.objective,
        sol.gap,
        if sol.proven { "proven" } else { "node limit, not proven" },
        posture / 0.1,
        posture / 0.42
    );
    println!(
        "obstacle whole plan ({} force plans in {:.3} s): {:.3} s -> {:.1}x the 150 ms target, {:.2}x the dissertation's 1.38 s",
        p.schedule.instants.len() + 1,
        p.schedule.force_time,
        whole,
        whole / 0.15,
        whole / 1.38
    );
    // Today's node solvers against the search as first written (a solver set up per
    // node), in the same run: per node and per plan.
    {
        let mut rows = Vec::new();
        use planners::mip::{Branching, NodeSolver};
        for (how, branching) in [(NodeSolver::Rebuilt, Branching::NearestOne), (NodeSolver::Kept, Branching::NearestOne), (NodeSolver::Kept, Branching::PseudoCost)] {
            let (problem, mut settings) = obstacle_problem(|_| {});
            settings.node_solver = how;
            settings.branching = branching;
            let plan = problem.solve(&settings).unwrap();
            let sol = plan.solution;
            println!(
                "obstacle posture plan, node solver {how:?}, branching {branching:?}: {:.3} s, {} nodes ({:.1} ms a node, two at a time; {:.1} interior-point iterations a node), objective {:.6}, gap {:.1e} ({})",
                sol.time,
                sol.nodes,
                1e3 * sol.time / sol.nodes as f64,
                sol.iterations as f64 / sol.nodes as f64,
                sol.objective,
                sol.gap,
                if sol.proven { "proven" } else { "not proven" }
            );
            rows.push(sol);
        }
        println!(
            "  kept / rebuilt: {:.2}x faster a plan, {:.2}x a node; pseudo-costs / nearest one: {:.2}x faster a plan, {:.2}x fewer nodes; optima within {:.2e}; the default (kept, nearest one) {:.1}x the 0.5 s target (issue 18)",
            rows[0].time / rows[1].time,
            (rows[0].time / rows[0].nodes as f64) / (rows[1].time / rows[1].nodes as f64),
            rows[1].time / rows[2].time,
            rows[1].nodes as f64 / rows[2].nodes as f64,
            rows.iter().map(|r| (r.objective - rows[0].objective).abs()).fold(0.0, f64::max),
            rows[1].time / 0.5
        );
    }
    // The same 8 rounds in the hull formulation, with a 400-node budget, for comparison.
    {
        let (problem, settings) = obstacle_problem(|task| {
            task.posture.insert("formulation".into(), toml::Value::String("hull".into()));
            task.posture.insert("max_nodes".into(), toml::Value::Integer(400));
        });
        let plan = problem.solve(&settings).unwrap();
        let sol = &plan.solution;
        println!(
            "obstacle posture plan, hull formulation, 400-node budget: {} variables, {:.3} s, {} nodes, objective {:.6}, gap {:.1e} ({}) -> {:.1}x the 100 ms target",
            plan.variables,
            sol.time,
            sol.nodes,
            sol.objective,
            sol.gap,
            if sol.proven { "proven" } else { "not proven" },
            sol.time / 0.1
        );
    }
    // Toward a 0.65 m goal (issue 18: proven within the scenario's node budget).
    {
        let (problem, settings) = obstacle_problem(|task| task.height = 0.65);
        let plan = problem.solve(&settings).unwrap();
        let sol = &plan.solution;
        println!(
            "obstacle posture plan toward a 0.65 m goal, {}-node budget: {:.3} s, {} nodes ({} interior-point iterations), objective {:.6}, gap {:.1e} ({})",
            settings.max_nodes,
            sol.time,
            sol.nodes,
            sol.iterations,
            sol.objective,
            sol.gap,
            if sol.proven { "proven" } else { "not proven" }
        );
    }
    scip_on_the_obstacle(sol.objective, *posture);
    for name in ["climb_parallel.toml", "climb_step.toml", "climb_angled.toml"] {
        let (posture, whole, p) = plan(name);
        println!("{name}: posture plan {:.3} s ({} binaries, {} nodes, gap {:.1e}), whole plan {whole:.3} s", posture, p.plan.binaries, p.plan.solution.nodes, p.plan.solution.gap);
    }
    if plan_only {
        return;
    }
    // Each climb in each articulation (`[physics] articulation`: one multibody for the
    // robot, the baseline; one per leg), in the same run. Target (issue 19): >= 10x.
    for name in ["climb_parallel.toml", "climb_step.toml", "climb_obstacle.toml", "climb_angled.toml", "scaler_climb.toml"] {
        let mut factors = Vec::new();
        for a in [worlds::Articulation::Robot, worlds::Articulation::Limbs] {
            let mut l = scenario(name);
            l.scenario.physics.articulation = a;
            let setup = Setup::plan(l).unwrap();
            let t = Instant::now(); // the simulation only: the plans are made in the setup
            let r = run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
            let wall = t.elapsed().as_secs_f64();
            let c = r.climb.as_ref().unwrap();
            println!(
                "{name} ({a:?}): {:.1} s simulated ({:.3} m, {} rounds, {}) in {wall:.2} s wall -> {:.1}x real time",
                r.sim_time,
                c.height_climbed,
                c.rounds_done,
                if r.outcome.success { "success" } else { "FAILURE" },
                r.sim_time / wall
            );
            factors.push(r.sim_time / wall);
        }
        println!("  limbs / robot: {:.2}x; target >= 10x real time: {}", factors[1] / factors[0], if factors.iter().any(|&f| f >= 10.0) { "met" } else { "NOT met" });
    }
}

/// SCIP on the obstacle posture plan's MPS export (the path formulation, as the plan
/// above): its status, optimum, bound and time against ours (`objective`, `time` s).
fn scip_on_the_obstacle(objective: f64, time: f64) {
    let args: Vec<String> = std::env::args().collect();
    let limit: f64 = args.iter().position(|a| a == "--scip-limit").and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok()).unwrap_or(300.0);
    let Ok(python) = std::env::var("CHIMNEY_PYTHON") else {
        println!("SCIP on the obstacle model: skipped (set CHIMNEY_PYTHON to a Python with pyscipopt)");
        return;
    };
    let (problem, settings) = obstacle_problem(|_| {});
    let program = problem.program(&settings).unwrap();
    let mps = std::env::temp_dir().join(format!("chimney-obstacle-{}.mps", std::process::id()));
    std::fs::write(&mps, planners::mip::to_mps(&program, "obstacle")).unwrap();
    let script = format!("{}/../tests/python/solve_mps.py", env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new(python).arg(script).arg(&mps).arg(limit.to_string()).output().unwrap();
    let _ = std::fs::remove_file(&mps);
    if !out.status.success() {
        println!("SCIP on the obstacle model: failed: {}", String::from_utf8_lossy(&out.stderr));
        return;
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (obj, bound) = (v["objective"].as_f64().unwrap_or(f64::NAN) + program.constant, v["bound"].as_f64().unwrap_or(f64::NAN) + program.constant);
    println!(
        "SCIP on the obstacle model ({} s limit): {}, objective {obj:.6} (ours {objective:.6}), bound {bound:.6}, gap {:.1e}, {} nodes, {:.1} s -> {:.0}x our {time:.2} s",
        limit,
        v["status"],
        (obj - bound).abs() / obj.abs().max(1e-12),
        v["nodes"],
        v["time"].as_f64().unwrap_or(f64::NAN),
        v["time"].as_f64().unwrap_or(f64::NAN) / time
    );
}
