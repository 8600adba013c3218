//! The controller as its own process: `chimney run --dxl-pty --free` simulates the robot
//! and `chimney control` drives it over pseudo-terminals, as it would drive the robot
//! over serial ports. The braced robot holds and one round of the parallel climb
//! succeeds, both as in-process; a lost port stops the controller with a clear error;
//! the servo check refuses a robot that does not match its robot.toml.
#![cfg(unix)]

use crate::common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A simulator waiting for its controller: the process and the ports it printed
/// (bus name → path, and the IMU's).
struct Sim {
    child: Child,
    buses: Vec<(String, String)>,
    imu: Option<String>,
}

fn start_sim(scenario: &Path, args: &[&str]) -> Sim {
    let mut child = Command::new(env!("CARGO_BIN_EXE_chimney")).arg("run").arg(scenario).arg("--dxl-pty").args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let (mut buses, mut imu) = (Vec::new(), None);
    while buses.len() < 2 || (args.contains(&"--free") && imu.is_none()) {
        let line = lines.next().expect("the simulator printed its ports").unwrap();
        let path = line.rsplit(' ').next().unwrap().to_owned();
        if let Some(rest) = line.strip_prefix("bus ") {
            buses.push((rest.split(' ').next().unwrap().to_owned(), path));
        } else if line.starts_with("imu") {
            imu = Some(path);
        }
    }
    // Keep reading its output so that it never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    Sim { child, buses, imu }
}

fn control(scenario: &Path, sim: &Sim, args: &[&str]) -> Child {
    let mut c = Command::new(env!("CARGO_BIN_EXE_chimney"));
    c.arg("control").arg(scenario);
    for (name, path) in &sim.buses {
        c.arg("--bus").arg(format!("{name}={path}"));
    }
    if let Some(imu) = &sim.imu {
        c.args(["--imu", imu]);
    }
    c.args(args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap()
}

/// Waits for a process, killing it after `limit`: a test never hangs.
fn finish(mut child: Child, limit: Duration) -> Output {
    let until = Instant::now() + limit;
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > until {
            let _ = child.kill();
            panic!("a process ran past {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

fn result(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The same scenario in-process, as a reference.
fn in_process(scenario: &Path, duration: Option<f64>) -> sim::RunResult {
    let setup = sim::Setup::load(scenario).unwrap();
    sim::run(&setup, &sim::RunOptions { duration, trace_rate: 0.0, ..Default::default() }).unwrap()
}

#[test]
fn the_braced_robot_holds_under_a_controller_in_another_process() {
    let dir = common::scratch("two-process-brace");
    let json = dir.join("free.json");
    // The simulator outlives the controller by 0.5 s (the servos then hold its last
    // goals): a controller cycle still on the wire when the simulator ends would find
    // its port closed.
    let sim = start_sim(&common::brace(), &["--free", "--duration", "3.5", "--json", json.to_str().unwrap()]);
    let ctl = finish(control(&common::brace(), &sim, &["--duration", "3"]), Duration::from_secs(60));
    let out = finish(sim.child, Duration::from_secs(60));
    assert_eq!(ctl.status.code(), Some(0), "{}", text(&ctl));
    assert!(text(&ctl).contains("every servo") || text(&ctl).contains("36 servos"), "{}", text(&ctl));
    assert_eq!(out.status.code(), Some(0), "the simulator: {}", text(&out));
    let r = result(&json);
    assert_eq!(r["outcome"]["success"], true, "{}", r["outcome"]);
    // Each foot's normal force as in-process, within 1 % (the cycles' timing differs by
    // the scheduler's jitter; the braced state does not depend on it).
    let reference = in_process(&common::brace(), Some(3.5));
    for (f, g) in r["feet"].as_array().unwrap().iter().zip(&reference.feet) {
        let (a, b) = (f["final_contact"]["normal_force"].as_f64().unwrap(), g.final_contact.normal_force);
        println!("{}: two processes {a:.3} N, in-process {b:.3} N", g.leg);
        assert!((a - b).abs() <= 0.01 * b, "{}: {a} vs {b}", g.leg);
    }
}

/// Faults on the ptys too: with 2 % of packets corrupted, from 0.5 s (after the check
/// and the power-up), the controller in another process sees corrupted frames and asks
/// again (its client's retries), the simulator counts what it injected, and the brace
/// holds.
#[test]
fn bus_faults_reach_a_controller_in_another_process() {
    let dir = common::scratch("two-process-faults");
    let brace = std::fs::read_to_string(common::brace()).unwrap().replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", common::root().display()));
    let scenario = dir.join("faulty.toml");
    std::fs::write(&scenario, brace + "\n[faults]\npacket_corruption = 0.02\nstart = 0.5\n").unwrap();
    let json = dir.join("faulty.json");
    let sim = start_sim(&scenario, &["--free", "--duration", "2.5", "--json", json.to_str().unwrap()]);
    let ctl = finish(control(&scenario, &sim, &["--duration", "2"]), Duration::from_secs(60));
    let out = finish(sim.child, Duration::from_secs(60));
    let said = text(&ctl);
    assert_eq!(ctl.status.code(), Some(0), "{said}");
    assert_eq!(out.status.code(), Some(0), "the simulator: {}", text(&out));
    let r = result(&json);
    let f = &r["faults"]["injected"];
    println!("{}\ninjected: {f}", said.lines().last().unwrap_or(""));
    assert!(f["corrupted_statuses"].as_u64().unwrap() > 0 && f["corrupted_instructions"].as_u64().unwrap() > 0, "{f}");
    // The client saw them: "N retries, N timeouts, N corrupted frames".
    let count = |what: &str| -> u64 {
        let line = said.lines().find(|l| l.contains(what)).unwrap_or_else(|| panic!("no `{what}` in {said}"));
        let before = &line[..line.find(what).unwrap()];
        before.trim_end().rsplit([' ', ';', ',']).next().unwrap().parse().unwrap()
    };
    assert!(count("corrupted frames") > 0 && count("retries") > 0 && count("timeouts") > 0, "{said}");
    // Each timeout is the client's 20 ms wait: the cycle stretches past the bus model's
    // 7 ms (measured 11.7 ms).
    let period: f64 = said.split(" ms a cycle").next().and_then(|a| a.rsplit('(').next()).and_then(|x| x.parse().ok()).unwrap_or_else(|| panic!("no cycle period in {said}"));
    assert!(period > 8.0, "{period} ms a cycle");
    assert_eq!(r["outcome"]["success"], true, "{}", r["outcome"]);
}

/// A one-round parallel climb (stance, then six legs each unload, lift, swing, place,
/// load, push), written into `dir`.
fn one_round(dir: &Path) -> PathBuf {
    let root = common::root();
    let text = std::fs::read_to_string(root.join("worlds/scenarios/climb_parallel.toml")).unwrap();
    let text = text
        .replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", root.display()))
        .replace("rounds = 6", "rounds = 1")
        .replace("min_climb = 0.5", "min_climb = 0.05")
        // Without gear play: the two runs' phases land a few ms apart, and the play's dead
        // band turns that into millimetres (measured 3 mm with it, 0.1 mm without).
        + "\n[physics]\nbacklash = false\n";
    let p = dir.join("one_round.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn one_round_of_the_parallel_climb_succeeds_with_the_controller_in_another_process() {
    let dir = common::scratch("two-process-climb");
    let scenario = one_round(&dir);
    let json = dir.join("free.json");
    // The simulator outlives the climb by 2 s: its clock starts at the controller's first
    // packet, the controller's climb after its servo check, which takes longer on a
    // loaded machine (the simulator ending first would leave the controller a closed port).
    let reference = in_process(&scenario, None);
    let duration = format!("{}", reference.sim_time + 2.0);
    let sim = start_sim(&scenario, &["--free", "--duration", &duration, "--json", json.to_str().unwrap()]);
    let ctl = finish(control(&scenario, &sim, &[]), Duration::from_secs(120));
    let out = finish(sim.child, Duration::from_secs(120));
    assert_eq!(ctl.status.code(), Some(0), "{}", text(&ctl));
    println!("controller: {}", text(&ctl).lines().last().unwrap_or(""));
    let r = result(&json);
    assert_eq!(out.status.code(), Some(0), "{}: {}", r["outcome"], text(&out));
    let c = &r["climb"];
    let rc = reference.climb.as_ref().unwrap();
    let (h, h0) = (c["height_climbed"].as_f64().unwrap(), rc.height_climbed);
    let (e, e0) = (c["force_error_median"].as_f64().unwrap(), rc.force_error_median);
    println!("climbed {h:.4} m (in-process {h0:.4} m); forces vs plan {:.1} % median (in-process {:.1} %)", 100.0 * e, 100.0 * e0);
    assert_eq!(c["rounds_done"], 1);
    // Within 2 mm of the in-process climb (measured: 0.1 mm), and the forces as close to their plan as the
    // scenario asks (README: 1.1 %, asserted under 3 % and within 1 point of in-process):
    // the controller's clock is the wall's, the simulator's the physics' paced to it, so
    // each phase lands a few ms apart.
    assert!((h - h0).abs() < 0.002, "{h} vs {h0}");
    assert!(e < 0.03 && e < e0 + 0.01, "{e} vs {e0}");
}

#[test]
fn a_controller_that_loses_its_ports_stops_with_a_clear_error() {
    let dir = common::scratch("two-process-lost");
    let json = dir.join("free.json");
    // The simulator stops after 1.5 s; the controller wants 20.
    let sim = start_sim(&common::brace(), &["--free", "--duration", "1.5", "--json", json.to_str().unwrap()]);
    let started = Instant::now();
    let ctl = finish(control(&common::brace(), &sim, &["--duration", "20", "--on-loss", "torque-off"]), Duration::from_secs(30));
    let _ = finish(sim.child, Duration::from_secs(30));
    let t = text(&ctl);
    assert_eq!(ctl.status.code(), Some(1), "{t}");
    assert!(t.contains("lost the robot") && t.contains("/dev/"), "{t}");
    assert!(started.elapsed() < Duration::from_secs(10), "it took {:?} to notice", started.elapsed());
}

#[test]
fn the_servo_check_refuses_a_robot_that_does_not_match() {
    let dir = common::scratch("two-process-check");
    // The controller's robot.toml: LF_coxa said to be an XM430-W350, LF_femur's second
    // servo on ID 99 (nothing answers there).
    let silvia = common::root().join("robots/silvia");
    std::fs::copy(silvia.join("silvia.urdf"), dir.join("silvia.urdf")).unwrap();
    let toml = std::fs::read_to_string(silvia.join("robot.toml")).unwrap();
    let toml = toml.replacen("ids = [3, 4]", "ids = [3, 99]", 1).replacen("[joints.LF_coxa]\nservo = \"MX-106\"", "[joints.LF_coxa]\nservo = \"XM430-W350\"", 1)
        + "\n[servo_models.XM430-W350]\nmodel_number = 1020\nfirmware = \"46\"\nstall_torque = 4.1\nno_load_speed = 4.8\nstall_current = 2.3\n";
    std::fs::write(dir.join("robot.toml"), toml).unwrap();
    let brace = std::fs::read_to_string(common::brace()).unwrap();
    let scenario = dir.join("wrong_robot.toml");
    std::fs::write(&scenario, brace.replace("robot = \"silvia\"", "robot = \"robot.toml\"").replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", common::root().display()))).unwrap();
    // The simulator holds the real SiLVIA on its stand.
    let sim = start_sim(&common::brace(), &["--duration", "30"]);
    let ctl = finish(control(&scenario, &sim, &["--check"]), Duration::from_secs(30));
    let t = text(&ctl);
    assert_eq!(ctl.status.code(), Some(2), "{t}");
    let left = &sim.buses.iter().find(|(n, _)| n == "left").unwrap().1;
    assert!(t.contains(&format!("bus left ({left}) ID  99")) && t.contains("no valid answer"), "{t}");
    assert!(t.contains("model number 321 (Mx106), robot.toml says 1020 (XM430-W350)"), "{t}");
    assert!(t.contains("3 of 36 servos") && t.contains("nothing was written"), "{t}");
    // A port that does not exist is named.
    let o = Command::new(env!("CARGO_BIN_EXE_chimney")).arg("control").arg(common::brace()).args(["--bus", "left=/dev/nowhere", "--bus", &format!("right={}", sim.buses[1].1)]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("/dev/nowhere") && text(&o).contains("cannot open"), "{}", text(&o));
    // A port that answers with garbage: every servo on it is named, nothing is written.
    let mut junk = dynamixel::pty::Pty::open().unwrap();
    let junk_path = junk.path.clone();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop2 = stop.clone();
    let noise = std::thread::spawn(move || {
        let mut x = 0x9E37_79B9u32;
        while !stop2.load(std::sync::atomic::Ordering::Relaxed) {
            if !junk.read_available().is_empty() {
                let bytes: Vec<u8> = (0..40).map(|_| { x ^= x << 13; x ^= x >> 17; x ^= x << 5; (x >> 8) as u8 }).chain([0xFF, 0xFF, 0xFD, 0x00, 0x01]).collect();
                let _ = junk.write_all(&bytes);
            }
            std::thread::sleep(Duration::from_micros(200));
        }
    });
    let o = Command::new(env!("CARGO_BIN_EXE_chimney")).arg("control").arg(common::brace()).args(["--check", "--bus", &format!("left={junk_path}"), "--bus", &format!("right={}", sim.buses[1].1)]).output().unwrap();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    noise.join().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains(&format!("bus left ({junk_path}) ID   1")) && text(&o).contains("18 of 36 servos"), "{}", text(&o));
    // A bus the robot does not have.
    let o = Command::new(env!("CARGO_BIN_EXE_chimney")).arg("control").arg(common::brace()).args(["--bus", "middle=/dev/null"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("no bus `middle`"), "{}", text(&o));
    let mut child = sim.child;
    let _ = child.kill();
    let _ = child.wait();
}
