//! General limb kinematics (URDF chains, `robots::chain`, which `LegKinematics` runs on
//! for every robot) against SiLVIA's closed form (`robots::Analytic`), in the same run,
//! and against a physics step (issue #12: the general path should cost under 5 % of a
//! step): forward kinematics + contact Jacobian of all six legs (the closed form's
//! forward kinematics alone, for scale), and one leg's inverse kinematics; then SCALER,
//! whose 5-bar legs solve their loops (`robots::Linkage`) in every forward kinematics,
//! against its own physics step.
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
    scaler(n / 4, m);
}

/// SCALER (walking) standing: its physics step (two substeps, loop closures) against
/// FK + contact Jacobian of its four closed legs and one leg's inverse kinematics.
fn scaler(n: usize, m: usize) {
    let dir = std::env::temp_dir().join(format!("chimney-bench-scaler-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("ground.toml"), "[ground]\nheight = 0.0\nmu = 0.8\n").unwrap();
    let scenario = format!(
        "name = \"bench\"\nrobot = \"scaler\"\nworld = {:?}\nseed = 0\nduration = 3.0\n\n[physics]\nbacklash = false\nfriction_in_bias_pass = true\nsubsteps = 2\n\n[stance]\nbody_position = [0.0, 0.0, 0.29]\npush = 0.005\npush_ramp = 1.0\nrelease = 1.0\n\n[stance.feet]\nLF = {{ ground = true, x = 0.1355, y = 0.31 }}\nRF = {{ ground = true, x = 0.1355, y = -0.31 }}\nLR = {{ ground = true, x = -0.1355, y = 0.31 }}\nRR = {{ ground = true, x = -0.1355, y = -0.31 }}\n\n[task]\nkind = \"hold\"\n\n[success]\nmax_creep_speed = 1.0e-4\nmax_slip = 0.002\nmin_body_height = 0.1\nmax_torque_ratio = 1.0\n",
        dir.join("ground.toml").display().to_string()
    );
    std::fs::write(dir.join("stand.toml"), scenario).unwrap();
    let setup = Setup::load(dir.join("stand.toml")).unwrap();
    let robot = &setup.robot;
    let q: Vec<Vec<f64>> = setup.stance.footholds.iter().map(|h| h.as_ref().unwrap().q_touch.clone()).collect();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 2.0 {
        run.step();
    }
    let step = per_call(2000, |_| run.step());
    let down = -Vector3::z();
    let fk = per_call(n, |i| {
        for (l, leg) in robot.legs.iter().enumerate() {
            let qq = [q[l][0] + 1e-9 * i as f64, q[l][1], q[l][2]];
            black_box(leg.kinematics.foot_center(&qq));
            black_box(leg.kinematics.contact_jacobian(&qq, &down));
        }
    });
    // One leg's loop solved by the planar closed form (what FK uses) and by the general
    // Gauss-Newton from the reference, fresh angles each call.
    let link = robot.legs[0].kinematics.linkage.as_ref().expect("a 5-bar");
    let assemble_fast = per_call(n, |i| {
        black_box(link.assemble(&[q[0][0] + 1e-9 * i as f64, q[0][1], q[0][2]]));
    });
    let assemble_general = per_call(n, |i| {
        black_box(link.assemble_general(&[q[0][0] + 1e-9 * i as f64, q[0][1], q[0][2]]));
    });
    let kin = &robot.legs[0].kinematics;
    let target = kin.foot_center(&q[0]);
    // Each target a little apart, so that no posture repeats (the linkage remembers its
    // last few assemblies by their exact angles).
    let ik = per_call(m / 4, |i| {
        black_box(kin.inverse(&(target + Vector3::new(1e-7 * i as f64, 0.0, 0.0))).unwrap());
    });
    println!("SCALER (walking, 5-bar legs), single thread; a physics step standing (2 substeps): {:.1} µs", step * 1e6);
    println!("  all 4 legs: FK + contact Jacobian through the linkages {:.2} µs ({:.1} % of a step)", fk * 1e6, fk / step * 100.0);
    println!("  one leg's loop closed: planar closed form + actuation map {:.2} µs; Gauss-Newton alone {:.2} µs ({:.1}x)", assemble_fast * 1e6, assemble_general * 1e6, assemble_general / assemble_fast);
    println!("  IK, one leg (from its rest pose): {:.1} µs ({:.1} % of a step)", ik * 1e6, ik / step * 100.0);
    println!("  target: FK + Jacobian of all limbs under 5 % of a physics step -> {}", if fk < 0.05 * step { "met" } else { "NOT met" });
    let _ = std::fs::remove_dir_all(&dir);
}
