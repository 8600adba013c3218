//! The posture planner (section 5.1.3) on the shipped climbing worlds: the plan obeys
//! its constraints, finds what the worlds force (the step, the turn), is proven optimal,
//! and an independent solver (SCIP, from its MPS export) finds the same optimum.

#![allow(clippy::needless_range_loop)]

use crate::common;

use nalgebra::{Matrix3, Vector3};
use planners::posture::{PosturePlan, PostureProblem, PostureSettings, RegionFormulation};
use sim::tasks::climb::posture_problem;
use sim::Loaded;
use worlds::Task;

fn problem(scenario: &str, edit: impl Fn(&mut toml::Table)) -> (Loaded, PostureProblem, PostureSettings) {
    let mut setup = Loaded::load(common::root().join("worlds/scenarios").join(scenario)).unwrap();
    let Task::Climb(task) = &mut setup.scenario.task else { panic!("{scenario} is a climb") };
    edit(&mut task.posture);
    let task = task.clone();
    let stance = sim::stance::plan_stance(&setup.robot, &setup.world, &setup.scenario, &[]).unwrap();
    let (p, s, _, _) = posture_problem(&setup.robot, &setup.world, &setup.scenario, &task, &stance, &[]).unwrap();
    (setup, p, s)
}

/// Every round within its step bounds, every foot in its region and workspace ball.
pub(crate) fn check_constraints(problem: &PostureProblem, s: &PostureSettings, plan: &PosturePlan) {
    check_constraints_within(problem, s, plan, 1e-6);
}

/// As [`check_constraints`], the reachable boxes within `reach_tol` m (a plan made in
/// segments linearises each segment's turn about its own start: second order apart,
/// under a millimetre at the turns of these climbs, 0.04 rad).
fn check_constraints_within(problem: &PostureProblem, s: &PostureSettings, plan: &PosturePlan, reach_tol: f64) {
    let tol = 1e-6;
    for j in 1..plan.rounds.len() {
        let (a, b) = (&plan.rounds[j - 1], &plan.rounds[j]);
        for k in 0..3 {
            assert!((b.body_position[k] - a.body_position[k]).abs() <= s.body_step[k] + tol, "round {j} body step {k}");
            assert!((b.rotation[k] - a.rotation[k]).abs() <= s.rotation_step[k] + tol, "round {j} rotation step {k}: {:?} to {:?}", a.rotation, b.rotation);
            assert!(b.rotation[k].abs() <= s.rotation_max[k] + tol);
        }
        let theta = Vector3::from(b.rotation);
        let r_lin = Matrix3::identity() + planners::compliance::cross_matrix(&theta); // eq 5.5
        for (i, f) in b.feet.iter().enumerate() {
            for k in 0..3 {
                assert!((f[k] - a.feet[i][k]).abs() <= s.foot_step[k] + tol, "round {j} foot {i} step {k}");
            }
            let region = &plan.region_data[b.regions[i]];
            assert!(region.contains(&(*f).into(), 1e-6), "round {j} foot {i} outside {}", region.name);
            let ball = Vector3::from(*f) - Vector3::from(b.body_position) - r_lin * problem.nominal[i].coords;
            assert!(ball.norm() <= s.workspace_radius + reach_tol.max(1e-6), "round {j} foot {i}: {} m from its workspace centre", ball.norm());
        }
        check_reach(problem, plan, j, reach_tol);
    }
}

/// Every foot inside its limb's reachable box (the body frame, eq 5.5's rotation) and its
/// swing's lifted point too: its old foothold from the body of round j − 1 to the body
/// when it swings (a share of the round's motion), its new one from there to round j.
fn check_reach(problem: &PostureProblem, plan: &PosturePlan, j: usize, tol: f64) {
    let (a, b) = (&plan.rounds[j - 1], &plan.rounds[j]);
    let r0 = problem.start.body.rotation;
    for (i, limb) in problem.reach.iter().enumerate() {
        let v = problem.nominal[i].coords;
        let body = |sigma: f64| {
            let lerp = |x: [f64; 3], y: [f64; 3]| Vector3::from(x) * (1.0 - sigma) + Vector3::from(y) * sigma;
            (lerp(a.body_position, b.body_position), lerp(a.rotation, b.rotation))
        };
        for (old, lift, sigma) in [(true, 0.0, limb.share), (true, 1.0, limb.share), (false, 1.0, limb.share), (false, 0.0, limb.share), (false, 0.0, 1.0)] {
            if old && j == 1 && sigma == 0.0 {
                continue; // the start's own foothold and body: given, not planned
            }
            let foot = if old { a.feet[i] } else { b.feet[i] };
            let (pb, theta) = body(sigma);
            let u = Vector3::from(foot) + limb.lift * lift - pb - r0 * v - theta.cross(&(r0 * v));
            let local = nalgebra::Point3::from(v + r0.inverse() * u);
            assert!(limb.bounds.contains(&local, tol), "round {j} foot {i} (lift {lift}, body at {sigma}): {:.4?} outside {:.4?}..{:.4?}", local, limb.bounds.lo, limb.bounds.hi);
        }
    }
}

#[test]
fn the_step_plan_uses_the_step_and_is_proven_optimal_in_every_formulation() {
    let (_, p, s) = problem("climb_step.toml", |_| {});
    assert_eq!(s.formulation, RegionFormulation::Gcs, "the default");
    let plans: Vec<_> = [RegionFormulation::Gcs, RegionFormulation::Hull, RegionFormulation::BigM]
        .into_iter()
        .map(|formulation| {
            let plan = p.solve(&PostureSettings { formulation, ..s }).unwrap();
            let sol = &plan.solution;
            println!("step, 6 rounds, {formulation:?}: {} vars, {} nodes, {:.3} s, objective {:.9}", plan.variables, sol.nodes, sol.time, sol.objective);
            assert!(sol.proven && sol.gap <= s.gap && sol.bound <= sol.objective + 1e-9);
            check_constraints(&p, &s, &plan);
            plan
        })
        .collect();
    // The same optimum, within the gap each search closes to.
    for other in &plans[1..] {
        assert!((other.solution.objective - plans[0].solution.objective).abs() <= 2.0 * s.gap * plans[0].solution.objective.abs());
    }
    let hull = &plans[0];
    // Every foot goes below the step, onto its front (40 mm nearer), and above it.
    for (i, _) in hull.legs.iter().enumerate() {
        let names: Vec<&str> = hull.rounds.iter().map(|r| hull.region_names[r.regions[i]].as_str()).collect();
        assert!(names.iter().any(|n| n.contains("step")), "foot {i}: {names:?}");
        let on_step = hull.rounds.iter().find(|r| hull.region_names[r.regions[i]].contains("step")).unwrap();
        assert!((on_step.feet[i][1].abs() - 0.575).abs() < 1e-6, "the step's front is 40 mm out of the wall");
    }
    assert!(hull.climb() >= 0.5, "plans {:.3} m", hull.climb());
    // In segments of 3 rounds (planners::horizon): two programs, each from where the one
    // before ends, every round within the whole climb's constraints, the step still used.
    let seg = PostureSettings { segment_rounds: Some(3), ..s };
    let plan = sim::tasks::climb::exact(&p, &seg).unwrap();
    println!("step in segments of 3: {} vars, {} nodes, {:.3} s, objective {:.9}, climbs {:.3} m", plan.variables, plan.solution.nodes, plan.solution.time, plan.solution.objective, plan.climb());
    assert_eq!((plan.segments, plan.rounds.len()), (2, 7));
    assert!(plan.solution.proven);
    check_constraints_within(&p, &s, &plan, 1e-3);
    for (i, _) in plan.legs.iter().enumerate() {
        assert!(plan.rounds.iter().any(|r| plan.region_names[r.regions[i]].contains("step")), "foot {i}");
    }
    // Each segment heads for its share of the goal (0.325 m, then 0.65 m) and gets no
    // less far than the whole program (measured: 0.606 m, the whole 0.566 m).
    assert!(plan.climb() >= hull.climb() - 0.01 && plan.climb() <= 0.65 + 1e-6, "segments climb {:.3} m, the whole plan {:.3} m", plan.climb(), hull.climb());
}

/// The 8-round obstacle plan: proven optimal by the path formulation, turns the body,
/// uses three regions per wall; the hull formulation's best after 400 nodes is worse
/// and its bound below the optimum.
#[test]
fn the_obstacle_plan_is_proven_optimal_turns_the_body_and_uses_three_regions_per_wall() {
    let (_, p, s) = problem("climb_obstacle.toml", |_| {});
    let plan = p.solve(&s).unwrap();
    let sol = &plan.solution;
    let (root, _) = p.relaxation(&s).unwrap();
    println!("obstacle, 8 rounds, {:?}: {} vars ({} binary), {} nodes, {} interior-point iterations, {:.3} s, objective {:.6}, gap {:.1e}, root {root:.6}", s.formulation, plan.variables, plan.binaries, sol.nodes, sol.iterations, sol.time, sol.objective, sol.gap);
    assert!(sol.proven && sol.gap <= s.gap, "gap {}", sol.gap);
    // Measured 97 nodes and the root's bound 3.9 % under the optimum (156 nodes and
    // 9.4 % before the paths' copies were bounded).
    assert!(sol.nodes <= 120, "{} nodes", sol.nodes);
    assert!(root >= 0.95 * sol.objective && root <= sol.objective * (1.0 + s.gap), "root bound {root:.6}, optimum {:.6}", sol.objective);
    assert!((sol.gap - (sol.objective - sol.bound) / sol.objective.abs()).abs() < 1e-12);
    check_constraints(&p, &s, &plan);
    let yaw = plan.rounds.iter().map(|r| r.rotation[2].abs()).fold(0.0, f64::max).to_degrees();
    assert!(yaw > 3.0, "the body turns only {yaw:.2}°");
    for (i, _) in plan.legs.iter().enumerate() {
        let mut used: Vec<usize> = plan.rounds.iter().map(|r| r.regions[i]).collect();
        used.dedup();
        assert_eq!(used.len(), 3, "foot {i} regions {used:?}");
    }
    let hull = p.solve(&PostureSettings { formulation: RegionFormulation::Hull, max_nodes: 400, ..s }).unwrap();
    println!("hull, 400 nodes: objective {:.6}, bound {:.6}, proven {}", hull.solution.objective, hull.solution.bound, hull.solution.proven);
    // (Each is optimal within the gap: the hull may find one up to the gap better.)
    assert!(sol.objective <= hull.solution.objective * (1.0 + s.gap));
    assert!(hull.solution.bound <= sol.objective * (1.0 + s.gap), "a bound above the optimum");
}

/// Toward a 0.65 m goal, out of the 8 rounds' reach past the ledges, the path
/// formulation still proves its plan within the scenario's node budget (issue 18): each
/// edge's copies of a foot are kept within their share of the foot's own bounds, so a
/// foot split between paths in the relaxation cannot send one path's share beyond where
/// the foot can be at that round (without those rows 3000 nodes left an 80 % gap, their
/// best plan 1.89 against the optimum 0.396).
#[test]
fn toward_a_goal_out_of_reach_the_obstacle_plan_is_proven_within_its_node_budget() {
    let height = 0.65;
    let setup = Loaded::load(common::root().join("worlds/scenarios/climb_obstacle.toml")).unwrap();
    let Task::Climb(task) = &setup.scenario.task else { panic!("a climb") };
    let task = worlds::ClimbTask { height, ..task.clone() };
    let stance = sim::stance::plan_stance(&setup.robot, &setup.world, &setup.scenario, &[]).unwrap();
    let (p, s, _, _) = posture_problem(&setup.robot, &setup.world, &setup.scenario, &task, &stance, &[]).unwrap();
    assert_eq!(s.max_nodes, 3000, "the scenario's node budget");
    let (root, _) = p.relaxation(&s).unwrap();
    let plan = p.solve(&s).unwrap();
    let sol = &plan.solution;
    println!("obstacle toward {height} m: root {root:.6}, objective {:.6}, {} nodes, {} interior-point iterations, {:.3} s, climbs {:.3} m", sol.objective, sol.nodes, sol.iterations, sol.time, plan.climb());
    assert!(sol.proven && sol.gap <= s.gap, "not proven: gap {:.1e} after {} nodes", sol.gap, sol.nodes);
    // Measured 87 nodes, the root's bound 2.6 % under the optimum (7.1 % without the
    // copies' bounds).
    assert!(sol.nodes <= 300, "{} nodes", sol.nodes);
    assert!(root <= sol.objective * (1.0 + s.gap) && root >= 0.95 * sol.objective, "root bound {root:.6}, optimum {:.6}", sol.objective);
    check_constraints(&p, &s, &plan);
    assert!(plan.climb() < height - 0.02, "the goal is out of reach, yet the plan climbs {:.3} m", plan.climb());
}

#[test]
fn parallel_and_angled_plans_need_no_branching_and_climb() {
    for sc in ["climb_parallel.toml", "climb_angled.toml"] {
        let (_, p, s) = problem(sc, |_| {});
        let plan = p.solve(&s).unwrap();
        assert_eq!(plan.binaries, 0, "{sc}: one region per foot");
        assert!(plan.solution.proven);
        check_constraints(&p, &s, &plan);
        assert!(plan.climb() >= 0.5, "{sc}: plans {:.3} m", plan.climb());
    }
}

/// The exported model solved by SCIP (pyscipopt 6.3, from PyPI) gives our optimum, and
/// each formulation of the same problem proves that same optimum. SCIP solves the path
/// formulation's export only: on the hull and big-M exports it found the same optimum to
/// 1e-8 but took 12.6 s and 28.5 s (1,664 nodes) of the suite's time, where each of ours
/// agreeing with the one SCIP checked catches a formulation that is wrong.
#[test]
fn scip_finds_the_same_optimum_from_the_mps_export() {
    let mut scip = None;
    for formulation in ["gcs", "hull", "big-m"] {
        // Three rounds of the step climb: 30 binaries, small enough for SCIP on the
        // conic model (on all six rounds it does not close the gap in 10 minutes).
        let (_, p, s) = problem("climb_step.toml", |t| {
            t.insert("rounds".into(), toml::Value::Integer(3));
            t.insert("formulation".into(), toml::Value::String(formulation.into()));
            t.insert("gap".into(), toml::Value::Float(1e-9));
        });
        let program = p.program(&s).unwrap();
        let ours = p.solve(&s).unwrap();
        assert!(ours.binaries > 0 && ours.solution.proven);
        let reference = *scip.get_or_insert_with(|| {
            let dir = common::scratch(&format!("mps-{formulation}"));
            let mps = dir.join("step3.mps");
            std::fs::write(&mps, planners::mip::to_mps(&program, "step3")).unwrap();
            let out = std::process::Command::new(common::python()).arg(common::root().join("tests/python/solve_mps.py")).arg(&mps).arg("120").output().unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
            println!("SCIP on the {formulation} export: {v}");
            assert!(v["status"] == "optimal" || v["status"] == "gaplimit", "SCIP proves its optimum: {v}");
            v["objective"].as_f64().unwrap() + program.constant
        });
        println!("{formulation}: ours {:.9} ({} nodes, {:.3} s), SCIP {reference:.9}", ours.solution.objective, ours.solution.nodes, ours.solution.time);
        assert!((reference - ours.solution.objective).abs() <= 1e-6 * ours.solution.objective.abs(), "{formulation}: SCIP {reference} vs ours {}", ours.solution.objective);
    }
}

/// The search's node solvers (issue 18): the solver kept across nodes, its data updated
/// (the default), proves the same optimum as one set up a node, within the gap, on every
/// shipped climb the posture planner plans with binaries (their times are compared in
/// the climb benchmark: `cargo bench -p sim --bench climb -- plan`).
#[test]
fn the_kept_node_solver_proves_the_optimum_one_set_up_a_node_does() {
    for sc in ["climb_step.toml", "climb_triangulated.toml", "climb_low_mu_patch.toml", "climb_obstacle.toml"] {
        let (_, p, s) = problem(sc, |_| {});
        let kept = p.solve(&s).unwrap();
        let rebuilt = p.solve(&PostureSettings { node_solver: planners::mip::NodeSolver::Rebuilt, ..s }).unwrap();
        let (a, b) = (&kept.solution, &rebuilt.solution);
        println!("{sc}: {} binaries; kept {:.9} ({} nodes, {:.3} s), rebuilt {:.9} ({} nodes, {:.3} s)", kept.binaries, a.objective, a.nodes, a.time, b.objective, b.nodes, b.time);
        assert!(kept.binaries > 0, "{sc}: a search");
        assert!(a.proven && b.proven, "{sc}: both proven");
        assert!((a.objective - b.objective).abs() <= s.gap * a.objective.abs(), "{sc}: kept {} vs rebuilt {}", a.objective, b.objective);
        // Each bound is below the other's optimum (to the relaxations' 1e-7 in objective
        // units, with a margin of 10): neither proof is wrong.
        assert!(a.bound <= b.objective + 1e-6 && b.bound <= a.objective + 1e-6, "{sc}: bounds {} {} over optima {} {}", a.bound, b.bound, a.objective, b.objective);
        check_constraints(&p, &s, &kept);
        // The optimal strategy's own program (its regions fixed, what the learned
        // strategies solve): the search's optimum (within the gap, and never below the
        // proof's bound), with no binary and under a fifth of the search's variables.
        let own = p.solve_strategy(&s, &kept.strategy(), Some(a.bound)).unwrap().expect("the optimal strategy is feasible");
        let o = &own.solution;
        println!("{sc}: the optimal strategy's own program, {} variables (the search's {}): {:.9} in {:.4} s", own.variables, kept.variables, o.objective, o.time);
        assert_eq!(own.binaries, 0, "{sc}");
        assert!(own.variables * 5 < kept.variables, "{sc}: {} variables of {}", own.variables, kept.variables);
        assert!((o.objective - a.objective).abs() <= s.gap * a.objective.abs(), "{sc}: own program {} vs the search's {}", o.objective, a.objective);
        assert!(o.objective >= a.bound - 1e-6 && o.gap <= s.gap, "{sc}: {} under the bound {}", o.objective, a.bound);
        assert_eq!(own.strategy(), kept.strategy(), "{sc}");
        check_constraints(&p, &s, &own);
    }
}
