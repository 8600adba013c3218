//! The ground-to-wall transition (section 5.3): SiLVIA stands on the ground between the
//! walls, the transition planner chooses its contact sequence, the gait executes it
//! through the bus, and the climb takes over from its final posture. The bricks case of
//! Fig 5.15: the 3-3-3 given by hand slips on the bricks as it did on hardware; the
//! planner's own sequence with one more round holds.

use crate::common;

use sim::metrics::FailureKind;
use sim::{run, RunOptions, Setup};
use std::process::Command;

fn run_scenario(name: &str) -> sim::RunResult {
    let setup = Setup::load(common::root().join("worlds/scenarios").join(name)).unwrap();
    run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap()
}

/// Shear over normal force of a measured foot.
fn friction_use(f: &[f64; 3], n: [f64; 3]) -> f64 {
    let fv = nalgebra::Vector3::from(*f);
    let n = nalgebra::Vector3::from(n);
    let fn_ = fv.dot(&n);
    (fv - n * fn_).norm() / fn_.max(1e-9)
}

#[test]
fn silvia_goes_from_the_ground_into_the_chimney_and_climbs_half_a_metre() {
    let r = run_scenario("transition_walls.toml");
    let c = r.climb.clone().unwrap();
    let t = c.transition.clone().expect("a transition came first");
    println!(
        "transition {} ({}), {} nodes; climbed {:.3} m in {}/{} rounds; slip {:.2} mm; forces median {:.1} % p90 {:.1} %; peak torque {:.0} %",
        t.sequence,
        t.groups,
        t.solution.nodes,
        c.height_climbed,
        c.rounds_done,
        c.rounds_planned,
        c.max_slip * 1e3,
        c.force_error_median * 100.0,
        c.force_error_p90 * 100.0,
        c.peak_torque_ratio * 100.0
    );
    assert!(r.outcome.success, "{}", r.outcome.reason);
    // A tripod: every leg from the ground to its wall in one swing, three at a time.
    assert_eq!(t.rounds.len() - 1, 3);
    for f in 0..6 {
        assert_eq!(t.rounds.iter().filter(|r| r.lifted[f]).count(), 1, "{}", t.groups);
    }
    assert!(t.rounds.iter().all(|r| r.lifted.iter().filter(|l| **l).count() <= 3), "{}", t.groups);
    assert!(t.moment_residual < 0.05);
    // From 0.21 m on the ground: 0.14 m of transition, then at least 0.5 m up the walls
    // (measured 0.724 m).
    assert!(c.height_climbed >= 0.64, "climbed {:.3} m", c.height_climbed);
    assert_eq!(c.rounds_done, c.rounds_planned);
    assert_eq!(c.rounds_planned, 3 + 6);
    // The feet held (measured 0.83 mm) and the forces followed the plans (measured 1.6 %
    // median, 6.5 % at the 90th percentile), the transition's instants among them.
    assert!(c.max_slip <= 0.0015, "slip {:.2} mm", c.max_slip * 1e3);
    assert!(c.force_error_median <= 0.05 && c.force_error_p90 <= 0.12, "{:.3} / {:.3}", c.force_error_median, c.force_error_p90);
    let lifts: Vec<_> = c.instants.iter().filter(|i| i.round <= 3 && i.label.starts_with("lift")).collect();
    assert_eq!(lifts.len(), 2, "the two rounds that lift");
    for i in lifts {
        // Three feet carry the robot on the ground: within 15 % of their plan each
        // (measured: 3.6, 3.9 and 11.3 % at the second round's, 9.7, 6.5 and 6.2 % at the third's).
        assert_eq!(i.legs.len(), 3, "{}", i.label);
        assert!(i.errors.iter().all(|e| *e < 0.15), "{}: {:?}", i.label, i.errors);
    }
}

#[test]
fn bricks_three_three_three_slips_on_the_bricks_as_on_hardware() {
    let r = run_scenario("transition_bricks_333.toml");
    let c = r.climb.clone().unwrap();
    let t = c.transition.clone().unwrap();
    println!("{} ({}): {}", t.sequence, t.groups, r.outcome.reason);
    for i in c.instants.iter().filter(|i| i.round <= 3) {
        println!("  {} at {:.2} s: legs {:?}, errors {:?}", i.label, i.time, i.legs, i.errors.iter().map(|e| (e * 100.0).round()).collect::<Vec<_>>());
    }
    assert_eq!(t.sequence, "3-3-3");
    assert!(t.given);
    assert!(!r.outcome.success);
    // The first failure: a foot on a brick slides.
    let first = &r.outcome.failures[0];
    assert_eq!(first.kind, FailureKind::Slip, "{}", r.outcome.reason);
    assert!(first.detail.starts_with("foot LF") || first.detail.starts_with("foot LR"), "{}", first.detail);
    // Round 2's lift (two bricks and the right wall carry the robot) had no force plan on
    // the bricks' own friction: the hand plan assumed the walls', and asked the bricks
    // for shear of 0.8 of their load where they hold 0.3.
    let lift2 = c.instants.iter().find(|i| i.round == 2 && i.label.starts_with("lift")).unwrap();
    assert!(lift2.label.contains("assumed"), "{}", lift2.label);
    for (k, leg) in lift2.legs.iter().enumerate() {
        if leg == "LF" || leg == "LR" {
            let planned = friction_use(&lift2.planned[k], [0.0, 0.0, 1.0]);
            assert!(planned > 0.7, "{leg}: planned shear/normal {planned:.2}");
        }
    }
    // Both brick feet slid far (measured 108 and 105 mm): the robot slid off them.
    for f in r.feet.iter().filter(|f| f.leg == "LF" || f.leg == "LR") {
        assert!(f.max_slip > 0.05, "{}: {:.1} mm", f.leg, f.max_slip * 1e3);
    }
}

#[test]
fn bricks_the_planners_own_four_rounds_reach_the_walls() {
    let r = run_scenario("transition_bricks.toml");
    let c = r.climb.clone().unwrap();
    let t = c.transition.clone().unwrap();
    println!("{} ({}), {} nodes, gap {:.4}; slip {:.2} mm; {}", t.sequence, t.groups, t.solution.nodes, t.solution.gap, c.max_slip * 1e3, r.outcome.reason);
    assert!(r.outcome.success, "{}", r.outcome.reason);
    assert_eq!(t.rounds.len() - 1, 4);
    assert_ne!(t.sequence, "3-3-3");
    assert!(!t.given);
    assert_eq!(c.rounds_done, c.rounds_planned);
    // No foot slid (measured 1.5 mm at most) and the body reached the wall posture.
    assert!(c.max_slip <= 0.003, "slip {:.2} mm", c.max_slip * 1e3);
    assert!(c.height_climbed >= 0.13, "{:.3} m", c.height_climbed);
    // Every lift instant's feet held within their friction in the simulation.
    for i in c.instants.iter().filter(|i| i.round <= 4 && i.label.starts_with("lift")) {
        assert!(i.simulated_s_mu >= 1.0, "{}: simulated S_mu {:.2}", i.label, i.simulated_s_mu);
    }
}

#[test]
fn bad_transitions_exit_2_naming_the_field() {
    let dir = common::scratch("transition-bad");
    let text = std::fs::read_to_string(common::root().join("worlds/scenarios/transition_bricks_333.toml")).unwrap();
    let world = common::root().join("worlds/worlds/transition_bricks.toml");
    let text = text.replace("world = \"../worlds/transition_bricks.toml\"", &format!("world = \"{}\"", world.display()));
    let cases = [
        (text.replace("rounds = 3\nleg_workspace", "rounds = 0\nleg_workspace"), "task.transition.plan.rounds"),
        // Goals the robot cannot reach: a foothold 0.6 m below the body, the body 0.64 m
        // above its start in three rounds of 0.12 m.
        (text.replacen("LF = { wall = \"left\", x = 0.28, z = -0.12 }, LM", "LF = { wall = \"left\", x = 0.28, z = -0.6 }, LM", 1), "task.transition.goal.feet.LF"),
        (text.replace("body_position = [0.0, 0.0, 0.35]", "body_position = [0.0, 0.0, 0.85]"), "the goal is unreachable"),
        // A leg landing on no surface, a leg the robot does not have.
        (text.replace("\"LF:brick-front/top\"", "\"LF:ceiling\""), "task.transition"),
        (text.replace("\"LF:brick-front/top\"", "\"XX:left\""), "task.transition.sequence"),
        // A goal foothold on a wall the world does not have.
        (text.replacen("LF = { wall = \"left\", x = 0.28, z = -0.12 }, LM", "LF = { wall = \"north\", x = 0.28, z = -0.12 }, LM", 1), "task.transition.goal.feet.LF.wall"),
        (text.replace("assumed_mu = 1.2", "assumed_mu = -1.0"), "task.transition.assumed_mu"),
    ];
    for (k, (scenario, field)) in cases.into_iter().enumerate() {
        assert_ne!(scenario, text, "case {k} changed nothing");
        let path = dir.join(format!("t{k}.toml"));
        std::fs::write(&path, scenario).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_chimney")).args(["plan", path.to_str().unwrap()]).output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {k} ({field}): {e}");
        assert!(e.contains(field) && e.contains(&format!("t{k}.toml")), "case {k}: `{field}` not named: {e}");
        assert!(!e.contains("panicked"), "{e}");
    }
}

/// The recording shows the contact sequence as a timeline (each foot's surface, −1 while
/// it swings), the complementarity residuals and one event a round.
#[test]
fn the_recording_holds_the_contact_sequence() {
    let setup = Setup::load(common::root().join("worlds/scenarios/transition_bricks_333.toml")).unwrap();
    let rrd = common::scratch("transition-rerun").join("t.rrd");
    let opts = RunOptions { duration: Some(3.0), trace_rate: 0.0, rerun: Some((rrd.to_str().unwrap().to_owned(), 20.0)), ..Default::default() };
    run(&setup, &opts).unwrap();
    let v = common::read_rrd(&rrd);
    let rows = |e: &str| v["rows"][e].as_u64().unwrap_or(0);
    assert!(v["static"].as_array().unwrap().iter().any(|s| s == "/plan/transition_footholds"));
    // 3-3-3: LF lifts in rounds 1 and 3 (its start, then a swing and a landing each),
    // LM once; a residual and an event per round.
    assert_eq!(rows("/plots/contact/LF"), 1 + 2 * 2, "{}", v["rows"]);
    assert_eq!(rows("/plots/contact/LM"), 1 + 2);
    assert_eq!(rows("/plots/complementarity"), 3);
    assert_eq!(rows("/events/transition"), 3);
}

/// The sequence that succeeded on hardware, by hand (the text's 3-1-2-2, 3-1-2-3 by
/// legs): with LM on its wall before RF and RR lift, the walls brace the robot and the
/// bricks are asked for little shear; it holds on their own friction, where the 3-3-3
/// did not.
#[test]
fn bricks_three_one_two_two_holds_as_on_hardware() {
    let r = run_scenario("transition_bricks_3122.toml");
    let c = r.climb.clone().unwrap();
    let t = c.transition.clone().unwrap();
    println!("{} ({}): slip {:.2} mm; {}", t.sequence, t.groups, c.max_slip * 1e3, r.outcome.reason);
    assert!(r.outcome.success, "{}", r.outcome.reason);
    assert_eq!(t.groups, "LF LR RM | LM | RF RR | LF LR RM");
    assert_eq!(c.rounds_done, c.rounds_planned);
    // The brick feet held (measured 2.99 and 2.82 mm, mostly as they landed).
    for f in r.feet.iter().filter(|f| f.leg == "LF" || f.leg == "LR") {
        assert!(f.max_slip < 0.0035, "{}: {:.2} mm", f.leg, f.max_slip * 1e3);
    }
    // While they carried the robot in rounds 2 and 3 their shear stayed under their mu
    // of 0.3 (measured at most 0.20; the 3-3-3's round 2 measured 0.92 as they slid).
    for i in c.instants.iter().filter(|i| (2..=3).contains(&i.round)) {
        for (k, leg) in i.legs.iter().enumerate() {
            if leg == "LF" || leg == "LR" {
                let u = friction_use(&i.simulated[k], [0.0, 0.0, 1.0]);
                assert!(u < 0.25, "{} {leg}: shear/normal {u:.2}", i.label);
            }
        }
    }
}
