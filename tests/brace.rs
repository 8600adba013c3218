//! Braced SiLVIA between parallel walls: it holds at μ = 1.0, slides at μ = 0.2 as
//! Coulomb friction predicts, its forces balance its weight, and runs are deterministic.

mod common;

use sim::{run, Loaded, Run, RunOptions, Setup};

const G: f64 = 9.81;

#[test]
fn braced_silvia_holds_for_10_s_without_creep() {
    let setup = Setup::load(common::brace()).unwrap();
    assert_eq!(setup.world.walls.iter().map(|w| w.mu).collect::<Vec<_>>(), vec![1.0, 1.0]);
    let r = run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    let creep = r.creep_speed.unwrap();
    println!("creep {:.5} mm/s over {:.1} s; outcome {}", creep * 1e3, r.sim_time, r.outcome.reason);
    assert!((r.sim_time - 10.0).abs() < 1e-6);
    // 0.01 mm/s: tight enough to catch the 0.07-0.09 mm/s creep that friction in the
    // bias pass gave (README), measured 0.0002 mm/s.
    assert!(creep < 1e-5, "body creeps at {:.4} mm/s", creep * 1e3);
    assert!(r.outcome.success, "{}", r.outcome.reason);
    for f in &r.feet {
        assert!(f.final_contact.normal_force > 5.0, "foot {} barely touches", f.leg);
        assert!(f.max_slip < 0.002, "foot {} slid {} m", f.leg, f.max_slip);
    }
}

#[test]
fn foot_forces_balance_the_weight() {
    let setup = Setup::load(common::brace()).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 2.0 {
        run.step();
    }
    let feet = run.feet();
    let f: nalgebra::Vector3<f64> = feet.iter().map(|(c, _)| c.force()).sum();
    let weight = setup.robot.total_mass * G;
    println!("sum of foot forces {f:.3} N, weight {weight:.3} N");
    assert!((f.z - weight).abs() / weight < 0.01, "vertical {:.3} vs weight {weight:.3}", f.z);
    assert!(f.x.abs() < 0.01 * weight && f.y.abs() < 0.01 * weight, "horizontal forces do not cancel: {f}");
}

#[test]
fn at_mu_0_2_it_slides_down_as_coulomb_predicts() {
    let mut setup = Loaded::load(common::brace()).unwrap();
    for w in &mut setup.world.walls {
        w.mu = 0.2;
    }
    setup.scenario.stance.body_position[2] = 2.0;
    setup.scenario.success.min_body_height = 0.3;
    let mass = setup.robot.total_mass;
    let setup = Setup::plan(setup).unwrap();
    let mut run = Run::new(&setup, Default::default()).unwrap();
    let settle = setup.scenario.settle_time() + 0.05;
    let (mut ts, mut zs, mut fn_sum) = (Vec::new(), Vec::new(), Vec::new());
    while run.physics().time < settle + 0.4 && !run.monitor().must_stop() {
        run.step();
        let t = run.physics().time;
        if t >= settle {
            ts.push(t - settle);
            zs.push(run.physics().body_pose().translation.z);
            fn_sum.push(run.feet().iter().map(|(c, _)| c.normal_force).sum::<f64>());
        }
    }
    assert!(ts.len() > 300, "the slide ended early: {}", run.monitor().failures.first().map_or("", |f| &f.detail));
    // Least-squares fit z = z0 + v0 t + a t²/2.
    let a = fit_acceleration(&ts, &zs);
    let normal = fn_sum.iter().sum::<f64>() / fn_sum.len() as f64;
    let predicted = -(G - 0.2 * normal / mass);
    println!("acceleration {a:.4} m/s², Coulomb prediction {predicted:.4} m/s² (ΣFn = {normal:.1} N)");
    assert!(predicted < -1.0, "μ = 0.2 should not hold the robot");
    assert!(((a - predicted) / predicted).abs() < 0.05, "{a} vs {predicted}");
}

fn fit_acceleration(t: &[f64], z: &[f64]) -> f64 {
    let mut m = nalgebra::Matrix3::zeros();
    let mut b = nalgebra::Vector3::zeros();
    for (&t, &z) in t.iter().zip(z) {
        let row = nalgebra::Vector3::new(1.0, t, 0.5 * t * t);
        m += row * row.transpose();
        b += row * z;
    }
    (m.try_inverse().unwrap() * b)[2]
}

#[test]
fn same_scenario_and_seed_give_identical_results() {
    let mut loaded = Loaded::load(common::brace()).unwrap();
    loaded.scenario.stance.jitter = 0.002;
    loaded.scenario.seed = 7;
    let opts = RunOptions { duration: Some(1.5), ..Default::default() };
    let setup = Setup::plan(loaded.clone()).unwrap();
    let a = serde_json::to_string(&run(&setup, &opts).unwrap()).unwrap();
    let b = serde_json::to_string(&run(&setup, &opts).unwrap()).unwrap();
    assert_eq!(a, b);
    // The seed matters: another seed moves the start.
    loaded.scenario.seed = 8;
    let c = serde_json::to_string(&run(&Setup::plan(loaded).unwrap(), &opts).unwrap()).unwrap();
    assert_ne!(a, c);
}
