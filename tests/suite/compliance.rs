//! The compliance model (eq 4.7, 4.13-4.18) against the simulator for a braced SiLVIA.

use crate::common;


use nalgebra::Vector3;
use planners::compliance;
use sim::{Run, Setup};

#[test]
fn compliance_model_predicts_the_braced_foot_forces() {
    // The model's springs have no play: compared without it (with it, the feet's forces
    // are 3.4 % off the model's: tests/suite/world_features.rs).
    let setup = Setup::plan(common::without_play(common::brace())).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    let posture = setup.stance.posture(&setup.world);
    let model = posture.model(&setup.robot, setup.scenario.physics.gravity).unwrap();
    let push = setup.scenario.stance.push;
    let walls: Vec<Vector3<f64>> = posture.contacts.iter().map(|c| c.normal * push).collect();
    let linear = compliance::solve(&model.feet, &model.load, &walls).unwrap();
    // The feet are commanded `push` into their walls, in the body frame.
    let inv = posture.body.inverse();
    let commanded: Vec<_> = posture.contacts.iter().map(|c| inv * (c.point - c.normal * push)).collect();
    let settled = posture.equilibrium(&setup.robot, &commanded, setup.scenario.physics.gravity).unwrap();
    println!("equilibrium: {} Newton iterations, residual {:.2e}", settled.iterations, settled.residual);
    while run.physics().time < 3.0 {
        run.step();
    }
    let sim_body = run.physics().body_pose();
    let sim_dz = sim_body.translation.z - setup.stance.body_pose.translation.z;
    println!("body rise: linear model {:.5} m, equilibrium {:.5} m, sim {sim_dz:.5} m", linear.body_deflection.z, settled.body.translation.z - posture.body.translation.z);
    let feet = run.feet();
    let report = |name: &str, forces: &[Vector3<f64>]| {
        let mut worst: f64 = 0.0;
        let (mut total_sim, mut total_model) = (0.0, 0.0);
        for (c, f_model) in posture.contacts.iter().zip(forces) {
            let f_sim = feet[c.leg].0.force();
            let err = (f_sim - f_model).norm() / f_model.norm();
            println!("{name} {}: model {:7.2} {:7.2} {:7.2}  sim {:7.2} {:7.2} {:7.2}  error {:5.2} %", setup.robot.legs[c.leg].name, f_model.x, f_model.y, f_model.z, f_sim.x, f_sim.y, f_sim.z, err * 100.0);
            worst = worst.max(err);
            total_sim += f_sim.dot(&c.normal);
            total_model += f_model.dot(&c.normal);
        }
        let total_err = (total_sim - total_model).abs() / total_model;
        println!("{name}: worst foot {:.2} %, total normal force model {total_model:.2} N, sim {total_sim:.2} N, error {:.2} %", worst * 100.0, total_err * 100.0);
        (worst, total_err)
    };
    let (worst_linear, total_linear) = report("linear (eq 4.17 at the commanded pose)", &linear.forces);
    let (worst, total_err) = report("equilibrium (eq 4.14-4.18, Newton)", &settled.forces);
    // The single linearization is a fair first guess; the equilibrium is the model's answer.
    assert!(worst_linear < 0.25 && total_linear < 0.12, "{worst_linear} {total_linear}");
    assert!(worst < 0.10, "worst foot force error {:.2} %", worst * 100.0);
    assert!(total_err < 0.02, "total normal force error {:.2} %", total_err * 100.0);
    let model_dz = settled.body.translation.z - posture.body.translation.z;
    assert!((model_dz - sim_dz).abs() < 0.05 * sim_dz.abs(), "body rise {model_dz} vs {sim_dz}");
}
