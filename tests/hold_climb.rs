//! SCALER climbing from hold to hold (issue #13 item 4, in progress): the plan of
//! worlds/scenarios/scaler_climb.toml and the first limbs' moves through the buses.
//!
//! The plan: three rounds of 8 cm on the jug ladder (worlds/worlds/hold_ladder.toml),
//! each limb one hold up a round, every foothold on a hold's grasp face, the body kept
//! with the feet (w_goal_body), proven optimal; every critical instant's force plan (25)
//! within each gripper's cautious adhesion and pull. The gait: each gripper releases
//! after its unload and grasps after its place, its finger open in between.
//!
//! The run (measured, seed 0): LF releases f11 at 2.934 s and grasps f12 at 4.694 s, LR
//! releases r11 at 6.234 s and grasps r12 at 7.994 s, each grasp square to its hold
//! (α, β under 0.01 rad). What is left (see the note): the climb fails later,
//! during RF's swing (the three grasps shear off); this test stops at 8.2 s.

mod common;

use planners::control::gait::PhaseKind;
use sim::grasp::GraspEventKind;
use sim::tasks::TaskPlan;
use sim::{Run, Setup};

#[test]
fn scaler_plans_a_climb_from_hold_to_hold_and_its_grippers_let_go_and_grasp_the_next_holds_through_the_bus() {
    let setup = Setup::load(common::root().join("worlds/scenarios/scaler_climb.toml")).unwrap();
    let TaskPlan::Climb(climb) = &setup.task else { panic!("a climb") };
    let plan = &climb.plan;
    assert!(climb.on_holds && plan.solution.gap <= 1e-3, "gap {}", plan.solution.gap);
    assert_eq!(plan.rounds.len(), 4);
    let name = |r: usize| plan.region_names[r].clone();
    for (j, round) in plan.rounds.iter().enumerate() {
        for (c, (&reg, p)) in round.regions.iter().zip(&round.feet).enumerate() {
            let region = &plan.region_data[reg];
            assert!(region.contains(&nalgebra::Point3::from(*p), 1e-6), "round {j}: foot {c} off hold {}", name(reg));
            assert!(setup.world.holds.iter().any(|h| h.name == name(reg)), "{} is not a hold", name(reg));
            if j > 0 {
                // One hold up a round (the ladder's holds are 8 cm apart).
                let before = &plan.rounds[j - 1].feet[c];
                assert!((p[2] - before[2] - 0.08).abs() < 0.01, "round {j} foot {c}: {:.3} m up", p[2] - before[2]);
            }
        }
        assert!(round.rotation.iter().all(|r| r.abs() < 0.01), "round {j} turned {:?}", round.rotation);
    }
    assert!((plan.climb() - 0.24).abs() < 0.005, "climbs {:.4} m", plan.climb());
    // Every instant's forces balance the weight and keep each grasp within its limits.
    let weight = setup.robot.total_mass * setup.scenario.physics.gravity;
    let s_mu = setup.scenario.stance.force_plan.as_ref().unwrap().s_mu;
    assert_eq!(climb.schedule.instants.len(), 24);
    for inst in &climb.schedule.instants {
        let up: f64 = inst.plan.forces.iter().map(|f| f.z).sum();
        assert!((up - weight).abs() < 1e-3 * weight, "{}: {up} N up", inst.label);
        for ((c, f), fg) in inst.posture.contacts.iter().zip(&inst.plan.forces).zip(&inst.plan.grips) {
            assert!(c.adhesion > 25.0 && c.pull_off == 40.0, "{}: a gripper on a hold counts on its grasp", inst.label);
            let pull = -fg.dot(&c.normal);
            let shear = (fg + c.normal * pull).norm();
            assert!(pull <= c.pull_off / s_mu + 1e-6 && shear <= c.adhesion * (1.0 + 1e-6) + 1e-6, "{}: grasp beyond its limits", inst.label);
            let fr = f - fg;
            assert!(fr.dot(&c.normal) >= -1e-6, "{}: the reaction pulls", inst.label);
        }
        assert!(inst.plan.s_tau >= 1.0, "{}: S_τ {}", inst.label, inst.plan.s_tau);
    }
    // The gait: each gripper releases after its unload and grasps after its place, open
    // from the release to the grasp.
    let phases = &climb.schedule.phases;
    for (k, p) in phases.iter().enumerate() {
        match p.kind {
            PhaseKind::Release => assert!(phases[k - 1].kind == PhaseKind::Unload && phases[k + 1].kind == PhaseKind::Lift && p.open[p.leg]),
            PhaseKind::Grasp => assert!(phases[k - 1].kind == PhaseKind::Place && phases[k + 1].kind == PhaseKind::Load && !p.open[p.leg]),
            PhaseKind::Lift | PhaseKind::Swing | PhaseKind::Place => assert!(p.open[p.leg]),
            _ => assert!(!p.open.iter().any(|&o| o), "{:?} with a gripper open", p.kind),
        }
    }
    // The run through the buses, to 8.2 s: LF, then LR, let go and grasp the next hold up.
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 8.2 {
        run.step();
    }
    let events = run.grasping().events.clone();
    let of = |g: &str| events.iter().filter(|e| e.gripper == g).map(|e| e.kind.clone()).collect::<Vec<_>>();
    for (g, from, to) in [("LF", "f11", "f12"), ("LR", "r11", "r12")] {
        let kinds = of(g);
        assert_eq!(kinds.len(), 3, "{g}: {kinds:?}");
        assert!(matches!(&kinds[0], GraspEventKind::Grasped { hold, .. } if hold == from), "{g}: {kinds:?}");
        assert!(matches!(&kinds[1], GraspEventKind::Released { hold } if hold == from), "{g}: {kinds:?}");
        let GraspEventKind::Grasped { hold, state, limit, .. } = &kinds[2] else { panic!("{g}: {kinds:?}") };
        println!("{g}: grasped {hold} at state {state:.4?}, limit {limit:.2} N");
        assert!(hold == to && state[0].abs() < 0.01 && state[1].abs() < 0.01, "{g} grasped {hold} at {state:?}");
    }
    for g in ["RF", "RR"] {
        assert_eq!(of(g).len(), 1, "{g} still holds its first hold: {:?}", of(g));
    }
    let released = events.iter().find(|e| matches!(e.kind, GraspEventKind::Released { .. })).unwrap().time;
    assert!((released - 2.934).abs() < 0.01, "LF released at {released} s");
}
