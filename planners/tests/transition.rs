//! The transition planner (section 5.3) on SiLVIA standing on the ground between walls
//! 1.23 m apart: it chooses the contact sequence, proves it within its gap, and every
//! instant it plans has a force plan (the limbs' compliance, S_mu 1.1, S_tau 1.8).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use planners::contact::{Contact, Posture};
use planners::force::ForceSettings;
use planners::transition::{transition_regions, Lift, TransitionProblem, TransitionSettings};
use robots::RobotModel;

fn silvia() -> RobotModel {
    RobotModel::load(robots::find_robot("silvia", std::path::Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap()).unwrap()
}

fn world(name: &str) -> worlds::World {
    worlds::World::load(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../worlds/worlds").join(name)).unwrap()
}

fn posture(body_z: f64, feet: &[(usize, [f64; 3], [f64; 3])]) -> Posture {
    Posture {
        body: Isometry3::from_parts(Translation3::new(0.0, 0.0, body_z), UnitQuaternion::identity()),
        contacts: feet.iter().map(|(leg, p, n)| Contact { leg: *leg, point: Point3::from(*p), normal: Vector3::from(*n), mu: 1.0, adhesion: 0.0, pull_off: 0.0 }).collect(),
    }
}

/// SiLVIA standing on the ground (body 0.21 m high, feet 0.40 m out) to braced on the
/// walls (body 0.35 m high, feet 0.12 m below it).
fn problem(robot: &RobotModel, w: &worlds::World) -> TransitionProblem {
    let xs = [0.28, 0.0, -0.28, 0.28, 0.0, -0.28];
    let side = |leg: usize| if robot.legs[leg].name.starts_with('L') { 1.0 } else { -1.0 };
    let ground: Vec<_> = (0..6).map(|l| (l, [xs[l], side(l) * 0.40, 0.0], [0.0, 0.0, 1.0])).collect();
    let walls: Vec<_> = (0..6).map(|l| (l, [xs[l], side(l) * 0.615, 0.23], [0.0, -side(l), 0.0])).collect();
    let nominal = (0..6).map(|l| Point3::new(xs[l], side(l) * 0.51, -0.165)).collect();
    TransitionProblem { start: posture(0.21, &ground), goal: posture(0.35, &walls), nominal, regions: transition_regions(w, 0.03), sequence: None, assumed_mu: None }
}

/// The bricks case's settings: the left front and rear legs' workspace reduced.
fn reduced(rounds: usize) -> TransitionSettings {
    TransitionSettings { rounds, leg_workspace: [("LF".to_string(), 0.14), ("LR".to_string(), 0.14)].into_iter().collect(), ..Default::default() }
}

/// The 3-3-3 of Fig 5.15: LF and LR onto the bricks and RM onto the right wall; RF, RR
/// and LM onto the walls; LF, LR, RM to their goals.
fn three_three_three() -> Vec<Vec<Lift>> {
    let l = |leg: usize, s: &str| Lift { leg, surface: Some(s.to_string()) };
    vec![vec![l(0, "brick-front/top"), l(2, "brick-rear/top"), l(4, "right")], vec![l(3, "right"), l(5, "right"), l(1, "left")], vec![l(0, "left"), l(2, "left"), l(4, "right")]]
}

fn force(s_mu: f64) -> ForceSettings {
    ForceSettings { s_mu, ..Default::default() }
}

#[test]
fn walls_tripod_from_the_ground_every_instant_statically_sound() {
    let robot = silvia();
    let w = world("transition_walls.toml");
    let p = problem(&robot, &w);
    let s = TransitionSettings { rounds: 3, ..Default::default() };
    let plan = p.solve(&robot, &s).unwrap();
    println!("{} ({}), {} nodes, gap {:.4}, {:.2} s", plan.sequence(), plan.groups(), plan.solution.nodes, plan.solution.gap, plan.time);
    assert!(plan.solution.proven && plan.solution.gap <= s.gap + 1e-9, "{:?}", plan.solution);
    // The fixed point moves the objective little from the search's.
    assert!((plan.objective - plan.solution.objective).abs() < 0.02 * plan.objective, "{} vs {}", plan.objective, plan.solution.objective);
    // Every leg goes from the ground to its wall in one swing, at most three at a time
    // (a tripod), never fewer than three feet down.
    for f in 0..6 {
        assert_eq!((1..=3).filter(|&i| plan.rounds[i].lifted[f]).count(), 1, "{}: {}", plan.leg_names[f], plan.groups());
    }
    for i in 1..=3 {
        let lifted = plan.lifted(i).len();
        assert!(lifted <= 3, "round {i}: {}", plan.groups());
        // The lift instant's forces: none on a lifted foot (5.17), the weight carried,
        // every foot down pushing at least 10 N inside its cone of mu/S_mu.
        let r = &plan.rounds[i];
        let mut total = Vector3::zeros();
        for f in 0..6 {
            let force = Vector3::from(r.forces[f]);
            total += force;
            if r.lifted[f] {
                assert!(force.norm() < 1e-6, "round {i} {}: {force:?}", plan.leg_names[f]);
            } else {
                let n = plan.region_data[plan.rounds[i - 1].regions[f]].normal;
                let fn_ = force.dot(&n);
                assert!(fn_ >= 10.0 - 1e-6, "round {i} {}: normal {fn_}", plan.leg_names[f]);
                assert!((force - n * fn_).norm() <= fn_ / 1.1 + 1e-6);
            }
            assert!(r.complementarity[f].abs() < 1e-6, "round {i}: {:?}", r.complementarity);
        }
        assert!((total - Vector3::new(0.0, 0.0, robot.total_mass * 9.81)).norm() < 1e-4, "{total:?}");
    }
    assert!(plan.moment_residual < 0.05, "moments left unbalanced: {} N·m", plan.moment_residual);
    // The force planner (compliance, torque limits) agrees at every instant.
    let plans = plan.check_forces(&robot, &force(1.1), 1.8, None).unwrap();
    assert_eq!(plans.len(), 6);
    // Two rounds cannot do it: the swing from the ground to the wall's goal needs the body
    // raised first.
    let e = p.solve(&robot, &TransitionSettings { rounds: 2, ..Default::default() }).unwrap_err().to_string();
    assert!(e.contains("no 2-round transition"), "{e}");
}

#[test]
fn bricks_three_three_three_asks_the_bricks_for_more_friction_than_they_have() {
    let robot = silvia();
    let w = world("transition_bricks.toml");
    let mut p = problem(&robot, &w);
    p.sequence = Some(three_three_three());
    // As the sequence was given on hardware: with the walls' friction assumed everywhere.
    // At mu 1.0 and S_mu 1.1 even that has no statics (RM alone on its wall against the
    // bricks), so the hand plan assumes mu 1.2.
    p.assumed_mu = Some(1.0);
    assert!(p.solve(&robot, &reduced(3)).is_err());
    p.assumed_mu = Some(1.2);
    let plan = p.solve(&robot, &reduced(3)).unwrap();
    assert_eq!(plan.sequence(), "3-3-3");
    assert_eq!(plan.groups(), "LF LR RM | RF LM RR | LF LR RM".replace("RF LM RR", "LM RF RR"));
    // Round 2's lift: LF and LR on the bricks, RM on the right wall carry the robot.
    let r = &plan.rounds[2];
    for f in [0, 2] {
        assert!(plan.region_name(1, f).starts_with("brick"), "{}", plan.region_name(1, f));
        let force = Vector3::from(r.forces[f]);
        let use_ = force.xy().norm() / force.z;
        // The bricks would need mu >= 0.7; theirs is 0.3.
        assert!(use_ > 0.7, "{}: shear/normal {use_}", plan.leg_names[f]);
    }
    // With the bricks' own mu the force planner finds no plan for that instant.
    let e = plan.check_forces(&robot, &force(1.1), 1.8, None).unwrap_err().to_string();
    assert!(e.contains("round 2") && e.contains("lift LM RF RR"), "{e}");
}

#[test]
fn bad_problems_are_named() {
    let robot = silvia();
    let w = world("transition_bricks.toml");
    let mut p = problem(&robot, &w);
    let e = p.solve(&robot, &TransitionSettings { rounds: 0, ..Default::default() }).unwrap_err().to_string();
    assert!(e.contains("rounds must be at least 1"), "{e}");
    // A hand sequence landing a leg on no surface.
    p.sequence = Some(vec![vec![Lift { leg: 0, surface: Some("ceiling".into()) }], vec![], vec![]]);
    let e = p.solve(&robot, &reduced(3)).unwrap_err().to_string();
    assert!(e.contains("`ceiling`") && e.contains("LF"), "{e}");
    // A goal beyond the legs' reach.
    p.sequence = None;
    p.goal.body.translation.z += 0.2;
    let e = p.solve(&robot, &reduced(3)).unwrap_err().to_string();
    assert!(e.contains("unreachable"), "{e}");
}

#[test]
fn the_program_exports_as_mps_with_its_contact_binaries() {
    let robot = silvia();
    let p = problem(&robot, &world("transition_walls.toml"));
    let prog = p.program(&robot, &TransitionSettings::default()).unwrap();
    let mps = planners::mip::to_mps(&prog, "transition");
    // The columns between the MPS integer markers.
    let mut integer = std::collections::BTreeSet::new();
    let mut inside = false;
    for line in mps.lines().skip_while(|l| !l.starts_with("COLUMNS")).skip(1).take_while(|l| l.starts_with(' ')) {
        if line.contains("'MARKER'") {
            inside = line.contains("INTORG");
        } else if inside {
            integer.insert(line.split_whitespace().next().unwrap().to_string());
        }
    }
    // One contact binary per leg and round, each an integer column, branched on first.
    for i in 1..=3 {
        for f in 0..6 {
            let j = prog.names.iter().position(|n| n == &format!("lift{i}_{f}")).unwrap_or_else(|| panic!("lift{i}_{f}"));
            assert!(prog.binary[j] && integer.contains(&format!("x{j}")), "lift{i}_{f}");
            assert!(prog.branch_first.contains(&j));
        }
    }
    assert_eq!(prog.branch_first.len(), 18);
    assert_eq!(integer.len(), prog.binaries());
}

/// The sequences the text names are all reachable: an amble (2-2-2) between the walls,
/// and the 3-1-2-2 of Fig 5.15 past the bricks, each given by hand, hold on the surfaces'
/// own friction.
#[test]
fn amble_and_three_one_two_two_are_reachable() {
    let robot = silvia();
    let lift = |leg: usize| Lift { leg, surface: None };
    let group = |legs: &[usize]| legs.iter().map(|&l| lift(l)).collect::<Vec<_>>();
    // LF 0, LM 1, LR 2, RF 3, RM 4, RR 5.
    let mut walls = problem(&robot, &world("transition_walls.toml"));
    walls.sequence = Some(vec![vec![], group(&[0, 5]), group(&[1, 4]), group(&[2, 3])]);
    let plan = walls.solve(&robot, &TransitionSettings { rounds: 4, ..Default::default() }).unwrap();
    assert_eq!(plan.sequence(), "0-2-2-2");
    plan.check_forces(&robot, &force(1.1), 1.8, None).unwrap();
    let mut bricks = problem(&robot, &world("transition_bricks.toml"));
    // The text's 3-1-2-2 as it describes it: LF, LR onto the bricks and RM onto its wall;
    // LM; RF, RR; "finally LF, LR and RM again" to the wall posture. RM moves in the last
    // round too (from the ground RM cannot reach its goal on the wall in one round here:
    // with its last round only LF and LR, there is no plan), so counted by legs it is 3-1-2-3.
    bricks.sequence = Some(vec![group(&[0, 2, 4]), group(&[1]), group(&[3, 5]), group(&[0, 2])]);
    assert!(bricks.solve(&robot, &reduced(4)).is_err());
    bricks.sequence = Some(vec![group(&[0, 2, 4]), group(&[1]), group(&[3, 5]), group(&[0, 2, 4])]);
    let plan = bricks.solve(&robot, &reduced(4)).unwrap();
    assert_eq!(plan.sequence(), "3-1-2-3");
    assert_eq!(plan.groups(), "LF LR RM | LM | RF RR | LF LR RM");
    plan.check_forces(&robot, &force(1.1), 1.8, None).unwrap();
}
