//! Plans that can be executed (issue 18, item 3): the posture planner keeps each limb in a
//! box of its reachable set (`planners::reach`), so that every plan it returns has a gait
//! schedule whose inverse kinematics stays within the joint limits. SiLVIA between walls
//! 1.10-1.30 m apart with μ 0.7 (the parallel climb otherwise): with the workspace ball
//! alone, walls 1.10-1.15 m apart gave plans a femur could not follow (1.15 m: RM's
//! femur at −1.632 rad of its ±1.6 for a swing) and the run stopped as bad input.

use crate::common;

use sim::{run, Loaded, RunOptions, Setup};
use std::path::PathBuf;

/// The parallel climb between walls `distance` m apart, μ 0.7; `extra` appended to the
/// scenario.
fn scenario(distance: f64, extra: &str) -> PathBuf {
    let dir = common::scratch(&format!("walls-{distance:.3}-{}", extra.len()));
    let world = std::fs::read_to_string(common::root().join("worlds/worlds/parallel_walls.toml")).unwrap();
    let world = world.replace("distance = 1.23", &format!("distance = {distance}")).replace("\nmu = 1.0", "\nmu = 0.7");
    assert!(world.contains(&format!("distance = {distance}")) && world.contains("\nmu = 0.7"));
    std::fs::write(dir.join("walls.toml"), world).unwrap();
    let sc = std::fs::read_to_string(common::root().join("worlds/scenarios/climb_parallel.toml")).unwrap();
    let sc = sc.replace("world = \"../worlds/parallel_walls.toml\"", "world = \"walls.toml\"") + extra;
    assert!(sc.contains("world = \"walls.toml\""));
    let path = dir.join("climb.toml");
    std::fs::write(&path, sc).unwrap();
    path
}

/// Every target of every phase (both ends), every leg: its inverse kinematics within
/// the joint limits, and its forward kinematics back on the target (an independent
/// check of what the schedule asked of the legs).
fn check_schedule(setup: &Setup) -> f64 {
    let sim::tasks::TaskPlan::Climb(plan) = &setup.task else { panic!("a climb") };
    let robot = &setup.robot;
    let mut worst: f64 = f64::INFINITY; // least distance of any joint to a limit, rad
    for p in &plan.schedule.phases {
        for s in [0.0, 1.0] {
            let (body, targets) = p.at(s);
            for (li, leg) in robot.legs.iter().enumerate() {
                let q = leg.kinematics.reach_in(&body, &targets[li], &p.toward[li]).unwrap_or_else(|e| panic!("round {} {:?} of {}: leg {}: {e}", p.round, p.kind, robot.legs[p.leg].name, leg.name));
                for (k, (q, [lo, hi])) in q.iter().zip(&leg.kinematics.limits).enumerate() {
                    assert!(*q >= *lo && *q <= *hi, "leg {} joint {k}: {q} outside [{lo}, {hi}]", leg.name);
                    worst = worst.min(q - lo).min(hi - q);
                }
                let centre = body * leg.kinematics.foot_center(&q);
                let contact = centre + p.toward[li].normalize() * leg.kinematics.foot_radius;
                assert!((contact - targets[li]).norm() < 1e-6, "leg {}: FK {:?} vs target {:?}", leg.name, contact, targets[li]);
            }
        }
    }
    worst
}

#[test]
fn plans_between_walls_1_10_to_1_30_m_apart_can_all_be_executed() {
    for d in [1.10, 1.15, 1.20, 1.25, 1.30] {
        let setup = Setup::plan(Loaded::load(scenario(d, "")).unwrap()).unwrap_or_else(|e| panic!("{d} m: {e}"));
        let margin = check_schedule(&setup);
        let sim::tasks::TaskPlan::Climb(plan) = &setup.task else { unreachable!() };
        println!("{d:.2} m: plans {:.3} m, {} nodes; every joint at least {:.3} rad inside its limits", plan.plan.climb(), plan.plan.solution.nodes, margin);
        assert!(plan.plan.climb() >= 0.5, "{d} m: plans only {:.3} m", plan.plan.climb());
    }
    // Without the boxes the narrow chimneys' plans cannot be executed: the check above
    // can fail.
    let ball_only = "\n[task.posture.reach]\nenabled = false\n";
    for d in [1.10, 1.15] {
        let err = Setup::plan(Loaded::load(scenario(d, ball_only)).unwrap()).err().unwrap_or_else(|| panic!("{d} m: the workspace ball alone gave an executable plan"));
        let msg = err.to_string();
        assert!(msg.contains("femur") && msg.contains("outside its limits"), "{d} m: {msg}");
    }
}

/// The case a user met: 1.15 m, μ 0.7 climbs in the simulator through the bus.
#[test]
fn climbs_between_walls_1_15_m_apart_with_mu_0_7() {
    let setup = Setup::load(scenario(1.15, "")).unwrap();
    let r = run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let c = r.climb.clone().unwrap();
    println!("1.15 m: climbed {:.3} m of {:.3} planned; slip {:.2} mm; peak torque {:.0} %", c.height_climbed, c.planned_climb, c.max_slip * 1e3, c.peak_torque_ratio * 100.0);
    assert!(r.outcome.success, "{}", r.outcome.reason);
    assert_eq!(c.rounds_done, c.rounds_planned);
    assert!(c.height_climbed >= 0.5, "climbed {:.3} m", c.height_climbed);
    assert!((c.height_climbed - c.planned_climb).abs() < 0.03);
    assert!(c.peak_torque_ratio <= 1.0);
    // (Measured: 0.88 mm.)
    assert!(c.max_slip <= 0.002, "slid {:.2} mm", c.max_slip * 1e3);
}

/// Walls 1.40 m apart: no leg reaches its planned deflection; the run ends as a failure
/// naming the round and the leg (exit 1, `infeasible-kinematics`), not as bad input.
#[test]
fn a_climb_no_leg_can_execute_ends_with_infeasible_kinematics() {
    let path = scenario(1.40, "");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_chimney")).arg("run").arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("FAILURE: infeasible-kinematics: round ") && stdout.contains(": leg LF: foot target"), "{stdout}");
    // `chimney plan` gives the same verdict.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_chimney")).arg("plan").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
}
