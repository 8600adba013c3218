//! Walking (section 5.2.4.1, Fig 5.12 top left; issue #17): SiLVIA walks up a flight of
//! stairs standing on the ground (worlds/worlds/stairs.toml), the coupled planner
//! choosing each foot's tread knowing every lift instant's statics, through the bus.

use crate::common;

use sim::physics::Touchable;
use sim::Setup;

/// The decoupled posture planner knows nothing of the statics: on the ground its body
/// runs ahead of the rear feet, and the last lift of RR finds no forces (exit 1, named).
#[test]
fn the_decoupled_planner_walks_the_body_past_its_support_and_names_the_instant() {
    let loaded = sim::Loaded::load(common::root().join("worlds/scenarios/walk_stairs.toml")).unwrap();
    let worlds::Task::Climb(mut task) = loaded.scenario.task.clone() else { panic!("a climb") };
    task.coupled = None;
    let message = crate::coupled::no_force_plan(&loaded, &task);
    assert!(message.contains("round 5") && message.contains("lift RR"), "{message}");
}

#[test]
fn silvia_walks_up_the_stairs_with_the_coupled_planner() {
    let setup = Setup::load(common::root().join("worlds/scenarios/walk_stairs.toml")).unwrap();
    let sim::tasks::TaskPlan::Climb(climb) = &setup.task else { panic!("a climb") };
    let report = climb.coupled.clone().expect("the coupled planner made the postures");
    assert!(report.proven && report.gap <= 0.01, "{report:?}");
    // The front feet go up two treads, the middle ones one, the rear stay on the ground.
    let plan = &climb.plan;
    let names: Vec<&str> = plan.legs.iter().map(|&l| setup.robot.legs[l].name.as_str()).collect();
    let last = plan.rounds.last().unwrap();
    let on: Vec<&str> = last.regions.iter().map(|&r| plan.region_names[r].as_str()).collect();
    for (leg, region) in names.iter().zip(&on) {
        let want = match &leg[1..] {
            "F" => "stairs/1/top",
            "M" => "stairs/0/top",
            _ => "ground",
        };
        assert!(region.starts_with(want), "{leg} ends on {region}, not {want}");
    }
    let r = sim::run(&setup, &sim::RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let c = r.climb.clone().unwrap();
    println!(
        "stairs: {:.3} m across of {:.3}, {:.3} m up of {:.3}, {}/{} rounds; slip {:.2} mm; feet {:.1} mm off; forces median {:.1} % p90 {:.1} %; S_mu {:.2}/{:.2}; {}",
        c.advance,
        c.planned_advance,
        c.height_climbed,
        c.planned_climb,
        c.rounds_done,
        c.rounds_planned,
        c.max_slip * 1e3,
        c.max_placement_error * 1e3,
        c.force_error_median * 100.0,
        c.force_error_p90 * 100.0,
        c.planned_s_mu,
        c.simulated_s_mu,
        report.line()
    );
    assert!(r.outcome.success, "{}", r.outcome.reason);
    assert_eq!(c.rounds_done, 5);
    // Measured: 0.389 m across of 0.388 planned, 0.028 m up of 0.028, slip 2.31 mm, feet
    // 2.2 mm off their footholds, forces 4.4 % / 9.7 %, simulated S_mu 1.51.
    assert!(c.advance >= 0.35 && (c.advance - c.planned_advance).abs() < 0.01, "{:.3} of {:.3}", c.advance, c.planned_advance);
    assert!((c.height_climbed - c.planned_climb).abs() < 0.005 && c.height_climbed > 0.02, "{:.3} of {:.3}", c.height_climbed, c.planned_climb);
    assert!(c.max_slip <= 0.003, "slip {:.2} mm", c.max_slip * 1e3);
    assert!(c.max_placement_error <= 0.004, "{:.1} mm", c.max_placement_error * 1e3);
    assert!(c.force_error_median <= 0.06 && c.force_error_p90 <= 0.13, "{:.3} / {:.3}", c.force_error_median, c.force_error_p90);
    assert!(c.simulated_s_mu >= 1.3, "{}", c.simulated_s_mu);
    // Each foot ends pressed down on its planned tread (a step's top, its normal up) or
    // on the ground, at that tread's height.
    for (c, (leg, region)) in names.iter().zip(&on).enumerate() {
        let foot = r.feet.iter().find(|f| f.leg == *leg).unwrap();
        let fc = &foot.final_contact;
        let (want, z) = match region.strip_prefix("stairs/").and_then(|s| s.split('/').next()).and_then(|k| k.parse::<usize>().ok()) {
            Some(k) => (Some(Touchable::Obstacle(setup.world.obstacles.iter().position(|o| o.name == format!("stairs/{k}")).unwrap())), 0.04 * (k + 1) as f64),
            None => (Some(Touchable::Ground), 0.0),
        };
        assert_eq!(fc.touching, want, "{leg}: on {region}?");
        assert!(fc.normal[2] > 0.999 && fc.normal_force > 5.0, "{leg}: {fc:?} on {region}");
        let tread = plan.region_data[last.regions[c]].offset;
        assert!((tread - z).abs() < 1e-9, "{leg}: {region} at {tread} m");
    }
}
