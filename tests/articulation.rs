//! `[physics] articulation`: one multibody per leg (`limbs`) against one for the whole
//! robot (`robot`, the default), on the braced SiLVIA: the same forces and pose within
//! what the mounts' solved joints cost, the mounts holding, both without creep.
//! (The speed is benches/physics_steps.rs' and benches/engines.rs'.)

mod common;

use sim::{Loaded, Run, Setup};
use worlds::Articulation;

/// The braced SiLVIA (no play) after 2 s: each foot's force, the body's height, the
/// body's rise in the last second, and the mounts' worst joint error.
fn braced(articulation: Articulation) -> (Vec<nalgebra::Vector3<f64>>, f64, f64, (f64, f64)) {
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
        assert_eq!(run.physics().mounts.len(), setup.robot.legs.len(), "one mount per leg");
    } else {
        assert!(run.physics().mounts.is_empty());
    }
    (forces, z, z - z1, worst)
}

#[test]
fn one_multibody_per_leg_braces_as_one_multibody_for_the_robot() {
    let (f_robot, z_robot, rise_robot, _) = braced(Articulation::Robot);
    let (f_limbs, z_limbs, rise_limbs, (gap, turn)) = braced(Articulation::Limbs);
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
    let (again, z_again, _, _) = braced(Articulation::Limbs);
    assert!(again.iter().zip(&f_limbs).all(|(a, b)| a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits())) && z_again.to_bits() == z_limbs.to_bits(), "limbs is not deterministic");
    for (name, rise) in [("robot", rise_robot), ("limbs", rise_limbs)] {
        assert!(rise.abs() < 1.0e-5, "{name}: the body moved {:.4} mm in the last second", rise * 1e3);
    }
}
