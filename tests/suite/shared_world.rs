//! Robots sharing a world (`Physics::add_robot`, issue #19's growth curve): a second
//! SiLVIA braced 1 m along the chimney (x, along its walls, widened to 8 m) from the first, started at the first's braced
//! state and holding its goals, takes the same push (its six feet's forces within 2 %
//! of the first's, measured 1.2 %; their vertical sum its weight within 1 %), settles
//! where it is put as its fresh contacts take the load (0.57 mm, asserted under 1 mm)
//! and then does not creep (0.1 µm in the last 0.25 s, asserted 10 µm), and leaves the
//! first robot's physics as it was alone (measured bit for bit; asserted: the body
//! within 1 nm, the feet's forces within 1e-6).

use crate::common;

use nalgebra::{Translation3, Vector3};
use sim::sensors::{collider_contact, foot_contact};
use sim::{Run, Setup};

const G: f64 = 9.81;
/// How long both robots stand after the second is put in, s (0.5 s at dt 1 ms).
const STEPS: usize = 500;

#[test]
fn a_second_robot_in_the_world_is_braced_as_the_first_and_leaves_it_alone() {
    let mut loaded = sim::Loaded::load(common::brace()).unwrap();
    for w in &mut loaded.world.walls {
        w.width = 8.0;
    }
    let setup = Setup::plan(loaded).unwrap();
    let settled = |run: &mut Run| {
        while run.physics().time < setup.scenario.settle_time() {
            run.step();
        }
    };
    let mut alone = Run::new(&setup, Default::default()).unwrap();
    settled(&mut alone);
    let mut shared = Run::new(&setup, Default::default()).unwrap();
    settled(&mut shared);
    let shift = Translation3::new(1.0, 0.0, 0.0);
    let pose = shift * shared.physics().body_pose();
    let goals: Vec<f64> = shared.servos().iter().map(|s| s.goal).collect();
    let q = shared.physics().joint_positions();
    let index = shared.physics_mut().add_robot(&setup.robot, &pose, &q, &goals).unwrap();
    assert_eq!(index, 0);
    let mut halfway = Vector3::zeros();
    for k in 0..STEPS {
        alone.step();
        shared.step();
        if k + 1 == STEPS / 2 {
            halfway = shared.physics().pose_of(shared.physics().others[0].body).translation.vector;
        }
    }
    let physics = shared.physics();
    let other = &physics.others[0];
    // The second robot: braced by the same push, where it was put (its fresh contacts
    // settle as they take the load), not creeping after.
    let at = physics.pose_of(other.body).translation.vector;
    let (moved, creep) = ((at - pose.translation.vector).norm(), (at - halfway).norm());
    let weight = setup.robot.total_mass * G;
    let theirs: Vec<Vector3<f64>> = other.feet.iter().map(|f| collider_contact(physics, *f).force()).collect();
    let ours: Vec<Vector3<f64>> = (0..setup.robot.legs.len()).map(|l| foot_contact(physics, l).force()).collect();
    let lift: f64 = theirs.iter().map(|f| f.z).sum();
    assert!(ours.iter().chain(&theirs).all(|f| f.norm() > 1.0), "a foot without force: ours {ours:?}, theirs {theirs:?}");
    let worst = theirs.iter().zip(&ours).map(|(a, b)| (a - b).norm() / b.norm()).fold(0.0, f64::max);
    println!("second robot: settled {:.4} mm, then {:.4} mm in the last {} steps, its feet carry {lift:.2} N of its {weight:.2} N weight, each foot within {:.3} % of the first robot's", moved * 1e3, creep * 1e3, STEPS / 2, worst * 100.0);
    // The first robot, as it was alone.
    let body = (physics.body_pose().translation.vector - alone.physics().body_pose().translation.vector).norm();
    let force = (0..setup.robot.legs.len())
        .map(|l| {
            let (a, b) = (foot_contact(physics, l).force(), foot_contact(alone.physics(), l).force());
            assert!(b.norm() > 1.0, "foot {l} carries nothing alone");
            (a - b).norm() / b.norm()
        })
        .fold(0.0, f64::max);
    println!("first robot against a run alone: body {:.2e} m, feet's forces within {:.2e}", body, force);
    assert!(moved < 1e-3, "the second robot moved {moved} m");
    assert!(creep < 1e-5, "the second robot creeps: {creep} m in {} steps", STEPS / 2);
    assert!((lift - weight).abs() < 0.01 * weight, "the second robot's feet carry {lift} N of {weight} N");
    assert!(worst < 0.02, "a foot of the second robot pushes {:.2} % off the first's", worst * 100.0);
    assert!(body < 1e-9, "the second robot moved the first by {body} m");
    assert!(force < 1e-6, "the second robot changed the first's forces by {:.3e}", force);
}



/// Any robot goes in beside the first (a hexapod of six-joint legs generated here, its
/// own URDF: 36 servos, six feet, falling to the ground 1 m along): built whole, the
/// first robot as it was alone (measured 1.3 nm off after 0.3 s: rapier orders its
/// contacts' sums otherwise with the other robot's on the ground; asserted 1 µm); and
/// positions of the wrong size are an error naming `add_robot` that leaves the world as
/// it was.
#[test]
fn a_generated_robot_goes_in_beside_the_first_and_a_bad_one_leaves_nothing() {
    let dir = common::scratch("shared-world");
    let path = robots::generated::hexapod(&dir, &robots::generated::six_joint_leg(), 0.12, &[0.0, -0.4, 1.0, 0.0, -0.6, 0.0]).unwrap();
    let other = robots::RobotModel::load(&path).unwrap();
    let setup = Setup::load(common::brace()).unwrap();
    let mut alone = Run::new(&setup, Default::default()).unwrap();
    let mut shared = Run::new(&setup, Default::default()).unwrap();
    let bodies = shared.physics().bodies.len();
    let q = vec![0.0; other.joints.len()];
    let pose = nalgebra::Isometry3::translation(1.0, 0.0, 0.4);
    let bad = shared.physics_mut().add_robot(&other, &pose, &q[1..], &q).unwrap_err().to_string();
    assert!(bad.contains("add_robot") && bad.contains("35 positions"), "{bad}");
    assert_eq!(shared.physics().bodies.len(), bodies, "a robot that was not built left bodies");
    shared.physics_mut().add_robot(&other, &pose, &q, &q).unwrap();
    let built = &shared.physics().others[0];
    assert_eq!((built.joints.len(), built.feet.len()), (36, 6));
    assert!(shared.physics().bodies.len() > bodies + 36, "its links are in the world");
    for _ in 0..300 {
        alone.step();
        shared.step();
    }
    let (a, b) = (alone.physics().body_pose().translation.vector, shared.physics().body_pose().translation.vector);
    assert!((a - b).norm() < 1e-6, "the generated robot moved the first by {} m", (a - b).norm());
    std::fs::remove_dir_all(&dir).ok();
}
