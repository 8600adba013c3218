//! Grasping in the simulator (issue #13 item 3): SCALER (climbing) with its LF gripper on
//! a hold, its body in the hand. The closed gripper grasps the hold within reach and
//! the others, closed on nothing, miss; the grasp's pin carries the force the leg's
//! servos hold (statics, eq 4.3: `Jᵀ f = −τ − τ_g`), pressing into the hold; when the
//! hand lets the robot go, its weight shears the grasp off (eq 3.2: beyond the drawn
//! adhesion limit plus friction), a named failure, and the robot falls.
//!
//! Measured (seed 3): grasped at 0.301 s; the grasp's force (pin + contact) and the one
//! the leg's six servos hold (least squares through the 3×6 Jacobian) 0.48 % apart,
//! pressing 13.6 N (asserted 5 %); sheared off at 2.24 s, 48.6 N of shear beyond its
//! 31.2 N limit plus 17.1 N of friction. 11.7 s of the suite (one GP fit, three runs).

mod common;

use robots::force_from_torques;
use sim::grasp::GraspEventKind;
use sim::{Run, Setup};
use std::path::{Path, PathBuf};

/// The hold where LF's grasp point touches the left wall with the body at 0.6 m (as in
/// the climbing brace of tests/scaler.rs): body-frame x 0.1355, z −0.3.
fn scenario(dir: &Path, seed: u64) -> PathBuf {
    let world = dir.join("wall.toml");
    std::fs::write(&world, "[ground]\nheight = 0.0\nmu = 0.8\n\n[[walls]]\nname = \"left\"\npoint = [0.0, 0.43, 0.0]\nnormal = [0.0, -1.0, 0.0]\nwidth = 2.0\nheight = 2.0\nmu = 0.6\n\n[[holds]]\nname = \"h\"\nwall = \"left\"\nu = 0.1355\nv = 0.3\nsize = [0.08, 0.06, 0.03]\nmu = 0.9\n").unwrap();
    let robot = Path::new(robots::ROBOTS_DIR).join("scaler/climbing.toml");
    let s = format!(
        "name = \"grasp\"\nrobot = {:?}\nworld = {:?}\nseed = {seed}\nduration = 4.0\n\n[physics]\nbacklash = false\nsubsteps = 2\n\n[bus]\nin_loop = false\n\n[stance]\nbody_position = [0.0, 0.0, 0.6]\npush = 0.01\npush_ramp = 1.2\nrelease = 1.5\n\n[stance.feet]\nLF = {{ hold = \"h\" }}\n\n[task]\nkind = \"hold\"\n\n[success]\nmax_creep_speed = 1.0\nmax_slip = 1.0\nmin_body_height = 0.3\nmax_torque_ratio = 10.0\n",
        robot.display().to_string(),
        world.display().to_string()
    );
    let path = dir.join(format!("grasp-{seed}.toml"));
    std::fs::write(&path, s).unwrap();
    path
}

#[test]
fn a_gripper_grasps_its_hold_carries_what_its_servos_hold_and_shears_off_under_the_robots_weight() {
    let dir = common::scratch("grasp");
    let setup = Setup::load(scenario(&dir, 3)).unwrap();
    let r = &setup.robot;
    assert_eq!(setup.grippers.len(), 4);
    let lf = r.legs.iter().position(|l| l.name == "LF").unwrap();
    let g = r.grippers.iter().position(|g| g.leg == lf).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    // Grasped at the closing time (the fingers are closed from the start: the stance
    // holds them at 0); the other three close on nothing.
    while run.physics().time < 1.15 {
        run.step();
    }
    let events = run.grasping().events.clone();
    println!("{events:#?}");
    let grasped: Vec<_> = events.iter().filter(|e| matches!(e.kind, GraspEventKind::Grasped { .. })).collect();
    assert_eq!(grasped.len(), 1);
    assert!(grasped[0].gripper == "LF" && (grasped[0].time - 0.3).abs() < 0.0015, "{:?}", grasped[0]);
    let GraspEventKind::Grasped { state, limit, mean, cautious, .. } = grasped[0].kind.clone() else { unreachable!() };
    assert!(cautious < mean && limit > 0.0 && (state[3] - 0.9).abs() < 1e-12);
    let missed: Vec<&str> = events.iter().filter(|e| matches!(&e.kind, GraspEventKind::Missed { reason } if reason.contains("no hold"))).map(|e| e.gripper.as_str()).collect();
    assert_eq!(missed, ["RF", "LR", "RR"]);
    // The pin's force against the LF servos' torques through the leg's contact Jacobian.
    let f_pin = run.grasping().force(g, run.physics(), &run.feet()[lf].0).unwrap();
    let body = run.physics().body_pose();
    let leg = &r.legs[lf];
    let q: Vec<f64> = leg.joints.iter().map(|&j| run.servos()[j].position).collect();
    let normal = nalgebra::Vector3::new(0.0, -1.0, 0.0);
    let toward = body.rotation.inverse() * -normal;
    let jac = leg.kinematics.contact_jacobian(&q, &toward);
    let g_body = body.rotation.inverse() * nalgebra::Vector3::new(0.0, 0.0, -setup.scenario.physics.gravity);
    let tau_g = leg.kinematics.gravity_torque(&q, &g_body);
    let tau = nalgebra::DVector::from_iterator(q.len(), leg.joints.iter().zip(tau_g.iter()).map(|(&j, tg)| -run.servos()[j].torque() - tg));
    let f_servos = body.rotation * force_from_torques(&jac, &tau).unwrap();
    let off = (f_pin - f_servos).norm() / f_pin.norm();
    println!("pin {f_pin:.3?} N, from the servos {f_servos:.3?} N: {:.2} % apart; pressing {:.2} N", off * 100.0, f_pin.dot(&normal));
    assert!(f_pin.dot(&normal) > 1.0, "the push presses the gripper into the hold");
    assert!(off < 0.05, "pin and servos {:.2} % apart", off * 100.0);
    // Let go by the hand: the robot's weight shears the grasp off, and it falls.
    while run.physics().time < 4.0 && !run.monitor().must_stop() {
        run.step();
    }
    let result = run.finish(Vec::new());
    let grasps = result.grasps.clone().unwrap();
    let failed: Vec<_> = grasps.events.iter().filter(|e| matches!(e.kind, GraspEventKind::Failed { .. })).collect();
    println!("{failed:#?}\n{:?}", result.outcome);
    assert_eq!(failed.len(), 1);
    let GraspEventKind::Failed { hold, shear, normal: pressing, limit: l2, reason } = failed[0].kind.clone() else { unreachable!() };
    assert!(hold == "h" && l2 == limit && failed[0].time > 0.6);
    assert!(reason.contains("sheared off") && shear > limit + 0.9 * pressing.max(0.0), "{reason}");
    assert!(!result.outcome.success && result.outcome.reason.starts_with("GraspFailure") && result.outcome.reason.contains("gripper LF on hold h"), "{}", result.outcome.reason);
    let m = &grasps.grippers[g];
    assert!(m.grasps == 1 && m.failures == 1 && m.peak_utilization >= 1.0);
    // The same seed, the same limit and failure; another seed, another limit.
    let again = sim::run(&Setup::load(scenario(&dir, 3)).unwrap(), &Default::default()).unwrap();
    assert_eq!(serde_json::to_string(&again.grasps).unwrap(), serde_json::to_string(&result.grasps).unwrap());
    let other = Setup::load(scenario(&dir, 4)).unwrap();
    let mut run = Run::new(&other, Default::default()).unwrap();
    while run.physics().time < 0.35 {
        run.step();
    }
    let other_limit = run.grasping().events.iter().find_map(|e| match e.kind { GraspEventKind::Grasped { limit, .. } => Some(limit), _ => None }).unwrap();
    assert_ne!(other_limit, limit);
}
