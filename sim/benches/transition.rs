//! Transition benchmarks (issue 16, section 5.3):
//! - the transition plan's solve time for the bricks case at 4 and 5 rounds (the
//!   planner's own sequence; the dissertation gives no times for it), with the 5-round
//!   plan's cost as a ratio of the 4-round one measured in the same run, and the walls'
//!   3-round plan;
//! - the whole run of `transition_walls.toml` (the transition, then 6 rounds up the
//!   walls): its wall time against its simulated time.
//!
//! Run: `cargo bench -p sim --bench transition` (`-- plan` for the planning part only).

use sim::{run, Loaded, RunOptions, Setup};
use std::time::Instant;

fn scenario(name: &str) -> Loaded {
    Loaded::load(format!("{}/../worlds/scenarios/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The transition plan of scenario `name` with `rounds` rounds: its wall time, s, and the plan.
fn plan(name: &str, rounds: Option<usize>) -> (f64, planners::transition::TransitionPlan) {
    let setup = scenario(name);
    let worlds::Task::Climb(task) = &setup.scenario.task else { unreachable!() };
    let mut t = task.transition.clone().expect("a transition scenario");
    if let Some(r) = rounds {
        t.plan.insert("rounds".into(), toml::Value::Integer(r as i64));
    }
    let stance = sim::stance::plan_stance(&setup.robot, &setup.world, &setup.scenario, &[]).unwrap();
    let (problem, settings, _) = sim::tasks::climb::transition::transition_problem(&setup.robot, &setup.world, &setup.scenario, &t, &stance).unwrap();
    let started = Instant::now();
    let p = problem.solve(&setup.robot, &settings).unwrap();
    (started.elapsed().as_secs_f64(), p)
}

fn report(what: &str, (time, p): &(f64, planners::transition::TransitionPlan)) {
    println!(
        "{what}: {} rounds, {} variables ({} binary), {} constraints: {:.2} s, {} nodes ({:.1} ms a node), gap {:.1e} ({}), sequence {} ({})",
        p.rounds.len() - 1,
        p.variables,
        p.binaries,
        p.constraints,
        time,
        p.solution.nodes,
        time / p.solution.nodes.max(1) as f64 * 1e3,
        p.solution.gap,
        if p.solution.proven { "proven" } else { "NOT proven" },
        p.sequence(),
        p.groups()
    );
}

fn main() {
    let plan_only = std::env::args().any(|a| a == "plan");
    let walls = plan("transition_walls.toml", None);
    report("walls", &walls);
    let four = plan("transition_bricks.toml", Some(4));
    report("bricks", &four);
    let five = plan("transition_bricks.toml", Some(5));
    report("bricks", &five);
    println!("bricks: 5 rounds take {:.2}x the time of 4 ({:.2} s against {:.2} s)", five.0 / four.0, five.0, four.0);
    if plan_only {
        return;
    }
    let setup = Setup::load(format!("{}/../worlds/scenarios/transition_walls.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let started = Instant::now();
    let r = run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let wall = started.elapsed().as_secs_f64();
    let c = r.climb.as_ref().unwrap();
    println!(
        "transition_walls run: {:.1} s simulated in {:.1} s wall ({:.1}x real time; the plans made once before it, in the setup); climbed {:.3} m, {}",
        r.sim_time,
        wall,
        r.sim_time / wall,
        c.height_climbed,
        r.outcome.reason
    );
}
