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
    // Two chains of 18 servos at 1 Mbps, RDT 0: 4.06 ms of wire per cycle plus 2 ms of host,
    // on 1 ms physics steps: a cycle every 7 ms, 142.9 Hz (the dissertation: ~150 Hz).
    let m = run.bus_metrics().expect("the bus is in the loop");
    let cycles_expected = (1.0f64 / 0.007).ceil() as u64;
    assert!((m.cycles as i64 - cycles_expected as i64).abs() <= 1, "{} cycles", m.cycles);
}
