//! Braced SiLVIA between parallel walls: it holds at μ = 1.0, slides at μ = 0.2 as
//! Coulomb friction predicts, its forces balance its weight, and runs are deterministic.
//! And `[physics] articulation`: one multibody per leg (`limbs`) against one for the
//! whole robot (`robot`, the default): the same forces and pose within what the mounts'
//! solved joints cost, the mounts holding, both without creep.

use crate::common;

use sim::{run, Loaded, Run, RunOptions, Setup};
use worlds::Articulation;

const G: f64 = 9.81;

#[test]
fn braced_silvia_holds_for_10_s_without_creep() {
    let setup = Setup::load(common::brace()).unwrap();
    assert_eq!(setup.world.walls.iter().map(|w| w.mu).collect::<Vec<_>>(), vec![1.0, 1.0]);
    let r = run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let creep = r.creep_speed.unwrap();
    println!("creep {:.5} mm/s over {:.1} s; outcome {}", creep * 1e3, r.sim_time, r.outcome.reason);
    assert!((r.sim_time - 10.0).abs() < 1e-6);
    // 0.01 mm/s: tight enough to catch the 0.07-0.09 mm/s creep that friction in the
    // bias pass gave (README), measured 0.0002 mm/s.
    assert!(creep < 1e-5, "body creeps at {:.4} mm/s", creep * 1e3);
    assert!(r.outcome.success, "{}", r.outcome.reason);
    for f in &r.feet {
        assert!(f.final_contact.normal_force > 5.0, "foot {} barely touches", f.leg);
        assert!(f.max_slip < 0.002, "foot {} slid {} m", f.leg, f.max_slip);
    }
}

#[test]
fn foot_forces_balance_the_weight() {
    let setup = Setup::load(common::brace()).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 2.0 {
        run.step();
    }
    let feet = run.feet();
    let f: nalgebra::Vector3<f64> = feet.iter().map(|(c, _)| c.force()).sum();
    let weight = setup.robot.total_mass * G;
    println!("sum of foot forces {f:.3} N, weight {weight:.3} N");
    assert!((f.z - weight).abs() / weight < 0.01, "vertical {:.3} vs weight {weight:.3}", f.z);
    assert!(f.x.abs() < 0.01 * weight && f.y.abs() < 0.01 * weight, "horizontal forces do not cancel: {f}");
}

#[test]
fn at_mu_0_2_it_slides_down_as_coulomb_predicts() {
    let mut setup = Loaded::load(common::brace()).unwrap();
    for w in &mut setup.world.walls {
        w.mu = 0.2;
    }
    setup.scenario.stance.body_position[2] = 2.0;
    setup.scenario.success.min_body_height = 0.3;
    let mass = setup.robot.total_mass;
    let setup = Setup::plan(setup).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    let settle = setup.scenario.settle_time() + 0.05;
    let (mut ts, mut zs, mut fn_sum) = (Vec::new(), Vec::new(), Vec::new());
    while run.physics().time < settle + 0.4 && !run.monitor().must_stop() {
        run.step();
        let t = run.physics().time;
        if t >= settle {
            ts.push(t - settle);
            zs.push(run.physics().body_pose().translation.z);
            fn_sum.push(run.feet().iter().map(|(c, _)| c.normal_force).sum::<f64>());
        }
    }
    assert!(ts.len() > 300, "the slide ended early: {}", run.monitor().failures.first().map_or("", |f| &f.detail));
    // Least-squares fit z = z0 + v0 t + a t²/2.
    let a = fit_acceleration(&ts, &zs);
    let normal = fn_sum.iter().sum::<f64>() / fn_sum.len() as f64;
    let predicted = -(G - 0.2 * normal / mass);
    println!("acceleration {a:.4} m/s², Coulomb prediction {predicted:.4} m/s² (ΣFn = {normal:.1} N)");
    assert!(predicted < -1.0, "μ = 0.2 should not hold the robot");
    assert!(((a - predicted) / predicted).abs() < 0.05, "{a} vs {predicted}");
}

fn fit_acceleration(t: &[f64], z: &[f64]) -> f64 {
    let mut m = nalgebra::Matrix3::zeros();
    let mut b = nalgebra::Vector3::zeros();
    for (&t, &z) in t.iter().zip(z) {
        let row = nalgebra::Vector3::new(1.0, t, 0.5 * t * t);
        m += row * row.transpose();
        b += row * z;
    }
    (m.try_inverse().unwrap() * b)[2]
}

#[test]
fn same_scenario_and_seed_give_identical_results() {
    let mut loaded = Loaded::load(common::brace()).unwrap();
    loaded.scenario.stance.jitter = 0.002;
    loaded.scenario.seed = 7;
    let opts = RunOptions { duration: Some(1.5), ..Default::default() };
    let setup = Setup::plan(loaded.clone()).unwrap();
    let a = serde_json::to_string(&run(&setup, &opts).unwrap()).unwrap();
    let b = serde_json::to_string(&run(&setup, &opts).unwrap()).unwrap();
    assert_eq!(a, b);
    // The seed matters: another seed moves the start.
    loaded.scenario.seed = 8;
    let c = serde_json::to_string(&run(&Setup::plan(loaded).unwrap(), &opts).unwrap()).unwrap();
    assert_ne!(a, c);
}

/// The braced SiLVIA (no play) after 2 s: each foot's force, the body's height, the
/// body's rise in the last second, and the mounts' worst joint error.
fn braced_in(articulation: Articulation) -> (Vec<nalgebra::Vector3<f64>>, f64, f64, (f64, f64)) {
    let mut l: Loaded = common::without_play(common::brace());
    l.scenario.physics.articulation = articulation;
    let setup = Setup::plan(l).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    let mut z1 = 0.0;
    while run.physics().time < 2.0 {
        run.step();
        if (run.physics().time - 1.0).abs() < 1e-9 {
            z1 = run.physics().body_pose().translation.z;
        }
    }
    assert!(run.monitor().failures.is_empty(), "{articulation:?}: {:?}", run.monitor().failures);
    let z = run.physics().body_pose().translation.z;
    let forces = run.feet().iter().map(|(c, _)| c.force()).collect();
    let worst = run.physics().mount_errors().into_iter().fold((0.0f64, 0.0f64), |w, e| (w.0.max(e.0), w.1.max(e.1)));
    if articulation == Articulation::Limbs {
        assert_eq!(run.physics().robot.mounts.len(), setup.robot.legs.len(), "one mount per leg");
    } else {
        assert!(run.physics().robot.mounts.is_empty());
    }
    (forces, z, z - z1, worst)
}

#[test]
fn one_multibody_per_leg_braces_as_one_multibody_for_the_robot() {
    let (f_robot, z_robot, rise_robot, _) = braced_in(Articulation::Robot);
    let (f_limbs, z_limbs, rise_limbs, (gap, turn)) = braced_in(Articulation::Limbs);
    let total = |f: &[nalgebra::Vector3<f64>]| f.iter().map(|v| v.norm()).sum::<f64>();
    println!("body height: robot {z_robot:.5} m, limbs {z_limbs:.5} m; rise in the last second {:.4} / {:.4} mm", rise_robot * 1e3, rise_limbs * 1e3);
    println!("mounts' worst joint error: {:.4} mm, {:.5} rad", gap * 1e3, turn);
    let mut worst = 0.0f64;
    for (k, (a, b)) in f_robot.iter().zip(&f_limbs).enumerate() {
        let e = (a - b).norm() / a.norm();
        worst = worst.max(e);
        println!("foot {k}: robot [{:.2}, {:.2}, {:.2}] N, limbs [{:.2}, {:.2}, {:.2}] N ({:.2} %)", a.x, a.y, a.z, b.x, b.y, b.z, e * 100.0);
    }
    let total_err = (total(&f_limbs) - total(&f_robot)).abs() / total(&f_robot);
    println!("worst foot {:.2} %, total {:.3} %", worst * 100.0, total_err * 100.0);
    // Measured: worst foot 0.99 %, total 0.015 %, the body 0.07 mm lower, the mounts
    // apart 0.05 mm and 0.0003 rad (the legs' springs are exact either way; the mounts'
    // joints are solved with the contacts). The bounds leave about 2-4x.
    assert!(worst < 0.02, "a foot's force differs by {:.2} %", worst * 100.0);
    assert!(total_err < 0.001, "the feet's total force differs by {:.3} %", total_err * 100.0);
    assert!((z_limbs - z_robot).abs() < 3.0e-4, "body height {z_limbs} vs {z_robot}");
    assert!(gap < 2.0e-4 && turn < 2.0e-3, "a mount came apart: {gap} m, {turn} rad");
    // Same scenario, same result, bit for bit.
    let (again, z_again, _, _) = braced_in(Articulation::Limbs);
    assert!(again.iter().zip(&f_limbs).all(|(a, b)| a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits())) && z_again.to_bits() == z_limbs.to_bits(), "limbs is not deterministic");
    for (name, rise) in [("robot", rise_robot), ("limbs", rise_limbs)] {
        assert!(rise.abs() < 1.0e-5, "{name}: the body moved {:.4} mm in the last second", rise * 1e3);
    }
}
