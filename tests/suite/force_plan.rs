//! The SOCP force planner (section 5.1.4) against the simulator, its infeasibility
//! reports, and the safety factors it claims.

use crate::common;

use planners::contact::Posture;
use planners::force::{plan_forces, ConstraintFamily, ForceSettings};
use planners::PlannerError;
use sim::{Run, Setup};
use worlds::ForcePlanSpec;

fn brace_posture() -> (Setup, Posture) {
    let setup = Setup::plan(common::without_play(common::brace())).unwrap();
    let posture = setup.stance.posture(&setup.world);
    (setup, posture)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Runs the brace stance with its push from the force planner; returns the median
/// errors of foot force and of each leg's peak joint torque, plan against simulation.
fn execute(relinearizations: usize, weight: f64) -> (f64, f64) {
    // Without gear play, as the compliance model the plan is made on (with it: 3.4 %,
    // tests/suite/world_features.rs).
    let mut loaded = common::without_play(common::brace());
    loaded.scenario.stance.force_plan = Some(ForcePlanSpec { s_mu: 1.8, weight, relinearizations, min_normal_force: 0.0, tracking: 0.0 });
    let setup = Setup::plan(loaded).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    let plan = setup.stance.force_plan.clone().unwrap();
    while run.physics().time < 3.0 {
        run.step();
    }
    assert!(run.monitor().failures.is_empty(), "{:?}", run.monitor().failures);
    let feet = run.feet();
    let mut force_errors = Vec::new();
    let mut torque_errors = Vec::new();
    for (c, &leg) in plan.legs.iter().enumerate() {
        let f_sim = feet[leg].0.force();
        let f_plan = plan.forces[c];
        let e = (f_sim - f_plan).norm() / f_plan.norm();
        let l = &setup.robot.legs[leg];
        let peak_sim = l.joints.iter().map(|&j| run.servos()[j].torque().abs()).fold(0.0, f64::max);
        let peak_plan = plan.torques[c].amax();
        let et = (peak_sim - peak_plan).abs() / peak_plan;
        println!("{}: plan {:7.2} {:7.2} {:7.2} N, sim {:7.2} {:7.2} {:7.2} N ({:4.1} %); peak torque plan {peak_plan:5.2} sim {peak_sim:5.2} N·m ({:4.1} %)", l.name, f_plan.x, f_plan.y, f_plan.z, f_sim.x, f_sim.y, f_sim.z, e * 100.0, et * 100.0);
        force_errors.push(e);
        torque_errors.push(et);
    }
    let (mf, mt) = (median(force_errors), median(torque_errors));
    println!("w {weight}, {relinearizations} Newton steps: median error foot force {:.2} %, peak joint torque {:.2} %; S_tau {:.3}, S_mu {:.3}", mf * 100.0, mt * 100.0, plan.s_tau, plan.s_mu);
    (mf, mt)
}

#[test]
fn the_simulator_executing_the_plan_gets_the_planned_forces() {
    // README: foot forces within 1 % median, peak joint torques within 3 % (measured
    // 0.6 % / 2.0 % at w = 0.001, 0.3 % / 0.3 % at w = 0.02).
    for weight in [1e-3, 0.02] {
        let (mf, mt) = execute(2, weight);
        assert!(mf < 0.01 && mt < 0.03, "median errors {mf} {mt}");
    }
    // The dissertation's single linearization, for the record (not asserted tightly).
    let (mf, mt) = execute(0, 1e-3);
    assert!(mf < 0.5 && mt < 0.5, "median errors {mf} {mt}");
}

#[test]
fn newton_steps_refine_the_commands_not_the_forces() {
    let (setup, posture) = brace_posture();
    let one = plan_forces(&setup.robot, &posture, &ForceSettings { relinearizations: 0, ..Default::default() }).unwrap();
    let three = plan_forces(&setup.robot, &posture, &ForceSettings::default()).unwrap();
    // Both honour the same safety factors.
    assert!(one.s_mu >= 1.8 - 1e-4 && three.s_mu >= 1.8 - 1e-4);
    // Same forces (one program); the commands differ by the Newton steps.
    for (a, b) in one.forces.iter().zip(&three.forces) {
        assert!((a - b).norm() < 1e-9);
    }
    let moved: f64 = one.deflections.iter().zip(&three.deflections).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
    println!("commands moved by the Newton steps: up to {:.2} mm", moved * 1e3);
    assert!(moved > 1e-5 && moved < 0.01);
    let total = |p: &planners::force::ForcePlan| p.forces.iter().zip(&posture.contacts).map(|(f, c)| f.dot(&c.normal)).sum::<f64>();
    let diff = (total(&one) - total(&three)).abs() / total(&three);
    println!("total push: one solve {:.1} N, three {:.1} N ({:.1} % apart)", total(&one), total(&three), diff * 100.0);
    assert!(diff < 0.3);
}

#[test]
fn reported_safety_factors_are_the_ones_the_solution_achieves() {
    let (setup, posture) = brace_posture();
    let plan = plan_forces(&setup.robot, &posture, &ForceSettings::default()).unwrap();
    let model = posture.with_body(posture.body).model(&setup.robot, 9.81).unwrap();
    // Torque: every |τ| ≤ τ_max / S_τ, with equality at the worst joint.
    let mut tightest: f64 = 0.0;
    for (t, m) in plan.torques.iter().zip(&model.torque_max) {
        for k in 0..3 {
            assert!(t[k].abs() <= m[k] / plan.s_tau + 1e-9);
            tightest = tightest.max(t[k].abs() * plan.s_tau / m[k]);
        }
    }
    assert!((tightest - 1.0).abs() < 1e-9);
    assert!(plan.s_tau >= 1.0);
    // Friction: every |f_t| ≤ (μ / S_μ) f_n, with equality at the worst foot, S_μ ≥ 1.8.
    let mut tight: f64 = 0.0;
    for (f, c) in plan.forces.iter().zip(&posture.contacts) {
        let fn_ = f.dot(&c.normal);
        let ft = (f - c.normal * fn_).norm();
        assert!(fn_ > 0.0);
        assert!(ft <= c.mu / plan.s_mu * fn_ + 1e-9);
        tight = tight.max(ft * plan.s_mu / (c.mu * fn_));
    }
    assert!((tight - 1.0).abs() < 1e-9);
    assert!(plan.s_mu >= 1.8 - 1e-4, "{}", plan.s_mu);
    // The forces balance the weight (eq 4.15) and τ = Jᵀf (eq 4.3) at the settled pose.
    let sum: nalgebra::Vector3<f64> = plan.forces.iter().sum();
    assert!((sum.z - setup.robot.total_mass * 9.81).abs() < 1e-3 * sum.z, "{sum}");
    // A larger weight on the normal force pushes harder and trades S_τ for S_μ.
    let harder = plan_forces(&setup.robot, &posture, &ForceSettings { weight: 0.02, ..Default::default() }).unwrap();
    assert!(harder.s_mu > plan.s_mu && harder.s_tau < plan.s_tau, "{} {} / {} {}", harder.s_mu, plan.s_mu, harder.s_tau, plan.s_tau);
}

#[test]
fn low_friction_is_reported_as_friction_infeasible() {
    let (setup, mut posture) = brace_posture();
    for c in &mut posture.contacts {
        c.mu = 0.05;
    }
    match plan_forces(&setup.robot, &posture, &ForceSettings::default()) {
        Err(PlannerError::Infeasible { family, message }) => {
            assert_eq!(family, ConstraintFamily::Friction, "{message}");
            assert!(message.contains("friction"), "{message}");
        }
        other => panic!("expected friction-infeasible, got {other:?}"),
    }
}

#[test]
fn a_tiny_torque_limit_is_reported_as_torque_infeasible() {
    let (mut setup, posture) = brace_posture();
    for j in &mut setup.robot.joints {
        j.law.torque_max = 0.5;
    }
    match plan_forces(&setup.robot, &posture, &ForceSettings::default()) {
        Err(PlannerError::Infeasible { family, message }) => assert_eq!(family, ConstraintFamily::Torque, "{message}"),
        other => panic!("expected torque-infeasible, got {other:?}"),
    }
}

#[test]
fn twelve_critical_instants_between_two_postures() {
    let (setup, from) = brace_posture();
    let rise = nalgebra::Vector3::new(0.0, 0.0, 0.1);
    let mut to = from.clone();
    to.body.translation.vector += rise;
    for c in &mut to.contacts {
        c.point += rise;
    }
    let order: Vec<usize> = (0..6).collect();
    let instants = planners::force::critical_instants(&setup.robot, &from, &to, &order).unwrap();
    assert_eq!(instants.len(), 12);
    let plans = planners::force::plan_instants(&setup.robot, &instants, &ForceSettings::default());
    let weight = setup.robot.total_mass * 9.81;
    for (i, (inst, plan)) in instants.iter().zip(&plans).enumerate() {
        let plan = plan.as_ref().unwrap_or_else(|e| panic!("{}: {e}", inst.label));
        let lifting = i % 2 == 0;
        assert_eq!(inst.posture.contacts.len(), if lifting { 5 } else { 6 }, "{}", inst.label);
        assert_eq!(inst.label.starts_with("lift"), lifting);
        let sum: nalgebra::Vector3<f64> = plan.forces.iter().sum();
        assert!((sum.z - weight).abs() < 1e-3 * weight, "{}: {sum}", inst.label);
        assert!(plan.s_mu >= 1.8 - 1e-4 && plan.s_tau >= 1.0, "{}", inst.label);
        // The body moves its share of the way up each push.
        let z = inst.posture.body.translation.z - from.body.translation.z;
        let expect = 0.1 * i.div_ceil(2) as f64 / 6.0;
        assert!((z - expect).abs() < 1e-12, "{}: {z} vs {expect}", inst.label);
        println!("{:9} {} contacts: S_tau {:.2}, S_mu {:.2}, total push {:.1} N", inst.label, inst.posture.contacts.len(), plan.s_tau, plan.s_mu, plan.forces.iter().zip(&inst.posture.contacts).map(|(f, c)| f.dot(&c.normal)).sum::<f64>());
    }
    // Standing on five feet costs safety: the lowest S_τ is at a lift.
    let worst = plans.iter().enumerate().min_by(|a, b| a.1.as_ref().unwrap().s_tau.total_cmp(&b.1.as_ref().unwrap().s_tau)).unwrap().0;
    assert!(worst % 2 == 0, "lowest S_tau at {}", instants[worst].label);
}

#[test]
fn a_grippers_shear_carries_what_friction_cannot() {
    // Eq 3.2 in the force planner: at μ = 0.1 no push holds SiLVIA's brace inside the
    // cones shrunk by S_μ = 1.8 (μ/S_μ = 0.056); with each foot a gripper that may count on
    // 15 N of shear, it does: every gripping force within its 15 N, every reaction
    // f − f_g inside its shrunk cone (the S_μ reported is over the reactions), the body's
    // load balanced; more adhesion, less squeeze.
    let (setup, mut posture) = brace_posture();
    for c in &mut posture.contacts {
        c.mu = 0.1;
    }
    let settings = ForceSettings::default();
    assert!(matches!(plan_forces(&setup.robot, &posture, &settings), Err(PlannerError::Infeasible { family: ConstraintFamily::Friction, .. })));
    let squeeze = |adhesion: f64| {
        let mut p = posture.clone();
        for c in &mut p.contacts {
            c.adhesion = adhesion;
        }
        let plan = plan_forces(&setup.robot, &p, &settings).unwrap_or_else(|e| panic!("adhesion {adhesion} N: {e}"));
        for ((c, f), fg) in p.contacts.iter().zip(&plan.forces).zip(&plan.grips) {
            assert!(fg.norm() <= adhesion * (1.0 + 1e-6) + 1e-6 && fg.dot(&c.normal).abs() < 1e-6, "f_g {fg:?} beyond {adhesion} N or not shear");
            let fr = f - fg;
            let (n, t) = (fr.dot(&c.normal), (fr - c.normal * fr.dot(&c.normal)).norm());
            assert!(t <= c.mu / settings.s_mu * n * (1.0 + 1e-5) + 1e-6, "reaction outside its cone: {t} N of shear on {n} N");
        }
        assert!(plan.s_mu >= settings.s_mu * (1.0 - 1e-5), "S_μ {}", plan.s_mu);
        let weight = setup.robot.total_mass * settings.gravity;
        let up: f64 = plan.forces.iter().map(|f| f.z).sum();
        assert!((up - weight).abs() < 1e-4 * weight, "{up} N up for {weight} N");
        let pushed: f64 = p.contacts.iter().zip(&plan.forces).map(|(c, f)| f.dot(&c.normal)).sum();
        println!("adhesion {adhesion} N a foot: total push {pushed:.2} N, S_μ {:.3}, gripping {:.2?} N", plan.s_mu, plan.grips.iter().map(|g| g.norm()).collect::<Vec<_>>());
        pushed
    };
    // (The planner counts on adhesion / S_μ: 15 and 30 N at S_μ 1.8.)
    let (some, more) = (squeeze(27.0), squeeze(54.0));
    assert!(more < some, "more adhesion, more squeeze: {more} vs {some} N");
}
