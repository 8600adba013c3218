//! The controller in the loop reaches the servos only through the emulated bus.

/// In a braced run, the controller reaches the servos only through packets: what it
/// reads back is the simulation's joint state, and the cycle rate follows the wire.
#[test]
fn the_controller_reads_the_simulated_joints_through_the_bus() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/scenarios/brace.toml");
    let setup = sim::Setup::load(path).unwrap();
    let mut run = sim::Run::new(&setup, Default::default()).unwrap();
    while run.physics().time < 1.0 {
        run.step();
    }
    let tick = 2.0 * std::f64::consts::PI / 4096.0;
    for (j, s) in run.servos().iter().enumerate() {
        let read = run.task().servos().present[j].expect("every joint answers");
        // Read at the last cycle (at most one period ago) and quantised to ticks; the braced joints barely move.
        assert!((read - s.position).abs() <= 0.5 * tick + 1e-4, "{}: read {read}, joint {}", setup.robot.joints[j].name, s.position);
        assert!(s.torque_enabled);
        // The law the packets set up is the robot.toml one: P 850 on two servos, 25 N·m.
        assert!((s.law.stiffness - setup.robot.joints[j].law.stiffness).abs() < 1e-9);
        assert!((s.law.torque_max - 25.0).abs() < 1e-9);
    }
    // Two chains of 18 servos at 1 Mbps, RDT 0: 4.06 ms of wire per cycle (goals, positions)
    // and 0.92 ms for the Torque Enable watch, plus 2 ms of host, on 1 ms physics steps: a
    // cycle every 7 ms, 142.9 Hz (the dissertation: ~150 Hz). The power-up cycle takes 16.8
    // ms, and a cycle counts when its reads reach the controller (~4 ms after it starts):
    // 141 in the first second.
    let m = run.bus_metrics().expect("the bus is in the loop");
    let cycles_expected = 1 + ((1.0 - 0.017 - 0.004) / 0.007f64).floor() as u64 + 1;
    assert!((m.cycles as i64 - cycles_expected as i64).abs() <= 1, "{} cycles, {cycles_expected} expected: {m:?}", m.cycles);
}

/// Goals act when their packets have crossed the wire: the power-up (P gain, Goal PWM,
/// goal, Torque Enable sync writes, then the goal write, 18 servos a bus at 1 Mbps) takes
/// `bytes × 10 µs` on each bus, and the joints' torque comes on in the first physics
/// step after that, not at once.
#[test]
fn goals_and_torque_act_when_their_packets_have_crossed_the_wire() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/scenarios/brace.toml");
    let setup = sim::Setup::load(path).unwrap();
    let mut run = sim::Run::new(&setup, Default::default()).unwrap();
    // Sync write bytes: 14 + (1 + item) per servo; items 2 (P gain), 2 (PWM), 4 (goal), 1
    // (torque), 4 (goal again).
    let n = 18.0;
    let bytes: f64 = [2.0, 2.0, 4.0, 1.0, 4.0].iter().map(|item| 14.0 + n * (1.0 + item)).sum();
    let wire = bytes * 10.0 / 1e6;
    let dt = setup.scenario.physics.dt;
    let first_on = (wire / dt - 1e-9).ceil() as usize; // the step at t = first_on · dt
    for k in 0..=first_on {
        run.step();
        let on = run.servos().iter().filter(|s| s.torque_enabled).count();
        if k < first_on {
            assert_eq!(on, 0, "torque on at step {k} (t = {} ms), before the power-up crossed the wire ({:.2} ms)", k as f64 * dt * 1e3, wire * 1e3);
        } else {
            assert_eq!(on, run.servos().len(), "torque still off at step {k}, after {:.2} ms of wire", wire * 1e3);
        }
    }
}
