//! Faults on purpose (issue #14), each on one round of SiLVIA's parallel climb (about
//! 2 s of wall time a run): servos that fail mid-climb are found through the bus within
//! three cycles and named, and the controller holds (or ends the run); a noisy bus, IMU
//! and encoders do not stop the climb; friction that drops under a foot makes it slip.

use crate::common;

use planners::control::gait::PhaseKind;
use sim::metrics::FailureKind;
use sim::tasks::climb::HOLD_BEFORE;
use sim::tasks::TaskPlan;
use sim::{run, Loaded, RunOptions, RunResult, Setup};
use worlds::{OnServoFault, ServoFault, ServoFaultKind};

/// The parallel climb cut to one round (0.06 m).
fn one_round() -> Loaded {
    let mut l = Loaded::load(common::root().join("worlds/scenarios/climb_parallel.toml")).unwrap();
    let sc = &mut l.scenario;
    sc.task = match std::mem::replace(&mut sc.task, worlds::Task::Hold) {
        worlds::Task::Climb(mut c) => {
            c.posture.insert("rounds".into(), toml::Value::Integer(1));
            c.min_climb = 0.05;
            worlds::Task::Climb(c)
        }
        t => t,
    };
    l
}

fn go(l: Loaded) -> (Setup, RunResult) {
    let setup = Setup::plan(l).unwrap();
    let r = run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    (setup, r)
}

/// The middle of the first push of the climb (the first leg placed again, all six feet
/// on their footholds: the legs shift the body), the leg that moved, and the leg across
/// the body from it.
fn mid_first_push(l: &Loaded) -> (f64, usize, usize) {
    let setup = Setup::plan(l.clone()).unwrap();
    let TaskPlan::Climb(plan) = &setup.task else { panic!("a climb") };
    let push = plan.schedule.phases.iter().find(|p| p.kind == PhaseKind::Push).unwrap();
    let start = setup.scenario.settle_time() + HOLD_BEFORE;
    let legs = &setup.robot.legs;
    let across = (push.leg + legs.len() / 2) % legs.len();
    (start + 0.5 * (push.start + push.end), push.leg, across)
}

fn femur_of(l: &Loaded, leg: usize) -> String {
    let joints = &l.robot.legs[leg].joints;
    l.robot.joints[joints[1]].name.clone()
}

/// One servo fault (both servos of the joint) on the femur of a leg on its foothold,
/// mid-climb with every foot placed: found within three bus cycles, named, and the climb
/// halts.
fn femur_fault(kind: ServoFaultKind, policy: OnServoFault) -> (Setup, RunResult, f64) {
    let mut l = one_round();
    let (at, moved, stance) = mid_first_push(&l);
    assert_ne!(moved, stance);
    let joint = femur_of(&l, stance);
    l.scenario.faults.servos.push(ServoFault { joint: joint.clone(), id: None, kind, at });
    l.scenario.controller.on_servo_fault = policy;
    let (setup, r) = go(l);
    let f = r.faults.as_ref().expect("a fault report");
    let rec = &f.servos[0];
    let period = r.bus.as_ref().unwrap().mean_period;
    println!("{kind:?}: {rec:?}; body moved {:?} m after; outcome: {}", f.body_moved_after_alarm, r.outcome.reason);
    assert!(rec.injected && rec.joint == joint);
    let cycles = rec.cycles_to_detect.expect("the controller found it");
    assert!((1..=3).contains(&cycles), "found after {cycles} cycles");
    let detected = rec.detected_at.unwrap();
    // Each cycle a servo does not answer in, the controller waits out its read timeout
    // (20 ms) for the first ask and each of its retries, on top of the cycle (measured:
    // a silent femur found 205 ms after, in its third cycle).
    let timeout = setup.scenario.bus.read_timeout * (1 + planners::control::servos::READ_RETRIES) as f64;
    assert!(detected >= at && detected - at <= 3.0 * (period + timeout) + 1e-9, "fault at {at:.4} s, found at {detected:.4} s");
    // The first failure is the servo fault, naming the joint and what was seen.
    let first = &r.outcome.failures[0];
    assert_eq!(first.kind, FailureKind::ServoFault);
    assert!(first.detail.contains(&joint) && first.detail.contains(rec.seen.as_deref().unwrap()), "{}", first.detail);
    assert!(f.other_alarms.is_empty(), "false alarms: {:?}", f.other_alarms);
    assert!(!r.outcome.success);
    (setup, r, detected)
}

#[test]
fn a_stance_femur_switching_off_mid_climb_is_found_and_the_robot_holds_on_five_legs() {
    let (_, r, _) = femur_fault(ServoFaultKind::TorqueOff, OnServoFault::Hold);
    let f = r.faults.as_ref().unwrap();
    assert_eq!(f.servos[0].seen.as_deref(), Some("Torque Enable read 0"));
    // It holds: no fall, no foot lost, and the body stays within 10 mm of where it was
    // when the fault was found until the end of the run, 14 s later (measured: 4.7 mm:
    // the leg without its femur gives way until the other five carry the body).
    assert!(!r.outcome.failures.iter().any(|x| matches!(x.kind, FailureKind::Fall | FailureKind::FootLost | FailureKind::Unstable)), "{:?}", r.outcome.failures);
    let moved = f.body_moved_after_alarm.unwrap();
    assert!(moved < 0.010, "the body moved {:.1} mm after the fault", moved * 1e3);
    assert!(r.sim_time > f.servos[0].detected_at.unwrap() + 5.0, "the run went on");
    // The climb stopped where it was: the round is not done.
    assert_eq!(r.climb.as_ref().unwrap().rounds_done, 0);
}

#[test]
fn a_silent_servo_and_an_overload_are_named_and_stop_the_run_when_asked() {
    let (_, r, _) = femur_fault(ServoFaultKind::Silent, OnServoFault::Hold);
    let rec = &r.faults.as_ref().unwrap().servos[0];
    assert_eq!(rec.seen.as_deref(), Some("no status packet came back"));
    // Three cycles without a status (after each cycle's retries) make a silent servo.
    assert_eq!(rec.cycles_to_detect, Some(3));

    let (_, r, detected) = femur_fault(ServoFaultKind::Overload, OnServoFault::Stop);
    let rec = &r.faults.as_ref().unwrap().servos[0];
    // The alert bit of the very next status, then Hardware Error Status read back.
    assert_eq!(rec.cycles_to_detect, Some(1));
    assert_eq!(rec.seen.as_deref(), Some("Hardware Error Status 0x20 (overload)"));
    // on_servo_fault = stop: the run ends in the step the fault is found.
    assert!((r.sim_time - detected).abs() <= r.dt + 1e-9, "ended at {} s, found at {detected} s", r.sim_time);
    assert_eq!(r.outcome.failures.len(), 1, "{:?}", r.outcome.failures);
}

/// A servo failing while the stance is still being loaded (mid push ramp), before the
/// climb: the stance controller halts, and the climber, taking over its servos, starts
/// halted too: every goal stays where it was when the fault was found (the others are
/// not driven on to the push posture), and no round is begun.
#[test]
fn a_fault_before_the_climb_keeps_the_climb_from_starting() {
    let mut l = one_round();
    let at = 0.5 * l.scenario.stance.push_ramp;
    let joint = femur_of(&l, 0);
    l.scenario.faults.servos.push(ServoFault { joint: joint.clone(), id: None, kind: ServoFaultKind::TorqueOff, at });
    let setup = Setup::plan(l).unwrap();
    let mut run = sim::Run::new(&setup, Default::default()).unwrap();
    let mut held: Option<Vec<f64>> = None;
    let end = setup.scenario.settle_time() + HOLD_BEFORE + 2.0; // 2 s into the climb's time
    while run.physics().time < end {
        run.step();
        if held.is_none() && run.monitor().failures.iter().any(|f| f.kind == FailureKind::ServoFault) {
            held = Some(run.servos().iter().map(|s| s.goal).collect());
        }
    }
    let held = held.expect("the fault was found");
    for (j, s) in run.servos().iter().enumerate() {
        assert!((s.goal - held[j]).abs() < 1e-12, "{}: goal moved from {} to {}", setup.robot.joints[j].name, held[j], s.goal);
    }
    assert!(run.task().servos().faulted());
}

/// The acceptance scenario: 1 % of packets corrupted and 1 % of statuses lost, a WT901-
/// like IMU (0.11° white noise, a 0.3° bias per axis, 0.03°/√s gyro drift, 5 ms late),
/// encoder noise of about a tick and 0.5 ms mean host jitter: the climb round still
/// succeeds, the result counts the CRC failures and the retries, and the same seed gives
/// the same result.
#[test]
fn a_climb_round_survives_a_noisy_bus_imu_and_encoders() {
    let mut l = one_round();
    let f = &mut l.scenario.faults;
    (f.packet_corruption, f.lost_status, f.start) = (0.01, 0.01, 0.1);
    (f.imu_noise, f.imu_bias, f.imu_drift, f.imu_latency) = (0.002, 0.005, 0.0005, 0.005);
    (f.encoder_noise, f.bus_jitter) = (0.0008, 0.0005);
    let (setup, r) = go(l);
    let f = r.faults.as_ref().expect("a fault report");
    let c = r.climb.as_ref().unwrap();
    let bus = r.bus.as_ref().unwrap();
    println!("{f:?}; {bus:?}; climbed {:.4} m, forces {:.1} % off the plan (median), slip {:.2} mm", c.height_climbed, 100.0 * c.force_error_median, c.max_slip * 1e3);
    assert!(r.outcome.success, "{}", r.outcome.reason);
    let cycles = bus.cycles as f64;
    // About 1 % of ~2 150 cycles × 2 buses × (2 instructions + 18 statuses) each.
    assert!(f.injected.corrupted_instructions as f64 > 0.004 * 4.0 * cycles && f.injected.corrupted_statuses as f64 > 0.004 * 36.0 * cycles, "{f:?}");
    assert!(f.injected.lost_statuses > 0 && f.controller.retries > 0, "{f:?}");
    // Asking again recovers most of them (measured: 2 reads stay missing of ~2 000).
    assert!((f.controller.missing as f64) < 0.1 * (f.injected.lost_statuses + f.injected.corrupted_statuses) as f64, "{f:?}");
    // No servo was taken for failed: a lost status now and then is not a silent servo.
    assert!(f.other_alarms.is_empty(), "{:?}", f.other_alarms);
    // A read that gets fewer frames than it asked for (a status lost, or one whose header
    // or length was hit) waits out the 20 ms read timeout before it asks again, and host
    // jitter adds 0.5 ms mean to the 7 ms cycle (measured: 20.6 ms a cycle; README: 20.6
    // ms): the climb goes on at 49 Hz.
    assert!((bus.mean_period - 0.0206).abs() < 0.001, "{} s a cycle", bus.mean_period);
    // The climb (measured: 0.059 m, forces 2.5 % off their plan; 0.058 m and 1.8 %
    // without faults).
    assert!(c.height_climbed > 0.055 && c.force_error_median < 0.05, "{} {}", c.height_climbed, c.force_error_median);
    // Seeded: the same faults again, the same bytes.
    let again = run(&setup, &RunOptions { trace_rate: 0.0, ..Default::default() }).unwrap();
    assert_eq!(serde_json::to_string(&again).unwrap(), serde_json::to_string(&r).unwrap());
}

/// The IMU's white noise is what the climb cannot take (the bus_noise sweep, README): at
/// 0.01 rad a foot slides past the scenario's 5 mm within the first round (measured: RR
/// at 9.8 s; at 0.006 rad the round succeeds with 4.6 mm of slip).
#[test]
fn imu_noise_of_0_01_rad_makes_a_foot_slide() {
    let mut l = one_round();
    l.scenario.faults.imu_noise = 0.01;
    let (_, r) = go(l);
    println!("{}", r.outcome.reason);
    assert!(!r.outcome.success);
    assert_eq!(r.outcome.failures[0].kind, FailureKind::Slip, "{:?}", r.outcome.failures);
}

/// Generality: the same detection on a robot this test builds, a SiLVIA with one servo a
/// joint (of twice the torque), all 18 on one bus, braced: a servo going silent is found
/// in `silent_after` cycles, and with `torque_watch = 1` (every servo's Torque Enable read
/// every cycle) a torque-off in the next cycle, each matched to its joint and ID.
#[test]
fn faults_are_found_on_a_robot_with_one_servo_a_joint_on_one_bus() {
    let dir = common::scratch("one-bus");
    let silvia = common::root().join("robots/silvia");
    let mut toml = std::fs::read_to_string(silvia.join("robot.toml")).unwrap();
    toml = toml.replace("urdf = \"silvia.urdf\"", &format!("urdf = \"{}\"", silvia.join("silvia.urdf").display()));
    toml = toml.replace("stall_torque = 12.5", "stall_torque = 25.0");
    toml = toml.replace("[[buses]]\nname = \"right\"\nbaud = 1000000\nreturn_delay_time = 0\n", "");
    toml = toml.replace("bus = \"right\"", "bus = \"left\"");
    let mut id = 0;
    toml = toml.lines().map(|l| if l.starts_with("ids = ") { id += 1; format!("ids = [{id}]") } else { l.to_string() }).collect::<Vec<_>>().join("\n");
    assert_eq!(id, 18);
    std::fs::write(dir.join("robot.toml"), toml).unwrap();
    let mut l = Loaded::load(common::brace()).unwrap();
    l.scenario.robot = dir.join("robot.toml").display().to_string();
    l.scenario.duration = 2.0;
    l.scenario.controller.torque_watch = 1;
    l.scenario.faults.servos.push(ServoFault { joint: "RM_femur".into(), id: None, kind: ServoFaultKind::Silent, at: 1.0 });
    l.scenario.faults.servos.push(ServoFault { joint: "LF_tibia".into(), id: None, kind: ServoFaultKind::TorqueOff, at: 1.5 });
    let l = Loaded::from_scenario(l.scenario).unwrap();
    assert_eq!((l.robot.buses.len(), l.robot.joints.iter().map(|j| j.ids.len()).sum::<usize>()), (1, 18));
    let (_, r) = go(l);
    let f = r.faults.as_ref().unwrap();
    println!("{:?}", f.servos);
    assert_eq!(f.servos[0].cycles_to_detect, Some(3), "{:?}", f.servos[0]);
    assert_eq!(f.servos[1].cycles_to_detect, Some(1), "{:?}", f.servos[1]);
    assert_eq!((f.servos[0].ids.clone(), f.servos[1].ids.clone()), (vec![14], vec![3]));
    assert!(f.other_alarms.is_empty(), "{:?}", f.other_alarms);
}

/// Friction under the right front foot drops from 1.0 to 0.05 at 3 s: that foot slides
/// from then on, and not before.
#[test]
fn friction_dropping_under_a_foot_makes_it_slip_from_then_on() {
    let mut l = Loaded::load(common::brace()).unwrap();
    l.scenario.duration = 5.0;
    let leg = l.robot.legs.iter().position(|g| g.name == "RF").unwrap();
    let worlds::Placement::Wall { wall: name, x, z } = l.scenario.stance.feet["RF"].placement().unwrap() else { panic!("RF stands on a wall") };
    let name = name.to_string();
    // A patch 10 cm around the foothold (face coordinates: u along the wall, v up).
    let wall = &l.world.walls[l.world.wall_index(&name).unwrap()];
    let face = wall.face().unwrap();
    let pose = nalgebra::Isometry3::translation(l.scenario.stance.body_position[0], l.scenario.stance.body_position[1], l.scenario.stance.body_position[2]);
    let (u, v, _) = face.coordinates(&(pose * nalgebra::Point3::new(x, 0.0, z)));
    l.scenario.faults.friction_drops.push(worlds::FrictionDrop { wall: name, u: [u - 0.1, u + 0.1], v: [v - 0.1, v + 0.1], mu: 0.05, at: 3.0 });
    let (_, r) = go(l);
    println!("{:?}", r.outcome.failures);
    let slip = r.outcome.failures.iter().find(|f| matches!(f.kind, FailureKind::Slip | FailureKind::FootLost | FailureKind::Fall)).expect("the foot slips");
    assert!(slip.time >= 3.0, "{slip:?}");
    assert!(r.feet[leg].max_slip > 0.002 || slip.kind != FailureKind::Slip, "{:?}", r.feet[leg]);
}
