//! World elements and run mechanics beyond the plain brace: friction patches, non-parallel
//! walls, instability detection, and gear backlash.

use crate::common;

use sim::physics::BuildOptions;
use sim::{run, Loaded, Run, RunOptions, Setup};
use sim::sensors::foot_contact;
use worlds::FrictionPatch;

fn brace() -> Loaded {
    Loaded::load(common::brace()).unwrap()
}

#[test]
fn a_friction_patch_sets_the_mu_of_the_feet_on_it() {
    let mut setup = brace();
    // Covers the left wall's front foothold (x = 0.28 m is u = 0.28 on the left wall).
    setup.world.patches.push(FrictionPatch { wall: "left".into(), u: [0.2, 0.4], v: [0.5, 0.9], mu: 0.6 });
    let setup = Setup::plan(setup).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 1.0 {
        run.step();
    }
    for (i, leg) in setup.robot.legs.iter().enumerate() {
        let c = foot_contact(run.physics(), i);
        let want = if leg.name == "LF" { 0.6 } else { 1.0 };
        assert!((c.mu - want).abs() < 1e-6, "foot {} uses mu {} (want {want})", leg.name, c.mu);
        assert!(c.friction_used() <= c.mu + 1e-3, "foot {} beyond its friction cone", leg.name);
    }
}

#[test]
fn a_patch_too_slippery_for_a_foot_makes_it_slide() {
    let mut setup = brace();
    // The whole left wall at mu 0.05: the left feet cannot hold their share.
    setup.world.patches.push(FrictionPatch { wall: "left".into(), u: [-1.5, 1.5], v: [0.0, 3.0], mu: 0.05 });
    let r = run(&Setup::plan(setup).unwrap(), &RunOptions { duration: Some(3.0), trace_rate: 0.0, ..Default::default() }).unwrap();
    assert!(!r.outcome.success);
    let kinds: Vec<_> = r.outcome.failures.iter().map(|f| f.kind).collect();
    assert!(kinds.contains(&sim::metrics::FailureKind::Slip), "{kinds:?}");
}

#[test]
fn braced_between_walls_at_alpha_10_deg_it_holds() {
    let mut setup = brace();
    let dir = common::scratch("alpha");
    let world = dir.join("alpha10.toml");
    std::fs::write(&world, "[chimney]\ndistance = 1.23\nalpha_deg = 10.0\nmu = 1.0\n").unwrap();
    setup.world = worlds::World::load(&world).unwrap();
    let r = run(&Setup::plan(setup.clone()).unwrap(), &RunOptions { duration: Some(3.0), trace_rate: 0.0, ..Default::default() }).unwrap();
    assert!(r.outcome.success, "{}", r.outcome.reason);
    // The walls close in toward +x, so their normals push the robot back along -x, which friction must hold.
    let fx: f64 = r.feet.iter().map(|f| f.final_contact.force[0]).sum();
    let fn_x: f64 = r.feet.iter().map(|f| f.final_contact.normal[0] * f.final_contact.normal_force).sum();
    assert!(fn_x < -1.0, "normal forces should push toward -x, got {fn_x}");
    assert!(fx.abs() < 0.02 * setup.robot.total_mass * 9.81, "net horizontal force {fx}");
}

#[test]
fn exploding_velocities_end_the_run_as_unstable() {
    let mut setup = brace();
    setup.scenario.physics.max_speed = 1e-4; // the push ramp alone moves faster than this
    let r = run(&Setup::plan(setup).unwrap(), &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    assert!(!r.outcome.success);
    assert_eq!(r.outcome.failures[0].kind, sim::metrics::FailureKind::Unstable);
    assert!(r.sim_time < 0.3, "the run should stop at once, ran {} s", r.sim_time);
    assert!(r.outcome.reason.contains("Unstable"), "{}", r.outcome.reason);
}

/// Gear backlash (section 4.3) loading from rest acts as a dead band of the position error: each joint's
/// torque drops by `k·band/2`, so the foot force drops by `J⁻ᵀ (k·band/2·sign)`.
#[test]
fn backlash_shifts_the_zero_force_point() {
    let one_leg = |band: f64| {
        let mut setup = brace();
        setup.scenario.stance.feet.retain(|k, _| k == "LM");
        setup.scenario.physics.gravity = 0.0;
        let leg = setup.robot.legs.iter().position(|l| l.name == "LM").unwrap();
        for j in setup.robot.legs[leg].joints.clone() {
            setup.robot.joints[j].law.backlash = band;
        }
        let setup = Setup::plan(setup).unwrap();
        let mut run = Run::new(&setup, BuildOptions { fixed_base: true }).unwrap();
        while run.physics().time < 1.5 {
            run.step();
        }
        let torques: Vec<f64> = setup.robot.legs[leg].joints.iter().map(|&j| run.servos()[j].torque()).collect();
        (foot_contact(run.physics(), leg).force(), torques)
    };
    let (f0, t0) = one_leg(0.0);
    let band = 0.01;
    let (f1, t1) = one_leg(band);
    let k = brace().robot.joints[0].law.stiffness;
    for j in 1..3 {
        // Femur and tibia carry the push; each loses k·band/2 of torque.
        let drop = t0[j].abs() - t1[j].abs();
        assert!((drop - k * band / 2.0).abs() < 0.05 * k * band / 2.0, "joint {j}: dropped {drop}, expected {}", k * band / 2.0);
    }
    let shift = (f0 - f1).norm() / f0.norm();
    println!("force without backlash {:.2} N, with {:.2} N ({:.1} % less)", f0.norm(), f1.norm(), shift * 100.0);
    assert!(f1.norm() < f0.norm());
}

/// SiLVIA's backlash is calibrated to section 4.3 (Fig 4.3): loading a toe one way then
/// the other, its zero-force point shifts by about 2.5 mm. Through the dead band each
/// joint's zero-torque angle shifts by the play `b` between loading directions, so along
/// the wall normal `n` the toe's shifts by `Σ_j |nᵀ J_j| b_j`: at SiLVIA's braced stance
/// 2.5 mm within 0.2 mm on average over the legs, each leg within 0.5 mm (the middle legs
/// stand wider).
#[test]
fn silvias_backlash_shifts_the_toe_zero_force_point_by_2_5_mm() {
    let mut on = brace();
    on.scenario.physics.backlash = true;
    let setup = Setup::plan(Loaded::from_scenario(on.scenario).unwrap()).unwrap();
    let body = setup.stance.body_pose;
    let mut shifts = Vec::new();
    for (i, leg) in setup.robot.legs.iter().enumerate() {
        let hold = setup.stance.footholds[i].as_ref().unwrap();
        let toward = body.rotation.inverse() * -hold.normal;
        let j = leg.kinematics.contact_jacobian(&hold.q_touch, &toward);
        let n = body.rotation.inverse() * hold.normal;
        let shift: f64 = (0..3).map(|k| (n.dot(&j.column(k))).abs() * setup.robot.joints[leg.joints[k]].law.backlash).sum();
        println!("{}: toe zero-force shift {:.2} mm", leg.name, shift * 1e3);
        assert!((shift - 0.0025).abs() < 0.0005, "{}: {:.2} mm", leg.name, shift * 1e3);
        shifts.push(shift);
    }
    let mean = shifts.iter().sum::<f64>() / shifts.len() as f64;
    assert!((mean - 0.0025).abs() < 0.0002, "mean {:.2} mm", mean * 1e3);
    // On by default; `[physics] backlash = false` takes the play out.
    assert!(brace().robot.joints.iter().all(|j| j.law.backlash == 0.0056));
    assert!(common::without_play(common::brace()).robot.joints.iter().all(|j| j.law.backlash == 0.0));
}

/// Backlash on (the stance goals preloaded by half the play the way each servo pushes):
/// the braced robot still holds, and the force plan's (the compliance model's) foot
/// forces are reported against the simulator's with and without backlash.
#[test]
fn with_backlash_the_brace_holds_and_the_plan_is_compared() {
    let error = |backlash: bool| {
        let mut l = Loaded::load(common::root().join("worlds/scenarios/brace_planned.toml")).unwrap();
        l.scenario.physics.backlash = backlash;
        let setup = Setup::plan(Loaded::from_scenario(l.scenario).unwrap()).unwrap();
        let r = run(&setup, &RunOptions { duration: Some(3.0), trace_rate: 0.0, ..Default::default() }).unwrap();
        let plan = setup.stance.force_plan.clone().unwrap();
        let mut e: Vec<f64> = plan.legs.iter().enumerate().map(|(c, &leg)| (r.feet[leg].final_contact.force() - plan.forces[c]).norm() / plan.forces[c].norm()).collect();
        e.sort_by(f64::total_cmp);
        (r, e[e.len() / 2])
    };
    let (r0, e0) = error(false);
    let (r1, e1) = error(true);
    println!("force plan vs simulation, median: {:.2} % without backlash, {:.2} % with; creep {:.4} / {:.4} mm/s", e0 * 100.0, e1 * 100.0, r0.creep_speed.unwrap() * 1e3, r1.creep_speed.unwrap() * 1e3);
    // It holds (every criterion, creep too).
    assert!(r1.outcome.success, "{}", r1.outcome.reason);
    // Measured 0.7 % and 3.4 %: every joint ends outside its band, so with the preload
    // each servo's law is the no-backlash one; what is left is the loading path (the
    // brace's friction forces depend on it, and the dead band delays each torque).
    assert!(e0 < 0.01 && e1 < 0.04, "{e0} {e1}");
    assert!(e1 > e0, "backlash should cost agreement");
}

/// Real URDFs carry bare frames (no <inertial>: a `base_link` root, a sensor mount).
/// SiLVIA with both added loads, braces, and holds with the same foot forces as without
/// them (they weigh nothing); a bare link on a moving joint with nothing massive fixed to
/// it is refused naming the joint (tests/suite/cli.rs has the exit code).
#[test]
fn bare_frame_links_load_and_change_nothing() {
    let dir = common::scratch("bare-frames");
    let silvia = std::path::Path::new(robots::ROBOTS_DIR).join("silvia");
    let urdf = std::fs::read_to_string(silvia.join("silvia.urdf")).unwrap();
    let root = r#"<link name="base_link"/><joint name="base_to_body" type="fixed"><parent link="base_link"/><child link="body"/></joint>"#;
    let imu = r#"<link name="imu_frame"/><joint name="imu_mount" type="fixed"><origin xyz="0 0 0.05"/><parent link="body"/><child link="imu_frame"/></joint>"#;
    let frames = format!("{root}{imu}</robot>");
    let frames = frames.as_str();
    std::fs::write(dir.join("silvia.urdf"), urdf.replacen("</robot>", frames, 1)).unwrap();
    std::fs::copy(silvia.join("robot.toml"), dir.join("robot.toml")).unwrap();
    let scenario = std::fs::read_to_string(common::brace()).unwrap()
        .replace("robot = \"silvia\"", &format!("robot = \"{}\"", dir.join("robot.toml").display()))
        .replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", common::root().display()));
    std::fs::write(dir.join("brace.toml"), scenario).unwrap();
    let options = RunOptions { duration: Some(3.0), trace_rate: 0.0, ..Default::default() };
    let framed = run(&Setup::load(dir.join("brace.toml")).unwrap(), &options).unwrap();
    let plain = run(&Setup::plan(brace()).unwrap(), &options).unwrap();
    assert!(framed.outcome.success, "{}", framed.outcome.reason);
    for (a, b) in framed.feet.iter().zip(&plain.feet) {
        let (fa, fb) = (a.final_contact.normal_force, b.final_contact.normal_force);
        println!("{}: {fa:.4} N with bare frames, {fb:.4} N without", a.leg);
        assert!((fa - fb).abs() <= 1e-3 * fb, "{}: {fa} vs {fb}", a.leg);
    }
    // A bare link that a moving joint turns, with nothing massive fixed to it: refused.
    let start = urdf.find("<link name=\"LF_tibia\">").unwrap();
    let i0 = start + urdf[start..].find("<inertial>").unwrap();
    let i1 = i0 + urdf[i0..].find("</inertial>").unwrap() + "</inertial>".len();
    std::fs::write(dir.join("silvia.urdf"), format!("{}{}", &urdf[..i0], &urdf[i1..])).unwrap();
    let e = robots::RobotModel::load(dir.join("robot.toml")).unwrap_err().to_string();
    assert!(e.contains("silvia.urdf") && e.contains("joint `LF_tibia`") && e.contains("no mass"), "{e}");
}
