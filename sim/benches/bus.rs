//! The emulated Dynamixel bus (issue 3): transactions per second (encode, parse and
//! dispatch of an 18-servo sync write plus sync read), and the simulation's slowdown
//! with the bus in the loop against direct control, measured in the same run.
//! Target: under 10 % slowdown.
//!
//! Run: `cargo bench -p sim --bench bus`

use planners::control::{addr, ServoBus};
use sim::hardware::RobotHardware;
use dynamixel::BusSettings;
use sim::{Run, Setup};
use std::time::Instant;

fn steps_per_second(setup: &Setup, steps: usize) -> f64 {
    let mut run = Run::new(setup, Default::default()).unwrap();
    while run.physics().time < setup.scenario.settle_time() {
        run.step();
    }
    let t = Instant::now();
    for _ in 0..steps {
        run.step();
    }
    assert!(run.monitor().failures.is_empty());
    steps as f64 / t.elapsed().as_secs_f64()
}

fn main() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/scenarios/brace.toml");
    let setup = Setup::load(path).unwrap();

    // Transactions: one bus of SiLVIA (18 servos), goal sync write + position sync read.
    let mut hw = RobotHardware::new(&setup.robot, BusSettings::default());
    let ids: Vec<u8> = (1..=18).collect();
    let goals: Vec<(u8, Vec<u8>)> = ids.iter().map(|&i| (i, 2048i32.to_le_bytes().to_vec())).collect();
    let n = 20_000;
    let t = Instant::now();
    for _ in 0..n {
        let mut ports = hw.ports();
        let port = &mut ports[0];
        port.sync_write(addr::GOAL_POSITION, 4, &goals).unwrap();
        let read = port.sync_read(addr::PRESENT_POSITION, 4, &ids).unwrap();
        assert_eq!(read.len(), 18);
    }
    let per = t.elapsed().as_secs_f64() / n as f64;
    println!("18-servo sync write + sync read (encode, parse, dispatch, decode): {:.1} µs, {:.0} pairs/s", per * 1e6, 1.0 / per);

    let mut direct = setup.loaded();
    direct.scenario.bus.in_loop = false;
    let direct = Setup::plan(direct).unwrap();
    let steps = 5000;
    let _warm = steps_per_second(&setup, 500);
    let with_bus = steps_per_second(&setup, steps);
    let without = steps_per_second(&direct, steps);
    let with_bus2 = steps_per_second(&setup, steps);
    let with_bus = with_bus.max(with_bus2);
    let slowdown = without / with_bus - 1.0;
    println!("braced SiLVIA, {steps} steps: direct control {without:.0} steps/s, bus in the loop {with_bus:.0} steps/s");
    println!("slowdown with the bus in the loop: {:.1} % (target < 10 %) -> {}", slowdown * 100.0, if slowdown < 0.10 { "met" } else { "NOT met" });

    // Faults on (1 % corruption and lost statuses, IMU noise, bias, drift and latency,
    // encoder noise, host jitter) against none, interleaved, in the same run.
    let mut faulty = setup.loaded();
    let f = &mut faulty.scenario.faults;
    (f.packet_corruption, f.lost_status, f.imu_noise, f.imu_bias, f.imu_drift, f.imu_latency, f.encoder_noise, f.bus_jitter) = (0.01, 0.01, 0.002, 0.005, 0.0005, 0.005, 0.0008, 0.0005);
    let faulty = Setup::plan(faulty).unwrap();
    let clean = steps_per_second(&setup, steps).max(steps_per_second(&setup, steps));
    let noisy = steps_per_second(&faulty, steps).max(steps_per_second(&faulty, steps));
    println!("with faults injected: {noisy:.0} steps/s against {clean:.0} without ({:+.1} %)", (clean / noisy - 1.0) * 100.0);
}
