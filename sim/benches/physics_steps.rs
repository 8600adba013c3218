//! Physics steps per second of the braced SiLVIA, single thread, with the real-time
//! factor at dt = 1 ms. Target (issue 2): at least 10x real time with the no-creep
//! settings (1 substep, contact recycling and friction_in_bias_pass off). Baseline measured in the same run:
//! rapier's default of 4 substeps, so the ratio shows what the settings buy.
//!
//! Also, in the same run: the cost of flexible links (`[physics] link_compliance`, 12
//! flexures more: 30 joint coordinates instead of 18), chimney's own per-step work
//! against rapier's step (issue 19: under 10 %), and how the cost grows with the robot
//! (the shipped robots braced, 12-29 servos, 24-45 coordinates) in each articulation
//! (`[physics] articulation`: one multibody, or one per leg).
//!
//! Run: `cargo bench -p sim --bench physics_steps` (add `-- --steps N` to change the length).

use sim::{Run, Setup};
use std::time::Instant;

struct Measured {
    full_steps_per_s: f64,
    physics_steps_per_s: f64,
}

fn measure(setup: &Setup, steps: usize) -> Measured {
    // Load the stance first: the timed part is the braced hold.
    let mut run = Run::new(setup, Default::default()).unwrap();
    while run.physics().time < setup.scenario.settle_time() {
        run.step();
    }
    // Full loop: servos, physics, sensing and the monitor, as `chimney run` does.
    let t0 = Instant::now();
    for _ in 0..steps {
        run.step();
    }
    let full = steps as f64 / t0.elapsed().as_secs_f64();
    // Physics alone: rapier's step with the servo springs held.
    let t0 = Instant::now();
    for _ in 0..steps {
        run.physics_mut().step(1.0);
    }
    let physics = steps as f64 / t0.elapsed().as_secs_f64();
    assert!(run.monitor().failures.is_empty(), "the braced robot must hold during the bench: {:?}", run.monitor().failures);
    Measured { full_steps_per_s: full, physics_steps_per_s: physics }
}

fn main() {
    let mut steps = 10_000usize;
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--steps") {
        steps = args.get(i + 1).and_then(|s| s.parse().ok()).expect("--steps N");
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/scenarios/brace.toml");
    let setup = Setup::load(path).unwrap();
    let dt = setup.scenario.physics.dt;
    let mut baseline = setup.loaded();
    baseline.scenario.physics.substeps = 4;
    let baseline = Setup::plan(baseline).unwrap();

    let _warm = measure(&setup, steps / 10);
    let ours = measure(&setup, steps);
    let base = measure(&baseline, steps);
    let mut flexible = setup.loaded();
    flexible.scenario.physics.link_compliance = true;
    let flexible = Setup::plan(sim::Loaded::from_scenario(flexible.scenario).unwrap()).unwrap();
    let flex = measure(&flexible, steps);
    println!("braced SiLVIA, dt = {} ms, {} steps, single thread", dt * 1e3, steps);
    println!(
        "  chimney settings ({} substep, friction_in_bias_pass={}): {:8.0} steps/s full loop ({:5.1}x real time), {:8.0} steps/s physics only ({:5.1}x)",
        setup.scenario.physics.substeps,
        setup.scenario.physics.friction_in_bias_pass,
        ours.full_steps_per_s,
        ours.full_steps_per_s * dt,
        ours.physics_steps_per_s,
        ours.physics_steps_per_s * dt
    );
    println!(
        "  baseline (4 substeps):                          {:8.0} steps/s full loop ({:5.1}x real time), {:8.0} steps/s physics only ({:5.1}x)",
        base.full_steps_per_s,
        base.full_steps_per_s * dt,
        base.physics_steps_per_s,
        base.physics_steps_per_s * dt
    );
    println!(
        "  flexible links (12 flexures):                   {:8.0} steps/s full loop ({:5.1}x real time), {:8.0} steps/s physics only ({:5.1}x): {:.2}x the rigid robot's time",
        flex.full_steps_per_s,
        flex.full_steps_per_s * dt,
        flex.physics_steps_per_s,
        flex.physics_steps_per_s * dt,
        ours.full_steps_per_s / flex.full_steps_per_s
    );
    println!("  chimney's own per-step work (servos, sensing, monitor) against physics only: {:.1} % (target < 10 %)", (ours.physics_steps_per_s / ours.full_steps_per_s - 1.0) * 100.0);

    // How the cost grows with the robot, in each articulation (issue 19): the shipped
    // robots braced, each multibody's coordinates listed.
    println!("growth with the robot ({} steps each, physics only):", steps / 2);
    let scenarios = [("SiLVIA", "brace.toml", false), ("SiLVIA, flexible links", "brace.toml", true), ("SCALER walking", "scaler_brace.toml", false), ("SCALER climbing, on holds", "scaler_climb.toml", false)];
    for (name, file, flex) in scenarios {
        let path = format!("{}/../worlds/scenarios/{file}", env!("CARGO_MANIFEST_DIR"));
        let mut row = Vec::new();
        for a in [worlds::Articulation::Robot, worlds::Articulation::Limbs] {
            let mut l = sim::Loaded::load(&path).unwrap();
            l.scenario.physics.link_compliance = flex;
            l.scenario.physics.articulation = a;
            let s = Setup::plan(sim::Loaded::from_scenario(l.scenario).unwrap()).unwrap();
            let coordinates = Run::new(&s, Default::default()).unwrap().physics().coordinates();
            row.push((measure(&s, steps / 2), coordinates));
        }
        let joints = Setup::load(&path).unwrap().robot.joints.len();
        println!(
            "  {name:<26} {joints:2} servos: robot {:7.0} steps/s ({:?} coordinates), limbs {:7.0} steps/s ({:?}): {:.2}x",
            row[0].0.physics_steps_per_s, row[0].1, row[1].0.physics_steps_per_s, row[1].1, row[1].0.physics_steps_per_s / row[0].0.physics_steps_per_s
        );
    }
    println!("  speed-up over baseline: {:.2}x", ours.full_steps_per_s / base.full_steps_per_s);
    println!("  target: >= 10x real time -> {}", if ours.full_steps_per_s * dt >= 10.0 { "met" } else { "NOT met" });
}
