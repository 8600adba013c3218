//! The coupled position-force planner (section 5.2, issue #17): between walls with
//! patches of no friction the decoupled planner steps onto them and finds no force plan;
//! the coupled one chooses footholds knowing the forces and SiLVIA climbs around them
//! through the bus. P1's McCormick envelopes relax the moment balance; the force
//! planner's projection and the refinement of P close it.

use crate::common;

use planners::coupled::{CoupledSettings, Projection};
use planners::posture::PostureSettings;
use sim::error::Infeasibility;
use sim::{Setup, SimError};

/// The scenario's plan pieces: the coupled problem, the posture settings and the world.
fn coupled(name: &str, edit: impl Fn(&mut worlds::ClimbTask)) -> (sim::Loaded, sim::tasks::climb::coupled::Coupled, PostureSettings) {
    let loaded = sim::Loaded::load(common::root().join("worlds/scenarios").join(name)).unwrap();
    let worlds::Task::Climb(mut task) = loaded.scenario.task.clone() else { panic!("a climb") };
    edit(&mut task);
    let stance = sim::stance::plan_stance(&loaded.robot, &loaded.world, &loaded.scenario, &[]).unwrap();
    let (problem, ps, _, order) = sim::tasks::climb::posture_problem(&loaded.robot, &loaded.world, &loaded.scenario, &task, &stance, &[]).unwrap();
    let c = sim::tasks::climb::coupled::coupled_problem(&loaded.robot, &loaded.scenario, &task, &problem, &ps, &order).unwrap().expect("[task.coupled]");
    (loaded, c, ps)
}

/// μ of the world's surface under each foothold of every round.
fn footing_mu(world: &worlds::World, plan: &planners::posture::PosturePlan) -> Vec<Vec<f64>> {
    plan.rounds
        .iter()
        .map(|r| {
            r.feet
                .iter()
                .map(|p| {
                    let p = nalgebra::Point3::from(*p);
                    let wall = (0..world.walls.len()).find(|&w| world.walls[w].face().is_some_and(|f| f.coordinates(&p).2.abs() < 1e-3)).expect("every foothold is on a wall");
                    world.wall_mu_at(wall, &p)
                })
                .collect()
        })
        .collect()
}

#[test]
fn the_decoupled_planner_steps_onto_a_frictionless_patch_and_names_the_instant_without_forces() {
    let loaded = sim::Loaded::load(common::root().join("worlds/scenarios/climb_patches.toml")).unwrap();
    let worlds::Task::Climb(mut task) = loaded.scenario.task.clone() else { panic!("a climb") };
    task.coupled = None;
    let stance = sim::stance::plan_stance(&loaded.robot, &loaded.world, &loaded.scenario, &[]).unwrap();
    // Its posture plan knows nothing of friction: feet land on the μ = 0 patches ...
    let (problem, ps, _, _) = sim::tasks::climb::posture_problem(&loaded.robot, &loaded.world, &loaded.scenario, &task, &stance, &[]).unwrap();
    let plan = sim::tasks::climb::exact(&problem, &ps).unwrap();
    let on_patch = footing_mu(&loaded.world, &plan).iter().flatten().filter(|mu| **mu == 0.0).count();
    println!("decoupled: {on_patch} footholds on mu = 0");
    assert!(on_patch >= 2, "{on_patch}");
    // ... and the force planner then has no forces for an instant: named, exit 1.
    match sim::tasks::climb::plan_climb(&loaded.robot, &loaded.world, &loaded.scenario, &task, &stance, &[]) {
        Err(SimError::Infeasible { reason: Infeasibility::Force, message, .. }) => {
            println!("{message}");
            assert!(message.contains("round 3") && message.contains("lift LR") && message.contains("friction"), "{message}");
        }
        other => panic!("expected infeasible-force, got {:?}", other.map(|p| p.plan.climb())),
    }
}

#[test]
fn silvia_climbs_around_the_frictionless_patches_with_the_coupled_planner() {
    let setup = Setup::load(common::root().join("worlds/scenarios/climb_patches.toml")).unwrap();
    let sim::tasks::TaskPlan::Climb(climb) = &setup.task else { panic!("a climb") };
    let report = climb.coupled.clone().expect("the coupled planner made the postures");
    // No foothold on a patch, in any round.
    let mu = footing_mu(&setup.world, &climb.plan);
    assert!(mu.iter().flatten().all(|m| *m == 1.0), "{mu:?}");
    // P1 relaxed the moments (measured 27 N·m), the force planner projected its postures.
    assert!(report.binaries > 0 && report.instants == 24, "{report:?}");
    assert!(report.moment_residual > 1.0, "{report:?}");
    assert_eq!((report.projection, report.projection_failure.clone()), (Projection::Forces, None));
    let r = sim::run(&setup, &sim::RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let c = r.climb.clone().unwrap();
    println!(
        "coupled: climbed {:.3} m of {:.3} in {}/{} rounds; slip {:.2} mm; forces median {:.1} % p90 {:.1} %; S_mu {:.2}/{:.2}; {}",
        c.height_climbed,
        c.planned_climb,
        c.rounds_done,
        c.rounds_planned,
        c.max_slip * 1e3,
        c.force_error_median * 100.0,
        c.force_error_p90 * 100.0,
        c.planned_s_mu,
        c.simulated_s_mu,
        report.line()
    );
    assert!(r.outcome.success, "{}", r.outcome.reason);
    // Measured: 0.388 m of 0.382 planned, slip 1.29 mm, forces 1.8 % / 5.7 %, S_mu 1.74.
    assert!(c.height_climbed >= 0.36 && (c.height_climbed - c.planned_climb).abs() < 0.02, "{:.3} of {:.3}", c.height_climbed, c.planned_climb);
    assert_eq!(c.rounds_done, 4);
    assert!(c.max_slip <= 0.002, "slip {:.2} mm", c.max_slip * 1e3);
    assert!(c.force_error_median <= 0.04 && c.force_error_p90 <= 0.10, "{:.3} / {:.3}", c.force_error_median, c.force_error_p90);
    assert!(c.simulated_s_mu >= 1.5, "{}", c.simulated_s_mu);
}

#[test]
fn the_refinement_closes_the_moments_p1_relaxed_where_keeping_its_forces_cannot() {
    // Parallel walls, no patches: P1 is one convex program (no binaries).
    let (loaded, c, ps) = coupled("climb_parallel.toml", |t| {
        t.posture.insert("rounds".into(), toml::Value::Integer(4));
        t.height = 0.4;
        t.coupled = Some(toml::Table::new());
    });
    let p1 = c.problem.solve(&ps, &c.settings).unwrap();
    println!("P1: {} variables, objective {:.6}, moments relaxed {:.2} N·m", p1.variables, p1.p1.objective, p1.moment_residual);
    assert_eq!(p1.binaries, 0);
    // The envelope relaxes: P1's own positions and forces are off the moment balance ...
    assert!(p1.moment_residual > 1.0, "{}", p1.moment_residual);
    // ... within its boxes, and the forces balance the weight exactly at every instant.
    let weight = loaded.robot.total_mass * loaded.scenario.physics.gravity;
    for inst in &p1.forces {
        let total: nalgebra::Vector3<f64> = inst.forces.iter().map(|f| nalgebra::Vector3::from(*f)).sum();
        assert!((total - nalgebra::Vector3::new(0.0, 0.0, weight)).norm() < 1e-4 * weight, "{total:?}");
        assert_eq!(inst.forces.iter().filter(|f| **f == [0.0; 3]).count(), usize::from(inst.instant.lifted.is_some()));
        for (i, f) in inst.forces.iter().enumerate().filter(|(i, _)| inst.instant.lifted != Some(*i)) {
            let env = &c.problem.envelope[i];
            assert!((0..3).all(|k| f[k] >= env.force[0][k] - 1e-6 && f[k] <= env.force[1][k] + 1e-6), "{f:?} outside {env:?}");
        }
    }
    // P2 keeping the forces cannot project here: the instants share footholds, so the
    // moment balance of 6 lifts a round (18 equations) over-determines its body and six
    // footholds on their walls (15 unknowns). It says so, as the theorem's condition 3.
    let settings = CoupledSettings { projection: Projection::Positions, ..c.settings.clone() };
    match c.problem.solve(&ps, &settings) {
        Err(planners::PlannerError::Projection(m)) => println!("P2 (positions): {m}"),
        other => panic!("expected the positions' projection to fail, got {:?}", other.map(|p| p.projected_residual)),
    }
    // The refinement of P from P1: moments exact at its fixed point, torque limits at the
    // plan's own postures, and every instant has a force plan.
    let refined = c.problem.refine(&loaded.robot, &ps, &c.settings, &p1, loaded.scenario.physics.gravity).unwrap();
    println!("refined in {} solves: residual {:.2e} N·m", refined.refinements, refined.projected_residual);
    assert!(refined.refinements >= 2 && refined.refinements <= planners::coupled::REFINE_SOLVES, "{}", refined.refinements);
    assert!(refined.projected_residual < 0.05, "{}", refined.projected_residual);
    let force = sim::stance::force_settings(loaded.scenario.stance.force_plan.as_ref(), loaded.scenario.physics.gravity);
    let order: Vec<usize> = ["LF", "RM", "LR", "RF", "LM", "RR"].iter().map(|n| loaded.robot.legs.iter().position(|l| &l.name == n).unwrap()).collect();
    let gait = planners::control::gait::GaitSettings::default();
    planners::control::gait::schedule(&loaded.robot, &refined.plan, &order, &force, &gait).expect("every instant of the refined plan has forces");
}
