//! Coupled planner benchmarks (issue 17, section 5.2), against Table 5.3 (Gurobi on an
//! i5-6260U in the dissertation; our branch-and-bound over Clarabel here, 2 cores):
//! - the 2-stage convex planner, 8 rounds, parallel walls of uniform μ (P1 is one convex
//!   program: no regions to choose), P1 and P2 (the force plan of every instant);
//! - the MICP with envelope (P1 with the regions' binaries), 4 and 8 rounds, between walls
//!   with μ = 0 patches (climb_patches.toml, its node limit);
//! - the baseline measured in the same run: the decoupled posture plan of the same
//!   problems (section 5.1.3), which knows nothing of the forces;
//! - the MICP without envelope, 4 rounds: the accurate formulation (each moment's
//!   envelope piecewise on a grid of the arms, a binary a cell), against P1 with the
//!   envelope in the same run.
//!
//! Run: `cargo bench -p sim --bench coupled`.

use planners::control::gait::{schedule, GaitSettings};
use sim::Loaded;
use std::time::Instant;

struct Measured {
    p1: f64,
    p2: Option<f64>,
    decoupled: f64,
    line: String,
}

fn measure(name: &str, rounds: usize, height: Option<f64>, coupled: bool) -> Measured {
    let setup = Loaded::load(format!("{}/../worlds/scenarios/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let worlds::Task::Climb(mut task) = setup.scenario.task.clone() else { unreachable!() };
    task.posture.insert("rounds".into(), toml::Value::Integer(rounds as i64));
    if let Some(h) = height {
        task.height = h;
    }
    if coupled && task.coupled.is_none() {
        task.coupled = Some(toml::Table::new());
    }
    let stance = sim::stance::plan_stance(&setup.robot, &setup.world, &setup.scenario, &[]).unwrap();
    let (problem, ps, _, order) = sim::tasks::climb::posture_problem(&setup.robot, &setup.world, &setup.scenario, &task, &stance, &[]).unwrap();
    let started = Instant::now();
    let decoupled = sim::tasks::climb::exact(&problem, &ps).unwrap();
    let decoupled_time = started.elapsed().as_secs_f64();
    let c = sim::tasks::climb::coupled::coupled_problem(&setup.robot, &setup.scenario, &task, &problem, &ps, &order).unwrap().unwrap();
    let force = sim::stance::force_settings(setup.scenario.stance.force_plan.as_ref(), setup.scenario.physics.gravity);
    let started = Instant::now();
    let plan = c.problem.solve(&ps, &c.settings).unwrap();
    let p1 = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let p2 = schedule(&setup.robot, &plan.plan, &order, &force, &GaitSettings::default()).ok().map(|_| started.elapsed().as_secs_f64());
    let line = format!(
        "{} variables ({} binary), {} constraints, {} instants; {} nodes, gap {:.1e}{}; moments relaxed {:.1} N·m; decoupled posture plan {:.3} s ({} nodes, objective {:.4} vs P1's {:.4})",
        plan.variables,
        plan.binaries,
        plan.constraints,
        plan.forces.len(),
        plan.p1.nodes,
        plan.p1.gap,
        if plan.p1.proven { " proven" } else { " NOT proven" },
        plan.moment_residual,
        decoupled_time,
        decoupled.solution.nodes,
        decoupled.solution.objective,
        plan.p1.objective
    );
    Measured { p1, p2, decoupled: decoupled_time, line }
}

fn main() {
    println!("Table 5.3 (vertical two flat walls; dissertation: Gurobi, i5-6260U) against chimney here:");
    let convex = measure("climb_parallel.toml", 8, None, true);
    let p2 = convex.p2.expect("the parallel walls' plan has its forces");
    println!(
        "2-stage convex, 8 rounds: P1 {:.3} s + P2 {:.3} s = {:.3} s (dissertation 0.16 s, target 0.05 s: {:.1}x the target); {:.1}x the decoupled posture plan's {:.3} s; {}",
        convex.p1,
        p2,
        convex.p1 + p2,
        (convex.p1 + p2) / 0.05,
        convex.p1 / convex.decoupled,
        convex.decoupled,
        convex.line
    );
    for (rounds, height, paper, target) in [(4, None, 33.0, 3.0), (8, Some(0.8), 152.0, 15.0)] {
        let m = measure("climb_patches.toml", rounds, height, true);
        println!(
            "MICP with envelope, {rounds} rounds (mu = 0 patches): P1 {:.2} s (dissertation {paper} s, target {target} s: {:.2}x the target), P2 {}; {:.1}x the decoupled posture plan's {:.2} s; {}",
            m.p1,
            m.p1 / target,
            m.p2.map_or("found no forces (the refinement would follow)".to_string(), |t| format!("{t:.3} s")),
            m.p1 / m.decoupled,
            m.decoupled,
            m.line
        );
    }
    // The same 4-round program with the accurate formulation in place of the envelope.
    let setup = Loaded::load(format!("{}/../worlds/scenarios/climb_patches.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let worlds::Task::Climb(mut task) = setup.scenario.task.clone() else { unreachable!() };
    task.posture.insert("rounds".into(), toml::Value::Integer(4));
    let stance = sim::stance::plan_stance(&setup.robot, &setup.world, &setup.scenario, &[]).unwrap();
    let (problem, ps, _, order) = sim::tasks::climb::posture_problem(&setup.robot, &setup.world, &setup.scenario, &task, &stance, &[]).unwrap();
    let c = sim::tasks::climb::coupled::coupled_problem(&setup.robot, &setup.scenario, &task, &problem, &ps, &order).unwrap().unwrap();
    let with = c.problem.solve_p1(&ps, &c.settings).unwrap();
    for cells in [2, 4] {
        let started = Instant::now();
        let accurate = c.problem.solve_accurate(&ps, &c.settings, cells);
        let t = started.elapsed().as_secs_f64();
        match accurate {
            Ok(a) => println!(
                "MICP without envelope (the accurate formulation: {cells} cells an arm axis), 4 rounds: {t:.2} s (dissertation 91 s), {} variables ({} binary), {} nodes, gap {:.1e}{}, moments relaxed {:.1} N·m, objective {:.4}; the envelope's speed-up {}{:.1}x (P1 {:.2} s, objective {:.4}, moments relaxed {:.1} N·m)",
                a.variables, a.binaries, a.p1.nodes, a.p1.gap, if a.p1.proven { " proven" } else { " NOT proven" }, a.moment_residual, a.p1.objective, if a.p1.proven { "" } else { "at least " }, t / with.p1.time, with.p1.time, with.p1.objective, with.moment_residual
            ),
            Err(e) => println!("MICP without envelope (the accurate formulation: {cells} cells an arm axis), 4 rounds: no plan in {t:.2} s ({e}); P1 with the envelope {:.2} s: the envelope's speed-up at least {:.1}x", with.p1.time, t / with.p1.time),
        }
    }
}
