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
fn coupled(name: &str, edit: impl Fn(&mut worlds::Scenario, &mut worlds::ClimbTask)) -> (sim::Loaded, sim::tasks::climb::coupled::Coupled, PostureSettings) {
    let mut loaded = sim::Loaded::load(common::root().join("worlds/scenarios").join(name)).unwrap();
    let worlds::Task::Climb(mut task) = loaded.scenario.task.clone() else { panic!("a climb") };
    edit(&mut loaded.scenario, &mut task);
    let stance = sim::stance::plan_stance(&loaded.robot, &loaded.world, &loaded.scenario, &[]).unwrap();
    let (problem, ps, _, order) = sim::tasks::climb::posture_problem(&loaded.robot, &loaded.world, &loaded.scenario, &task, &stance, &[]).unwrap();
    let c = sim::tasks::climb::coupled::coupled_problem(&loaded.robot, &loaded.scenario, &task, &problem, &ps, &order).unwrap().expect("[task.coupled]");
    (loaded, c, ps)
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
    let on_patch = common::footing_mu(&loaded.world, &plan).iter().flatten().filter(|mu| **mu == 0.0).count();
    println!("decoupled: {on_patch} footholds on mu = 0");
    assert_eq!(on_patch, 4, "LM's and RR's footholds of rounds 2 and 3");
    // ... and the force planner then has no forces for an instant: named, exit 1.
    let message = no_force_plan(&loaded, &task);
    assert!(message.contains("round 3") && message.contains("lift LR") && message.contains("friction"), "{message}");
}

/// `task`'s plan in `loaded` ends infeasible-force (exit 1): its message.
pub(crate) fn no_force_plan(loaded: &sim::Loaded, task: &worlds::ClimbTask) -> String {
    let stance = sim::stance::plan_stance(&loaded.robot, &loaded.world, &loaded.scenario, &[]).unwrap();
    match sim::tasks::climb::plan_climb(&loaded.robot, &loaded.world, &loaded.scenario, task, &stance, &[]) {
        Err(SimError::Infeasible { reason: Infeasibility::Force, message, .. }) => {
            println!("{message}");
            message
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
    let mu = common::footing_mu(&setup.world, &climb.plan);
    assert!(mu.iter().flatten().all(|m| *m == 1.0), "{mu:?}");
    // P1 relaxed the moments (measured 27 N·m), the force planner projected its postures.
    assert!(report.binaries == 73 && report.instants == 24, "{report:?}");
    // P1 proven within its 1 % (measured 0.59 % in 150 nodes).
    assert!(report.proven && report.gap <= 0.01, "{report:?}");
    assert!(report.moment_residual > 1.0, "{report:?}");
    assert_eq!((report.projection, report.projection_failure.clone()), (Projection::Forces, None));
    // Measured: 0.388 m of 0.382 planned, slip 1.29 mm, forces 1.8 % / 5.7 %, S_mu 1.74.
    climbs(&setup, &report, "patches", 0.36, 0.02, 4);
}

/// The same climb with the envelope learned from single-posture problems about its
/// stance (worlds/envelopes/climb_patches.toml, section 5.2.2; tests/suite/envelope_learning.rs):
/// P1 keeps every foot off the patches within the learned boxes, and the climb holds.
#[test]
fn silvia_climbs_around_the_patches_with_the_learned_envelope() {
    let setup = Setup::load(common::root().join("worlds/scenarios/climb_patches_learned.toml")).unwrap();
    let sim::tasks::TaskPlan::Climb(climb) = &setup.task else { panic!("a climb") };
    let report = climb.coupled.clone().expect("the coupled planner made the postures");
    assert!(report.envelope.ends_with("envelopes/climb_patches.toml"), "{report:?}");
    let mu = common::footing_mu(&setup.world, &climb.plan);
    assert!(mu.iter().flatten().all(|m| *m == 1.0), "{mu:?}");
    // A round's posture (body and feet) is the next round's first lift instant: every foot
    // but the one lifted there holds its arm inside its learned box.
    let env = sim::tasks::climb::coupled::read_envelope(&common::root().join("worlds/envelopes/climb_patches.toml")).unwrap();
    let r0t = climb.plan.start_rotation.inverse();
    let last = climb.plan.rounds.len() - 1;
    for (j, round) in climb.plan.rounds.iter().enumerate().take(last).skip(1) {
        let body = nalgebra::Vector3::from(round.body_position);
        let outside: Vec<&str> = round
            .feet
            .iter()
            .zip(&env.limbs)
            .filter(|(foot, e)| {
                let arm = r0t * (nalgebra::Vector3::from(**foot) - body);
                (0..3).any(|k| arm[k] < e.position[0][k] - 1e-4 || arm[k] > e.position[1][k] + 1e-4)
            })
            .map(|(_, e)| e.leg.as_str())
            .collect();
        assert!(outside.len() <= 1, "round {j}: {outside:?} outside their learned boxes");
    }
    // Measured: 0.447 m of 0.438 planned, slip 0.74 mm, forces 1.8 % / 5.0 %; P1 stops at
    // its 60 nodes (its incumbent found early: 300 nodes give the same plan).
    climbs(&setup, &report, "patches, learned envelope", 0.40, 0.02, 4);
}

/// Runs `setup`'s climb and checks it: success, at least `least` m climbed and within
/// `off` m of the plan, `rounds` rounds, slip ≤ 2 mm, forces within 4 % / 10 % of the
/// plans (median / p90), simulated S_μ ≥ 1.5.
pub(crate) fn climbs(setup: &Setup, report: &sim::tasks::climb::coupled::CoupledReport, name: &str, least: f64, off: f64, rounds: usize) -> sim::RunResult {
    let r = sim::run(setup, &sim::RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let c = r.climb.clone().unwrap();
    println!(
        "{name}: climbed {:.3} m of {:.3} in {}/{} rounds; slip {:.2} mm; forces median {:.1} % p90 {:.1} %; S_mu {:.2}/{:.2}; {}",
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
    assert!(c.height_climbed >= least && (c.height_climbed - c.planned_climb).abs() < off, "{:.3} of {:.3}", c.height_climbed, c.planned_climb);
    assert_eq!(c.rounds_done, rounds);
    assert!(c.max_slip <= 0.002, "slip {:.2} mm", c.max_slip * 1e3);
    assert!(c.force_error_median <= 0.04 && c.force_error_p90 <= 0.10, "{:.3} / {:.3}", c.force_error_median, c.force_error_p90);
    assert!(c.simulated_s_mu >= 1.5, "{}", c.simulated_s_mu);
    r
}

/// Inside a closed shaft of eight planar faces at different angles (worlds/worlds/tube.toml,
/// Fig 5.12 bottom left), the coupled planner braces each foot on a face of its own and
/// SiLVIA climbs half a metre through the bus, every foot ending on its planned face.
#[test]
fn silvia_climbs_half_a_metre_inside_a_shaft_of_eight_faces() {
    let setup = Setup::load(common::root().join("worlds/scenarios/climb_tube.toml")).unwrap();
    let sim::tasks::TaskPlan::Climb(climb) = &setup.task else { panic!("a climb") };
    let report = climb.coupled.clone().expect("the coupled planner made the postures");
    assert!(report.proven, "{report:?}");
    let plan = &climb.plan;
    let last = plan.rounds.last().unwrap();
    let faces: Vec<&str> = last.regions.iter().map(|&r| plan.region_names[r].as_str()).collect();
    // Six faces, one a foot, turned 0-13° about z from each other.
    let mut distinct = faces.clone();
    distinct.sort();
    distinct.dedup();
    assert!(distinct.len() == 6 && faces.iter().all(|f| f.starts_with("shaft/")), "{faces:?}");
    let normals: Vec<nalgebra::Vector3<f64>> = faces.iter().map(|f| setup.world.walls[setup.world.wall_index(f).unwrap()].face().unwrap().normal).collect();
    let mut angles: Vec<f64> = normals.iter().map(|n| n.y.abs().acos().to_degrees()).collect();
    angles.sort_by(f64::total_cmp);
    angles.dedup_by(|a, b| (*a - *b).abs() < 1.0);
    assert!(angles.len() >= 4, "the faces' angles to the walls' line {angles:?}");
    println!("tube: the feet on {faces:?}");
    // Measured: 0.579 m of 0.566 planned, slip 0.41 mm, forces 2.2 % / 5.1 %, S_mu 1.76.
    let r = climbs(&setup, &report, "tube", 0.5, 0.03, 6);
    // Each foot ends pressed on its planned face, the contact's normal that face's.
    for ((foot, face), n) in r.feet.iter().zip(&faces).zip(&normals) {
        let wall = setup.world.wall_index(face).unwrap();
        let fc = &foot.final_contact;
        assert_eq!(fc.touching, Some(sim::physics::Touchable::Wall(wall)), "{}: on {face}?", foot.leg);
        assert!((nalgebra::Vector3::from(fc.normal) - n).norm() < 1e-3 && fc.normal_force > 15.0, "{}: {fc:?} on {face}", foot.leg);
    }
}

#[test]
fn the_refinement_closes_the_moments_p1_relaxed_where_keeping_its_forces_cannot() {
    // Parallel walls, no patches: P1 is one convex program (no binaries).
    let (loaded, c, ps) = coupled("climb_parallel.toml", |_, t| {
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

fn chimney(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_chimney")).args(args).current_dir(common::root()).output().unwrap()
}

#[test]
fn an_envelope_file_plans_as_its_boxes_and_a_bad_one_is_exit_2_naming_file_and_field() {
    let dir = common::scratch("coupled-envelope");
    let text =
        std::fs::read_to_string(common::root().join("worlds/scenarios/climb_patches.toml")).unwrap().replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", common::root().display()));
    // Parallel walls without patches: P1 is one convex program, planned in a second.
    let text = text.replace("patch_walls.toml", "parallel_walls.toml");
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, &text).unwrap();
    let env = dir.join("env.toml");
    let o = chimney(&["plan", scenario.to_str().unwrap(), "--envelope", env.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(0), "{out}{}", String::from_utf8_lossy(&o.stderr));
    let heuristic = out.lines().find(|l| l.contains("coupled planner")).expect("the coupled planner's line").to_owned();
    let written = std::fs::read_to_string(&env).unwrap();
    assert!(written.contains("robot = \"SiLVIA\"") && written.matches("[[limbs]]").count() == 6, "{written}");
    // The same boxes from the file: the same plan.
    let with_file = |name: &str, envelope: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text.replace("\n[task.coupled]\n", &format!("\n[task.coupled]\nenvelope = {envelope:?}\n"))).unwrap();
        p
    };
    let o = chimney(&["plan", with_file("f.toml", "env.toml").to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(0), "{out}{}", String::from_utf8_lossy(&o.stderr));
    let from_file = out.lines().find(|l| l.contains("coupled planner")).unwrap();
    let objective = |l: &str| l.split("objective ").nth(1).and_then(|r| r.split(',').next()).unwrap().to_owned();
    assert_eq!(objective(from_file), objective(&heuristic), "{from_file}\n{heuristic}");
    assert!(from_file.contains("env.toml"), "{from_file}");
    // Bad files and settings: exit 2, the file and the field named.
    let first_limb = written.find("[[limbs]]").unwrap();
    let second_limb = first_limb + 9 + written[first_limb + 9..].find("[[limbs]]").unwrap();
    let bad_files = [
        ("robot.toml", written.replace("robot = \"SiLVIA\"", "robot = \"SCALER\""), "robot"),
        ("missing.toml", format!("{}{}", &written[..first_limb], &written[second_limb..]), "no box for leg `LF`"),
        (
            "order.toml",
            {
                let line = written.lines().find(|l| l.starts_with("force = ")).unwrap();
                written.replacen(line, "force = [[0.0, 0.0, 0.0], [-1.0, -1.0, -1.0]]", 1)
            },
            "limbs.LF.force",
        ),
        ("typo.toml", written.replacen("force =", "forces =", 1), "forces"),
    ];
    for (k, (name, body, field)) in bad_files.iter().enumerate() {
        std::fs::write(dir.join(name), body).unwrap();
        let o = chimney(&["plan", with_file(&format!("b{k}.toml"), name).to_str().unwrap()]);
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{name}: {e}");
        assert!(e.contains("task.coupled.envelope") && e.contains(name) && e.contains(field) && !e.contains("panicked"), "{name}: {e}");
    }
    let bad_settings = [
        (text.replace("\n[task.coupled]\n", "\n[task.coupled]\nenvelope = \"nowhere.toml\"\n"), "task.coupled.envelope"),
        (text.replace("\n[task.coupled]\n", "\n[task.coupled]\nenvelope = 5\n"), "task.coupled.envelope"),
        (text.replace("\n[task.coupled]\n", "\n[task.coupled]\ns_mu = 0.5\n"), "task.coupled.s_mu"),
        (text.replace("max_nodes = 300", "max_nodes = 0"), "task.coupled.max_nodes"),
        (text.replace("\n[task.coupled]\n", "\n[task.coupled]\nprojection = \"sideways\"\n"), "task.coupled"),
        (text.replace("\n[task.coupled]\n", "\n[task.coupled]\nmax_normal = 5.0\n"), "task.coupled.max_normal"),
    ];
    for (k, (body, field)) in bad_settings.iter().enumerate() {
        let p = dir.join(format!("c{k}.toml"));
        std::fs::write(&p, body).unwrap();
        let o = chimney(&["plan", p.to_str().unwrap()]);
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{field}: {e}");
        assert!(e.contains(field) && e.contains(&format!("c{k}.toml")) && !e.contains("panicked"), "{field}: {e}");
    }
}

/// P1 exported as MPS and solved by SCIP (pyscipopt, from PyPI) gives our optimum.
#[test]
fn scip_finds_p1s_optimum_from_its_mps_export() {
    // One round between the patched walls: the walls split into cells around the patches
    // give the region binaries; small enough for SCIP on the conic model (two rounds: 19
    // binaries, SCIP's incumbent within 1e-6 of ours but not proven in 120 s).
    let (_, c, ps) = coupled("climb_patches.toml", |s, t| {
        // The stance 6 cm higher, so that the round's feet may reach the patches' rows.
        s.stance.body_position[2] += 0.06;
        t.posture.insert("rounds".into(), toml::Value::Integer(1));
        t.height = 0.12;
        let mut table = toml::Table::new();
        table.insert("gap".into(), toml::Value::Float(1e-7));
        table.insert("max_nodes".into(), toml::Value::Integer(4000));
        t.coupled = Some(table);
    });
    let program = c.problem.program(&ps, &c.settings).unwrap();
    let ours = c.problem.solve(&ps, &c.settings).unwrap();
    assert!(ours.binaries > 0 && ours.p1.proven, "{} binaries, {:?}", ours.binaries, ours.p1);
    let dir = common::scratch("mps-coupled");
    let mps = dir.join("p1.mps");
    std::fs::write(&mps, planners::mip::to_mps(&program, "p1")).unwrap();
    let out = std::process::Command::new(common::python()).arg(common::root().join("tests/python/solve_mps.py")).arg(&mps).arg("5").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (scip, bound) = (v["objective"].as_f64().unwrap() + program.constant, v["bound"].as_f64().unwrap() + program.constant);
    println!(
        "P1: ours {:.9} ({} binaries, {} nodes, {:.3} s), SCIP {scip:.9}, bound {bound:.9} ({} nodes, {} s, {})",
        ours.p1.objective, ours.binaries, ours.p1.nodes, ours.p1.time, v["nodes"], v["time"], v["status"]
    );
    // SCIP does not prove this model within minutes (12 binaries: 20,928 nodes in 120 s,
    // its incumbent 2.7e-6 below ours, within the tolerances), so the check, in 5 s, is
    // both sides of ours: SCIP finds nothing better, and its bound is not above our
    // optimum (an MPS export that freed the patches' fixed binaries gave SCIP 0.287
    // against our 4.18 on two rounds: caught).
    assert!(scip >= ours.p1.objective * (1.0 - 1e-5), "SCIP {scip} beats ours {}", ours.p1.objective);
    assert!(bound <= ours.p1.objective * (1.0 + 1e-5), "SCIP's bound {bound} is above our optimum {}", ours.p1.objective);
}

/// `fallback = "accurate"`: when P2 cannot project P1's postures, the accurate
/// formulation (the moments' envelopes piecewise over a grid of the arms, a binary a
/// cell) makes them instead, and the force planner projects its postures: every instant
/// has forces. (Here on a one-round climb, the failure handed in: the fallback is what is
/// tested, not P2's failing.)
#[test]
fn the_accurate_formulation_is_the_fallback_when_asked() {
    let (loaded, c, ps) = coupled("climb_parallel.toml", |_, t| {
        t.posture.insert("rounds".into(), toml::Value::Integer(1));
        t.height = 0.1;
        let mut table = toml::Table::new();
        table.insert("fallback".into(), "accurate".into());
        table.insert("max_nodes".into(), toml::Value::Integer(100));
        t.coupled = Some(table);
    });
    let g = loaded.scenario.physics.gravity;
    let (_, mut report, p1) = sim::tasks::climb::coupled::solve(&c, &loaded.robot, &ps, g).unwrap();
    let plan = sim::tasks::climb::coupled::refine(&c, &loaded.robot, &ps, &p1, &mut report, "handed in".into(), g).unwrap();
    println!("{}", report.line());
    let a = report.accurate.clone().expect("the accurate formulation made the plan");
    // A binary a cell: 2 cells on each of 3 arm axes, per contact down, per instant.
    assert_eq!((a.cells, a.binaries), (2, 6 * 5 * 6), "{a:?}");
    assert!(report.line().contains("accurate formulation") && report.refinements == 0, "{}", report.line());
    // Its moments are a grid's relaxation, tighter than P1's envelope.
    assert!(plan.moment_residual < p1.moment_residual, "{} vs P1's {}", plan.moment_residual, p1.moment_residual);
    let force = sim::stance::force_settings(loaded.scenario.stance.force_plan.as_ref(), g);
    let order: Vec<usize> = ["LF", "RM", "LR", "RF", "LM", "RR"].iter().map(|n| loaded.robot.legs.iter().position(|l| &l.name == n).unwrap()).collect();
    let schedule = planners::control::gait::schedule(&loaded.robot, &plan.plan, &order, &force, &planners::control::gait::GaitSettings::default()).expect("every instant of the accurate plan has forces");
    assert_eq!(schedule.instants.len(), 12);
    // The grid is inside P1's envelope: its optimum is no better than P1's (measured
    // proven within 0.3 %, 1.0 cm climbed in its one round).
    assert!(plan.p1.objective >= p1.p1.objective - 1e-6 && plan.plan.climb() > 0.0, "{} vs P1's {}; climbs {:.4} vs {:.4}", plan.p1.objective, p1.p1.objective, plan.plan.climb(), p1.plan.climb());
}
