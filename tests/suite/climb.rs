//! Regression tests on climbing (section 5.1.5): SiLVIA climbs each shipped scenario in
//! the simulator, through the Dynamixel bus, following its posture and force plans.
//! Each asserts the goal is reached, no fall, no foot slides more than 1 mm while it
//! holds, peak joint torque within the limit, and simulated foot forces within a stated
//! tolerance of the planned ones at the critical instants.

use crate::common;

use sim::{run, Loaded, RunOptions, Setup};

/// Median relative error of simulated against planned foot forces, over every measured
/// critical instant, at most this (measured with the gear play: 1.2-2.5 %; 1.3-2.2 %
/// without).
const FORCE_MEDIAN: f64 = 0.05;
/// 90th percentile (measured: 3.5-6.3 %; 3.0-4.7 % without play).
const FORCE_P90: f64 = 0.10;
/// Slip of any foot while it holds, m (measured: 0.53-0.64 mm).
const MAX_SLIP: f64 = 0.001;

fn climb(scenario: &str) -> sim::tasks::climb::ClimbMetrics {
    let setup = Setup::load(common::root().join("worlds/scenarios").join(scenario)).unwrap();
    let r = run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let c = r.climb.clone().expect("a climb reports its metrics");
    println!(
        "{scenario}: climbed {:.3} m (plan {:.3}) in {} rounds, {:.1} s simulated; slip {:.2} mm; peak torque {:.0} %; S_tau {:.2}/{:.2} S_mu {:.2}/{:.2} (plan/sim); forces median {:.1} % p90 {:.1} %; yaw {:.1}°; posture plan {} nodes gap {:.2e} {:.3} s",
        c.height_climbed, c.planned_climb, c.rounds_done, r.sim_time, c.max_slip * 1e3, c.peak_torque_ratio * 100.0,
        c.planned_s_tau, c.simulated_s_tau, c.planned_s_mu, c.simulated_s_mu, c.force_error_median * 100.0, c.force_error_p90 * 100.0,
        c.max_yaw_deg, c.posture_solution.nodes, c.posture_solution.gap, c.posture_solution.time
    );
    assert!(r.outcome.success, "{scenario}: {}", r.outcome.reason);
    assert!(c.height_climbed >= 0.5, "{scenario}: climbed {:.3} m", c.height_climbed);
    assert_eq!(c.rounds_done, c.rounds_planned);
    assert!(r.min_body_height >= r.body_start[2] - 0.01, "{scenario}: the body sank to {:.3} m", r.min_body_height);
    assert!(c.max_slip <= MAX_SLIP, "{scenario}: a foot slid {:.2} mm", c.max_slip * 1e3);
    assert!(c.peak_torque_ratio <= 1.0, "{scenario}: peak torque {:.0} % of the limit", c.peak_torque_ratio * 100.0);
    assert!(c.force_error_median <= FORCE_MEDIAN && c.force_error_p90 <= FORCE_P90, "{scenario}: forces {:.1} % / {:.1} % off the plan", c.force_error_median * 100.0, c.force_error_p90 * 100.0);
    // Every critical instant was measured: 12 per round.
    assert_eq!(c.instants.len(), 12 * c.rounds_planned);
    // The planned friction safety factor (1.8) holds in the simulation within 10 %.
    assert!(c.simulated_s_mu > 0.9 * c.planned_s_mu, "{scenario}: simulated S_mu {:.2}", c.simulated_s_mu);
    // The body ends where the plan puts it, within 3 cm.
    assert!((c.height_climbed - c.planned_climb).abs() < 0.03, "{scenario}: climbed {:.3} m, planned {:.3} m", c.height_climbed, c.planned_climb);
    c
}

#[test]
fn climbs_between_parallel_walls() {
    let c = climb("climb_parallel.toml");
    assert!(c.regions_used.iter().all(|r| r.len() == 1));
}

#[test]
fn climbs_over_a_step_on_both_walls() {
    let c = climb("climb_step.toml");
    // Every foot went onto the step's front face and beyond it.
    for r in &c.regions_used {
        assert_eq!(r.len(), 3, "{r:?}");
        assert!(r[1].contains("step"), "{r:?}");
    }
}

#[test]
fn climbs_past_an_obstacle_turning_its_body() {
    let c = climb("climb_obstacle.toml");
    assert!(c.posture_solution.proven, "the executed plan is proven optimal");
    assert!(c.max_yaw_deg > 3.0, "the body turned only {:.1}°", c.max_yaw_deg);
    assert!(c.regions_used.iter().all(|r| r.len() == 3), "{:?}", c.regions_used);
}

#[test]
fn climbs_between_walls_at_20_degrees() {
    let setup = Loaded::load(common::root().join("worlds/scenarios/climb_angled.toml")).unwrap();
    assert!((setup.world.chimney.as_ref().unwrap().alpha_deg - 20.0).abs() < 1e-12);
    climb("climb_angled.toml");
}

#[test]
fn a_climb_is_deterministic() {
    let setup = Setup::load(common::root().join("worlds/scenarios/climb_parallel.toml")).unwrap();
    let options = RunOptions { trace_rate: 0.0, duration: Some(8.0), ..Default::default() };
    let a = run(&setup, &options).unwrap();
    let b = run(&setup, &options).unwrap();
    // (The solvers' wall times are not in the serialized result.)
    assert_eq!(serde_json::to_string(&a).unwrap(), serde_json::to_string(&b).unwrap());
    assert!(!a.climb.unwrap().instants.is_empty());
}

#[test]
fn a_bad_climb_task_names_its_field() {
    let dir = common::scratch("bad-climb");
    let text = std::fs::read_to_string(common::root().join("worlds/scenarios/climb_parallel.toml")).unwrap();
    for (from, to, field) in [
        ("rounds = 6", "rounds = 6\nrounds_per_day = 3", "task.posture"),
        ("min_climb = 0.5", "min_climb = 0.5\norder = [\"LF\", \"XX\"]", "task.order"),
        ("rounds = 6", "rounds = 0", "task.posture.rounds"),
    ] {
        let p = dir.join("bad.toml");
        std::fs::write(&p, text.replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", common::root().display())).replace(from, to)).unwrap();
        let e = Setup::load(&p).and_then(|s| sim::run::Run::new(&s, Default::default()).map(|_| ())).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains(field), "{field}: {e}");
    }
}
