//! General limb kinematics (URDF chains, `robots::chain`, which `LegKinematics` runs on
//! for every robot) against SiLVIA's closed form (`robots::Analytic`), in the same run,
//! and against a physics step (issue #12: the general path should cost under 5 % of a
//! step): forward kinematics + contact Jacobian of all six legs (the closed form's
//! forward kinematics alone, for scale), and one leg's inverse kinematics.
//!
//! Run: `cargo bench -p sim --bench kinematics`.

use nalgebra::Vector3;
use robots::chain::IkSettings;
use sim::{Run, Setup};
use std::hint::black_box;
use std::time::Instant;

fn per_call(n: usize, mut f: impl FnMut(usize)) -> f64 {
    let t0 = Instant::now();
    for i in 0..n {
        f(i);
    }
    t0.elapsed().as_secs_f64() / n as f64
}

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/scenarios/brace.toml");
    let setup = Setup::load(path).unwrap();
    let robot = &setup.robot;
    let q: Vec<Vec<f64>> = setup.stance.footholds.iter().zip(&robot.legs).map(|(h, l)| h.as_ref().map_or(l.rest.clone(), |h| h.q_touch.clone())).collect();
    let toward = Vector3::new(0.0, 1.0, 0.0);
    let closed: Vec<robots::Analytic> = robot.legs.iter().map(|l| l.kinematics.analytic.expect("SiLVIA's closed form")).collect();

    // A physics step of the braced robot, for scale.
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < setup.scenario.settle_time() {
        run.step();
    }
    let step = per_call(3000, |_| run.step());

    let n = 20_000;
    let analytic_fk = per_call(n, |i| {
        for (l, c) in closed.iter().enumerate() {
            let qq = [q[l][0] + 1e-9 * i as f64, q[l][1], q[l][2]];
            black_box(c.foot_center(&qq));
        }
    });
    let general_fk = per_call(n, |i| {
        for (l, leg) in robot.legs.iter().enumerate() {
            let qq = [q[l][0] + 1e-9 * i as f64, q[l][1], q[l][2]];
            black_box(leg.kinematics.foot_center(&qq));
            black_box(leg.kinematics.contact_jacobian(&qq, &toward));
        }
    });
    let leg = 1;
    let target = robot.legs[leg].kinematics.foot_center(&q[leg]);
    let m = 2000;
    let analytic_ik = per_call(m, |_| {
        black_box(robot.legs[leg].kinematics.inverse(&target).unwrap());
    });
    let kin = &robot.legs[leg].kinematics;
    let general_ik = per_call(m, |_| {
        black_box(kin.inverse_numerical(&target, &robot.legs[leg].rest).unwrap());
    });
    // Tracking, as a controller would each cycle: from the last solution, no other seeds.
    let tracking = IkSettings { seeds: 0, ..Default::default() };
    let near: Vec<f64> = q[leg].iter().map(|v| v + 0.01).collect();
    let tracking_ik = per_call(m, |_| {
        black_box(kin.chain.inverse("LM", &target, &kin.foot_point, &near, &tracking).unwrap());
    });
    println!("SiLVIA, single thread; a physics step of the braced robot: {:.1} µs", step * 1e6);
    println!("  all 6 legs: closed-form FK {:.2} µs; general chain FK + contact Jacobian {:.2} µs ({:.1}x; {:.2} % of a step)", analytic_fk * 1e6, general_fk * 1e6, general_fk / analytic_fk, general_fk / step * 100.0);
    println!("  IK, one leg (from its rest pose): analytic {:.2} µs, general chain {:.1} µs ({:.0}x; {:.1} % of a step)", analytic_ik * 1e6, general_ik * 1e6, general_ik / analytic_ik, general_ik / step * 100.0);
    println!("  IK tracking (from 0.01 rad off, no other seeds): general chain {:.2} µs ({:.0}x analytic; {:.1} % of a step)", tracking_ik * 1e6, tracking_ik / analytic_ik, tracking_ik / step * 100.0);
    println!("  target: FK + Jacobian of all limbs under 5 % of a physics step -> {}", if general_fk < 0.05 * step { "met" } else { "NOT met" });
}
