//! Structure compliance (section 4.3): SiLVIA's links bend at flexures, in the simulator
//! and in the compliance model alike (`[physics] link_compliance = true`).

use crate::common;

use nalgebra::{Matrix3, Vector3};
use planners::compliance::{joint_compliance, limb_stiffness_with_structure, structure_compliance};
use sim::physics::BuildOptions;
use sim::sensors::foot_contact;
use sim::{run, Loaded, Run, RunOptions, Setup};

/// The scenario with flexible links, and without gear play (the model has none: the
/// link springs are compared alone).
fn flexible(path: std::path::PathBuf) -> Loaded {
    let mut l = Loaded::load(path).unwrap();
    l.scenario.physics.link_compliance = true;
    l.scenario.physics.backlash = false;
    Loaded::from_scenario(l.scenario).unwrap()
}

/// Each contact leg's (joint, structure) compliance at its foothold, body frame, m/N.
fn compliances(setup: &Setup) -> Vec<(String, Matrix3<f64>, Matrix3<f64>)> {
    let body = setup.stance.body_pose;
    setup.robot.legs.iter().enumerate().filter_map(|(li, leg)| {
        let hold = setup.stance.footholds[li].as_ref()?;
        let toward = body.rotation.inverse() * -hold.normal;
        let j = leg.kinematics.contact_jacobian(&hold.q_touch, &toward);
        let cols = leg.kinematics.flexure_jacobian(&hold.q_touch, &toward, &leg.flexures);
        let springs: Vec<(Vector3<f64>, f64)> = cols.into_iter().zip(&leg.flexures).map(|(c, f)| (c, f.stiffness)).collect();
        Some((leg.name.clone(), joint_compliance(&j, &setup.robot.leg_joint_stiffness(li)), structure_compliance(&springs)))
    }).collect()
}

/// SiLVIA's flexures are calibrated to the dissertation's gauge: the structure takes
/// about 30 % of the toe compliance (trace of C, eq 4.7's `J k⁻¹ Jᵀ` plus the links'
/// `Σ j_f j_fᵀ / k_f`) at the braced stance. Off by default: rigid links, no flexures.
#[test]
fn the_structure_takes_30_percent_of_the_toe_compliance() {
    let setup = Setup::plan(flexible(common::brace())).unwrap();
    let mut shares = Vec::new();
    for (leg, cj, cs) in compliances(&setup) {
        let share = cs.trace() / (cj + cs).trace();
        println!("{leg}: structure {:.1} % of the toe compliance", share * 100.0);
        // README: 29.6-30.8 % by leg.
        assert!((0.29..0.315).contains(&share), "{leg}: {share}");
        shares.push(share);
    }
    let mean = shares.iter().sum::<f64>() / shares.len() as f64;
    println!("mean {:.1} %", mean * 100.0);
    assert!((mean - 0.30).abs() < 0.01, "{mean}");
    assert!(Loaded::load(common::brace()).unwrap().robot.legs.iter().all(|l| l.flexures.is_empty()));
}

/// One leg, body fixed, gravity off, foot pushed 2 cm into the wall: with flexible links
/// the simulator's contact force is the compliance model's `K = (J k⁻¹ Jᵀ + Σ j_f j_fᵀ /
/// k_f)⁻¹` times the push, and it is softer than the rigid leg's by the model's ratio.
#[test]
fn a_flexible_leg_pushes_as_the_model_with_link_springs_says() {
    let push = |flex: bool| {
        let mut loaded = if flex { flexible(common::brace()) } else { common::without_play(common::brace()) };
        let sc = &mut loaded.scenario;
        sc.stance.feet.retain(|k, _| k == "LM");
        sc.stance.push = 0.02;
        sc.physics.gravity = 0.0;
        let setup = Setup::plan(loaded).unwrap();
        let mut run = Run::new(&setup, BuildOptions { fixed_base: true }).unwrap();
        for _ in 0..1500 {
            run.step();
        }
        let leg = setup.robot.legs.iter().position(|l| l.name == "LM").unwrap();
        let measured = foot_contact(run.physics(), leg).force();
        let hold = setup.stance.footholds[leg].clone().unwrap();
        let body = setup.stance.body_pose;
        let l = &setup.robot.legs[leg];
        let toward = body.rotation.inverse() * -hold.normal;
        let j = l.kinematics.contact_jacobian(&hold.q_touch, &toward);
        let springs: Vec<(Vector3<f64>, f64)> = l.kinematics.flexure_jacobian(&hold.q_touch, &toward, &l.flexures).into_iter().zip(&l.flexures).map(|(c, f)| (c, f.stiffness)).collect();
        let k_body = limb_stiffness_with_structure(&j, &setup.robot.leg_joint_stiffness(leg), &springs).unwrap();
        let r = body.rotation.to_rotation_matrix();
        let linear = r * k_body * r.transpose() * (hold.normal * 0.02);
        // The model without linearizing: the leg bent as the push bends it.
        let posture = setup.stance.posture(&setup.world);
        let model = posture.model(&setup.robot, 0.0).unwrap();
        let commanded = [body.inverse() * (hold.contact - hold.normal * 0.02)];
        let exact = posture.foot_forces(&setup.robot, &model, &commanded, 0.0).unwrap()[0];
        (measured, linear, exact, hold.normal)
    };
    let (rigid, rigid_linear, rigid_exact, n) = push(false);
    let (flex, flex_linear, flex_exact, _) = push(true);
    let err = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm() / b.norm();
    println!("rigid links: {:.2} N (model {:.2} N linear, {:.2} N bent); flexible: {:.2} N (model {:.2} N linear, {:.2} N bent)", rigid.dot(&n), rigid_linear.dot(&n), rigid_exact.dot(&n), flex.dot(&n), flex_linear.dot(&n), flex_exact.dot(&n));
    println!("flexible vs model: {:.2} % off linear, {:.2} % off bent", err(flex, flex_linear) * 100.0, err(flex, flex_exact) * 100.0);
    // Rigid: the unlinearized model agrees with the simulator (measured 0.8 %).
    assert!(err(rigid, rigid_exact) < 0.015, "{}", err(rigid, rigid_exact));
    // Flexible: the links bend up to 0.05 rad under this 2 cm push, which the linear
    // stiffness does not see (measured 3.7 % off); the bent model agrees as the rigid one
    // does (measured 1.1 %).
    assert!(err(flex, flex_exact) < 0.015, "{:.2} %", err(flex, flex_exact) * 100.0);
    assert!(err(flex, flex_linear) < 0.06, "{:.2} %", err(flex, flex_linear) * 100.0);
    // Softer than the rigid leg, by the model's ratio.
    let (ratio, model_ratio) = (flex.dot(&n) / rigid.dot(&n), flex_exact.dot(&n) / rigid_exact.dot(&n));
    println!("normal force ratio flexible / rigid: simulator {ratio:.3}, model {model_ratio:.3}");
    // README: 17 % less than rigid (measured 0.828).
    assert!((ratio - 0.828).abs() < 0.01, "the links should soften the leg by 17 %: {ratio}");
    assert!((ratio - model_ratio).abs() < 0.01, "{ratio} vs {model_ratio}");
}

/// The braced robot with flexible links holds, and the force plan (made with the link
/// springs in the compliance model) is compared with the simulator's foot forces.
#[test]
fn with_flexible_links_the_brace_holds_to_its_plan() {
    let setup = Setup::plan(flexible(common::root().join("worlds/scenarios/brace_planned.toml"))).unwrap();
    let r = run(&setup, &RunOptions { duration: Some(3.0), trace_rate: 0.0, ..Default::default() }).unwrap();
    let plan = setup.stance.force_plan.clone().unwrap();
    let mut e: Vec<f64> = plan.legs.iter().enumerate().map(|(c, &leg)| (r.feet[leg].final_contact.force() - plan.forces[c]).norm() / plan.forces[c].norm()).collect();
    e.sort_by(f64::total_cmp);
    let median = e[e.len() / 2];

    println!("force plan vs simulation with flexible links: median {:.2} %, worst {:.2} %; creep {:.4} mm/s", median * 100.0, e[e.len() - 1] * 100.0, r.creep_speed.unwrap() * 1e3);
    assert!(r.outcome.success, "{}", r.outcome.reason);
    // The same scenario again: the same result, byte for byte.
    let again = run(&setup, &RunOptions { duration: Some(3.0), trace_rate: 0.0, ..Default::default() }).unwrap();
    assert_eq!(serde_json::to_string(&again).unwrap(), serde_json::to_string(&r).unwrap());
    // Measured 0.95 % (rigid links: 0.7 %, tests/suite/world_features.rs): the plan's commands
    // come from the bent leg model, and the hover goals make up for the flexures' sag.
    assert!(median < 0.015, "{median}");
}

/// One round of the parallel climb with flexible links (and the gear play, the
/// default): it succeeds and meets its force plans. The climber tells where its feet are
/// from the joint angles it reads and, with flexures, the bend the force in its servo
/// springs gives them (`RobotModel::loaded_contact_point`): without that, measured 4.5 %
/// median off the plans (rigid-link forward kinematics misplaces a loaded foot by the
/// links' bend).
#[test]
fn a_climb_round_with_flexible_links_meets_its_plans() {
    let mut l = Loaded::load(common::root().join("worlds/scenarios/climb_parallel.toml")).unwrap();
    l.scenario.physics.link_compliance = true;
    if let worlds::Task::Climb(c) = &mut l.scenario.task {
        c.posture.insert("rounds".into(), toml::Value::Integer(1));
        c.min_climb = 0.05;
    }
    let setup = Setup::plan(Loaded::from_scenario(l.scenario).unwrap()).unwrap();
    let r = run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let c = r.climb.as_ref().unwrap();
    println!("flexible links, one round: climbed {:.4} m, forces {:.1} % median / {:.1} % p90 off the plans, slip {:.2} mm", c.height_climbed, c.force_error_median * 100.0, c.force_error_p90 * 100.0, c.max_slip * 1e3);
    assert!(r.outcome.success, "{}", r.outcome.reason);
    // Measured 0.057 m, 2.3 % / 6.4 % (rigid links: 0.058 m, 1.8 %).
    assert!(c.height_climbed > 0.05, "{}", c.height_climbed);
    assert!(c.force_error_median < 0.04 && c.force_error_p90 < 0.10, "{} {}", c.force_error_median, c.force_error_p90);
}

/// Flexures anywhere: the test puts them on other links, points and axes than SiLVIA's
/// own (the coxa bending about its pitch axis, the tibia about a diagonal of its y and z
/// axes), and one leg pushed 2 cm still pushes as the bent-leg model says, softer than
/// with rigid links (102 N).
#[test]
fn flexures_on_other_links_and_axes_push_as_the_model_says() {
    let mut loaded = flexible(common::brace());
    let sc = &mut loaded.scenario;
    sc.stance.feet.retain(|k, _| k == "LM");
    sc.stance.push = 0.02;
    sc.physics.gravity = 0.0;
    let li = loaded.robot.legs.iter().position(|l| l.name == "LM").unwrap();
    let leg = &mut loaded.robot.legs[li];
    let flex = |link: &str, segment, at: [f64; 3], axis: [f64; 3], stiffness| robots::Flexure { link: link.into(), segment, at: at.into(), axis: nalgebra::Unit::new_normalize(axis.into()), stiffness, damping: 1e-3 * stiffness };
    leg.flexures = vec![flex("LM_coxa", 0, [0.03, 0.0, 0.0], [0.0, 1.0, 0.0], 150.0), flex("LM_tibia", 2, [0.25, 0.0, 0.0], [0.0, 1.0, 1.0], 80.0)];
    let setup = Setup::plan(loaded).unwrap();
    let mut run = Run::new(&setup, BuildOptions { fixed_base: true }).unwrap();
    for _ in 0..1500 {
        run.step();
    }
    let measured = foot_contact(run.physics(), li).force();
    let hold = setup.stance.footholds[li].clone().unwrap();
    let body = setup.stance.body_pose;
    let posture = setup.stance.posture(&setup.world);
    let model = posture.model(&setup.robot, 0.0).unwrap();
    let commanded = [body.inverse() * (hold.contact - hold.normal * 0.02)];
    let bent = posture.foot_forces(&setup.robot, &model, &commanded, 0.0).unwrap()[0];
    let err = (measured - bent).norm() / bent.norm();
    println!("coxa and diagonal tibia flexures: simulator {:.2?} N, bent model {:.2?} N, {:.2} % apart", measured.as_slice(), bent.as_slice(), err * 100.0);
    assert!(err < 0.015, "{:.2} %", err * 100.0);
    assert!(-measured.y < 95.0, "the flexures should soften the push: {measured}");
}
