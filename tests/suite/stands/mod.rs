//! Braces and stands judged against the compliance model, for the tests of robots chimney
//! was not written for (tests/suite/any_robot.rs, tests/suite/scaler.rs).
#![allow(dead_code)]

use nalgebra::Vector3;
use sim::{Run, Setup};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// A brace between parallel walls (the world at `world`) for the robot at `robot`: the
/// body at height `body_z`, each foot `(leg, wall, x, z)` (body frame) pushed `push` into
/// its wall; through the emulated buses when `bus`, else driven directly.
#[allow(clippy::too_many_arguments)]
pub fn brace_scenario(dir: &Path, robot: &Path, world: &Path, feet: &[(&str, &str, f64, f64)], body_z: f64, push: f64, bus: bool, duration: f64) -> PathBuf {
    let mut s = format!(
        "name = \"brace-generated\"\nrobot = {:?}\nworld = {:?}\nseed = 0\nduration = {duration}\n\n[physics]\nbacklash = false\n\n[bus]\nin_loop = {bus}\n\n[stance]\nbody_position = [0.0, 0.0, {body_z}]\npush = {push}\npush_ramp = 0.3\nrelease = 0.3\n\n[stance.feet]\n",
        robot.display().to_string(),
        world.display().to_string()
    );
    for (leg, wall, x, z) in feet {
        writeln!(s, "{leg} = {{ wall = \"{wall}\", x = {x}, z = {z} }}").unwrap();
    }
    s += "\n[task]\nkind = \"hold\"\n\n[success]\nmax_creep_speed = 1.0e-4\nmax_slip = 0.002\nmin_body_height = 0.1\nmax_torque_ratio = 1.0\n";
    let path = dir.join("brace.toml");
    std::fs::write(&path, s).unwrap();
    path
}

/// [`braced_against_the_model`], asserting the worst foot's force within `foot` of the
/// model's and the total within `total` (fractions).
pub fn agrees_with_the_model(setup: &Setup, settle: f64, foot: f64, total: f64) {
    let (worst, sum) = braced_against_the_model(setup, settle);
    assert!(worst < foot, "worst foot force error {:.2} %", worst * 100.0);
    assert!(sum < total, "total force error {:.2} %", sum * 100.0);
}

/// The braced equilibrium the compliance model predicts (eq 4.14-4.18 with the legs'
/// exact springs, `Posture::equilibrium`) against the simulator after `settle` s and
/// one more second: prints both, asserts no creep and the weight carried, and returns
/// the worst foot's force error and the total push's (fractions).
pub fn braced_against_the_model(setup: &Setup, settle: f64) -> (f64, f64) {
    let r = &setup.robot;
    let posture = setup.stance.posture(&setup.world);
    let inv = posture.body.inverse();
    let push = setup.scenario.stance.push;
    let commanded: Vec<_> = posture.contacts.iter().map(|c| inv * (c.point - c.normal * push)).collect();
    let g = setup.scenario.physics.gravity;
    let settled = posture.equilibrium(r, &commanded, g).unwrap();
    let mut run = Run::new(setup, Default::default()).unwrap();
    while run.physics().time < settle {
        run.step();
    }
    let z2 = run.physics().body_pose().translation.z;
    while run.physics().time < settle + 0.9 {
        run.step();
    }
    // The last 0.1 s averaged: a contact that chatters step to step (the sum of the
    // feet's forces alternating about the weight) is judged by its mean.
    let n = setup.robot.legs.len();
    let (mut mean, mut centres, mut steps) = (vec![Vector3::zeros(); n], vec![Vector3::zeros(); n], 0.0);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    while run.physics().time < settle + 1.0 {
        run.step();
        let mut sum = 0.0;
        for (k, (c, p)) in run.feet().iter().enumerate() {
            mean[k] += c.force();
            centres[k] += p.coords;
            sum += c.force().z;
        }
        (lo, hi) = (lo.min(sum), hi.max(sum));
        steps += 1.0;
    }
    let feet: Vec<(Vector3<f64>, nalgebra::Point3<f64>)> = mean.iter().zip(&centres).map(|(f, p)| (f / steps, nalgebra::Point3::from(p / steps))).collect();
    println!("the feet's vertical forces summed, each step of the last 0.1 s: {lo:.2} to {hi:.2} N");
    let body = run.physics().body_pose();
    let creep = (body.translation.z - z2).abs();
    // The scenario's own success criteria held too (creep over its window, slip, torque).
    let outcome = run.finish(Vec::new()).outcome;
    assert!(outcome.success, "{}", outcome.reason);
    let total: Vector3<f64> = feet.iter().map(|(f, _)| f).sum();
    let weight = r.total_mass * g;
    println!("{}, {:.2} kg: body settled {:.4} m (model {:.4} m), creep {:.4} mm in the last second, feet carry {:.2} N of {weight:.2} N", r.name, r.total_mass, body.translation.z, settled.body.translation.z, creep * 1e3, total.z);
    assert!(creep < 1e-4, "the body creeps {creep} m in a second");
    assert!((total.z - weight).abs() < 0.01 * weight, "vertical {:.3} vs weight {weight:.3}", total.z);
    let (mut worst, mut push_sim, mut push_model, mut slid) = (0.0f64, 0.0, 0.0, 0.0f64);
    for (c, f_model) in posture.contacts.iter().zip(&settled.forces) {
        let f_sim = feet[c.leg].0;
        let err = (f_sim - f_model).norm() / f_model.norm();
        let centre = feet[c.leg].1;
        // The foot's centre along its surface, in the simulator and as the model rolls it.
        let along = |v: Vector3<f64>| v - c.normal * v.dot(&c.normal);
        let kin = &r.legs[c.leg].kinematics;
        let rolled = settled.body * kin.foot_center(&r.leg_angles(c.leg, &settled.model.q));
        let start = c.point + c.normal * kin.foot_radius;
        let (moved, modelled) = (along(centre - start), along(rolled - start));
        println!("{}: model [{:.2}, {:.2}, {:.2}] N, sim [{:.2}, {:.2}, {:.2}] N ({:.2} %); its centre moved {:.2} mm along its surface ({:.2} mm rolling in the model)", r.legs[c.leg].name, f_model.x, f_model.y, f_model.z, f_sim.x, f_sim.y, f_sim.z, err * 100.0, moved.norm() * 1e3, modelled.norm() * 1e3);
        worst = worst.max(err);
        slid = slid.max((moved - modelled).norm());
        push_sim += f_sim.dot(&c.normal);
        push_model += f_model.dot(&c.normal);
    }
    let total_err = (push_sim - push_model).abs() / push_model;
    println!("worst foot {:.2} %, total push model {push_model:.2} N, sim {push_sim:.2} N ({:.2} %)", worst * 100.0, total_err * 100.0);
    let model_dz = settled.body.translation.z - posture.body.translation.z;
    let sim_dz = body.translation.z - posture.body.translation.z;
    println!("body rise: model {:.3} mm, sim {:.3} mm", model_dz * 1e3, sim_dz * 1e3);
    // Within 5 %, or within how far the feet slid along their surfaces while they loaded
    // (beyond the model's rolling: rapier's friction lets a loading foot creep a little
    // before it holds; on SCALER's 1.2 mm sag, 0.1-0.25 mm).
    let tolerance = (0.05 * sim_dz.abs().max(1e-3)).max(slid);
    assert!((model_dz - sim_dz).abs() < tolerance, "body rise: model {model_dz} m, sim {sim_dz} m (feet slid up to {slid} m)");
    assert!(push_model > 6.0 * r.total_mass * g * 0.1, "the push should be a good part of the weight a foot");
    (worst, total_err)
}

/// A quadruped standing on flat ground (μ 0.8), its body at `height`, its feet straight
/// below the body points `feet` (leg, x, y), each pushed `push` into the ground over 1 s
/// while a hand holds the body, which it lets go over 2 s (a stand's legs sag as they
/// take the weight: the creep window starts once they have); through
/// the emulated buses when `bus`, else driven directly. Returns the scenario's path.
pub fn stand_scenario(dir: &Path, robot: &Path, height: f64, feet: &[(&str, f64, f64)], push: f64, bus: bool, duration: f64) -> PathBuf {
    let world = dir.join("ground.toml");
    std::fs::write(&world, "[ground]\nheight = 0.0\nmu = 0.8\n").unwrap();
    let mut s = format!("name = \"stand\"\nrobot = {:?}\nworld = {:?}\nseed = 0\nduration = {duration}\n\n[physics]\nbacklash = false\n\n[bus]\nin_loop = {bus}\n\n[stance]\nbody_position = [0.0, 0.0, {height}]\npush = {push}\npush_ramp = 1.0\nrelease = 2.0\n\n[stance.feet]\n", robot.display().to_string(), world.display().to_string());
    for (leg, x, y) in feet {
        writeln!(s, "{leg} = {{ ground = true, x = {x}, y = {y} }}").unwrap();
    }
    s += "\n[task]\nkind = \"hold\"\n\n[success]\nmax_creep_speed = 1.0e-4\nmax_slip = 0.002\nmin_body_height = 0.1\nmax_torque_ratio = 1.0\n";
    let path = dir.join("stand.toml");
    std::fs::write(&path, s).unwrap();
    path
}
