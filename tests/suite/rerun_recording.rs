//! Rerun recordings of a run, checked with the official tools: `rerun rrd verify`, the
//! Python SDK's `RrdReader` (rerun-sdk==0.36.3, installed by .ci/run) and the viewer
//! itself (a screenshot under Xvfb). Recording never changes the physics.
#![cfg(feature = "rerun")]

use crate::common;

use sim::observers::record::layout::leg_color;
use sim::{run, Loaded, RunOptions, Setup};
use std::path::PathBuf;
use std::process::Command;

fn python() -> String {
    common::python()
}

/// The `rerun` CLI next to the Python that has rerun-sdk.
fn rerun_cli() -> PathBuf {
    let py = PathBuf::from(python());
    match py.parent() {
        Some(dir) if dir.join("rerun").is_file() => dir.join("rerun"),
        _ => PathBuf::from("rerun"),
    }
}

use common::read_rrd;

#[test]
fn a_recording_verifies_and_holds_the_expected_entities() {
    let setup = Setup::load(common::root().join("worlds/scenarios/brace_planned.toml")).unwrap();
    let dir = common::scratch("rerun");
    let rrd = dir.join("brace.rrd");
    let opts = RunOptions { duration: Some(2.0), trace_rate: 0.0, rerun: Some((rrd.to_str().unwrap().to_owned(), 50.0)), ..Default::default() };
    let r = run(&setup, &opts).unwrap();
    assert!(r.outcome.success, "{}", r.outcome.reason);

    let verify = Command::new(rerun_cli()).args(["rrd", "verify"]).arg(&rrd).output().expect("the rerun CLI (pip install rerun-sdk==0.36.3; .ci/run does)");
    assert!(verify.status.success(), "rerun rrd verify: {}{}", String::from_utf8_lossy(&verify.stdout), String::from_utf8_lossy(&verify.stderr));

    let v = read_rrd(&rrd);
    let rows = |e: &str| v["rows"][e].as_u64().unwrap_or(0);
    let is_static = |e: &str| v["static"].as_array().unwrap().iter().any(|s| s == e);
    let logged = (2.0 * 50.0) as u64; // 2 s at 50 Hz (one more: the initial state)
    for wall in ["left", "right"] {
        assert!(is_static(&format!("/world/walls/{wall}")), "wall {wall}");
    }
    for link in ["body", "LF_coxa", "LM_femur", "RR_tibia"] {
        assert!(is_static(&format!("/robot/{link}/visual0")), "{link} geometry");
    }
    for link in setup.robot.urdf.links.iter().map(|l| &l.name) {
        let n = rows(&format!("/robot/{link}"));
        assert!((logged..=logged + 2).contains(&n), "/robot/{link}: {n} transforms");
    }
    for leg in &setup.robot.legs {
        let n = rows(&format!("/contacts/{}/force", leg.name));
        assert!(n >= logged - 40 && n <= logged + 2, "{} force arrows: {n}", leg.name);
        assert!(rows(&format!("/plots/friction/{}", leg.name)) >= logged);
    }
    for j in &setup.robot.joints {
        let e = format!("/plots/torque/{}", j.name);
        assert!(rows(&e) >= logged, "{e}");
        assert!(v["components"][&e].as_array().unwrap().iter().any(|c| c == "Scalars:scalars"));
    }
    assert!(rows("/events") >= 3, "phase events: {}", rows("/events"));
    assert!(is_static("/plan/forces") && is_static("/plan/footholds"));
    // Planned against simulated normal force, per foot, and the friction series with μ/S_μ.
    for leg in &setup.robot.legs {
        let e = format!("/plots/normal/{}", leg.name);
        assert!(rows(&e) >= logged && is_static(&e), "{e}: {} rows", rows(&e));
        assert!(v["components"][&e].as_array().unwrap().iter().any(|c| c == "SeriesLines:colors"), "{e} has its leg's colour");
    }
    // Who it is: named after the scenario and seed, with the scenario, robot and build.
    let props = &v["properties"];
    assert_eq!(props["/__properties"]["RecordingInfo:name"], "brace-planned (seed 0)", "{props}");
    let chimney = &props["/__properties/chimney"];
    assert_eq!(chimney["scenario"], "brace-planned");
    assert_eq!(chimney["robot"], setup.robot.name.as_str());
    assert_eq!(chimney["version"], env!("CARGO_PKG_VERSION"));
    let rev = chimney["git_revision"].as_str().unwrap_or("");
    assert!(rev == "unknown" || (rev.len() == 12 && rev.chars().all(|c| c.is_ascii_hexdigit())), "git revision `{rev}`");
}

/// A failed run marks each failure in the scene where it happened and ends its event log
/// with the verdict.
#[test]
fn a_failure_is_an_event_and_a_mark_in_the_scene() {
    let mut loaded = Loaded::load(common::brace()).unwrap();
    for w in &mut loaded.world.walls {
        w.mu = 0.2; // too slippery to hold: the robot slides
    }
    let setup = Setup::plan(loaded).unwrap();
    let dir = common::scratch("rerun-failure");
    let rrd = dir.join("slide.rrd");
    let r = run(&setup, &RunOptions { duration: Some(1.5), trace_rate: 0.0, rerun: Some((rrd.to_str().unwrap().to_owned(), 20.0)), ..Default::default() }).unwrap();
    assert!(!r.outcome.success);
    let v = read_rrd(&rrd);
    for f in &r.outcome.failures {
        let e = format!("/failures/{:?}", f.kind);
        assert!(v["rows"][&e].as_u64().unwrap_or(0) >= 1, "{e} not marked: {}", v["rows"]);
    }
    // Phases, each failure, the verdict.
    assert!(v["rows"]["/events"].as_u64().unwrap() >= 2 + r.outcome.failures.len() as u64);
}

/// The viewer's screenshot (rerun 0.36.3 under Xvfb, with Mesa's software Vulkan driver;
/// `.ci/run` installs the Debian packages xvfb and mesa-vulkan-drivers): not blank, and
/// the scene (the left part of the window) shows every leg in its own colour.
#[test]
fn the_viewer_shows_each_leg_in_its_colour() {
    let setup = Setup::load(common::root().join("worlds/scenarios/brace_planned.toml")).unwrap();
    let dir = common::scratch("rerun-screenshot");
    let (rrd, png) = (dir.join("brace.rrd"), dir.join("brace.png"));
    run(&setup, &RunOptions { duration: Some(1.0), trace_rate: 0.0, rerun: Some((rrd.to_str().unwrap().to_owned(), 30.0)), ..Default::default() }).unwrap();
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(rerun_cli())
        .arg(&rrd)
        .arg("--screenshot-to")
        .arg(&png)
        .args(["--window-size", "1280x800"])
        .output()
        .expect("xvfb-run (Debian package xvfb, with mesa-vulkan-drivers; .ci/run installs them)");
    // The viewer saves the screenshot, then (0.36.3) panics on its way out: the file is what counts.
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(png.is_file(), "no screenshot (exit {:?}): {log}", out.status.code());
    let (w, h, rgb) = decode_png(&png);
    // Not blank: many colours, and light and dark.
    let lum: Vec<f64> = rgb.iter().map(|p| 0.299 * p[0] as f64 + 0.587 * p[1] as f64 + 0.114 * p[2] as f64).collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let sd = (lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64).sqrt();
    assert!(sd > 15.0, "the screenshot is nearly uniform (luminance sd {sd:.1})");
    // The scene: left 40 % of the window, below the top bar.
    let scene: Vec<[u8; 3]> = (h / 20..h * 9 / 10).flat_map(|y| (0..w * 2 / 5).map(move |x| (x, y))).map(|(x, y)| rgb[(y * w + x) as usize]).collect();
    for (li, leg) in setup.robot.legs.iter().enumerate() {
        let [r, g, b, _] = leg_color(li).to_array();
        let want = hue_sat_val([r, g, b]);
        let n = scene.iter().filter(|p| same_hue(hue_sat_val(**p), want)).count();
        println!("{}: {n} pixels of its colour in the scene", leg.name);
        assert!(n >= 200, "leg {} (colour {r},{g},{b}) shows in only {n} scene pixels", leg.name);
    }
}

/// Width, height and RGB pixels of a PNG.
fn decode_png(path: &std::path::Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(info.bit_depth == png::BitDepth::Eight && channels >= 3, "{:?} {:?}", info.color_type, info.bit_depth);
    let px = buf[..info.buffer_size()].chunks(channels).map(|c| [c[0], c[1], c[2]]).collect();
    (info.width, info.height, px)
}

/// Hue (degrees), saturation and value of a colour.
fn hue_sat_val([r, g, b]: [u8; 3]) -> (f64, f64, f64) {
    let (r, g, b) = (r as f64 / 255.0, g as f64 / 255.0, b as f64 / 255.0);
    let (max, min) = (r.max(g).max(b), r.min(g).min(b));
    let d = max - min;
    let h = if d < 1e-9 {
        0.0
    } else if max == r {
        60.0 * ((g - b) / d).rem_euclid(6.0)
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    (h, if max > 0.0 { d / max } else { 0.0 }, max)
}

/// A pixel of the colour's hue, shaded or lit: saturated and not dark.
fn same_hue((h, s, v): (f64, f64, f64), (hw, _, _): (f64, f64, f64)) -> bool {
    let dh = (h - hw).abs();
    dh.min(360.0 - dh) < 10.0 && s > 0.45 && v > 0.3
}

#[test]
fn recording_never_changes_the_physics() {
    let setup = Setup::load(common::brace()).unwrap();
    let dir = common::scratch("rerun-same");
    let base = RunOptions { duration: Some(1.5), ..Default::default() };
    let off = serde_json::to_string(&run(&setup, &base).unwrap()).unwrap();
    let on_opts = RunOptions { rerun: Some((dir.join("a.rrd").to_str().unwrap().to_owned(), 1000.0)), ..base.clone() };
    let on = serde_json::to_string(&run(&setup, &on_opts).unwrap()).unwrap();
    assert_eq!(off, on);
}

/// A climb's recording: the posture plan's body path and footholds (static), and one
/// event per gait phase.
#[test]
fn a_climb_recording_holds_the_plan_and_the_gait_phases() {
    let setup = Setup::load(common::root().join("worlds/scenarios/climb_parallel.toml")).unwrap();
    let dir = common::scratch("rerun-climb");
    let rrd = dir.join("climb.rrd");
    // 1.1 s of stance, then LF's 2.6 s (8 phases) and RM's first 2.3 s (7 phases).
    let opts = RunOptions { duration: Some(6.0), trace_rate: 0.0, rerun: Some((rrd.to_str().unwrap().to_owned(), 20.0)), ..Default::default() };
    run(&setup, &opts).unwrap();
    let v = read_rrd(&rrd);
    let is_static = |e: &str| v["static"].as_array().unwrap().iter().any(|s| s == e);
    for e in ["/plan/body_path", "/plan/rounds", "/plan/climb_footholds"] {
        assert!(is_static(e), "{e}");
    }
    let phases = v["rows"]["/events/gait"].as_u64().unwrap_or(0);
    assert_eq!(phases, 15, "gait phase events");
    // The current phase is labelled at the body (it moves with it), not every round at once.
    assert_eq!(v["rows"]["/robot/body/activity"].as_u64().unwrap_or(0), 15, "activity labels");
    assert!(!is_static("/plan/forces"), "the stance's planned forces are not drawn once the feet move on");
}

/// `chimney batch --rerun`: the feasible-region map, one entity per outcome, each point
/// labelled with its values, outcome and reason; named after the sweep.
#[test]
fn a_sweep_recording_holds_its_map() {
    let dir = common::scratch("rerun-sweep");
    let sweep = dir.join("sweep.toml");
    let scenario = common::root().join("worlds/scenarios/brace.toml");
    let text = format!("name = \"small\"\nscenario = \"{}\"\nmode = \"plan\"\ns_mu = 1.8\n\n[params]\nalpha_deg = {{ from = 0.0, to = 57.0, steps = 4 }}\nmu = {{ from = 0.05, to = 1.0, steps = 5 }}\n", scenario.display());
    std::fs::write(&sweep, text).unwrap();
    let rrd = dir.join("sweep.rrd");
    let o = Command::new(env!("CARGO_BIN_EXE_chimney")).arg("batch").arg(&sweep).arg("--out").arg(dir.join("out")).arg("--rerun").arg(&rrd).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let results = sim::batch::read_results(&dir.join("out/results.jsonl"));
    let v = read_rrd(&rrd);
    let is_static = |e: &str| v["static"].as_array().unwrap().iter().any(|s| s == e);
    let outcomes: std::collections::BTreeSet<String> = results.iter().map(|r| serde_json::to_value(r.outcome).unwrap().as_str().unwrap().to_owned()).collect();
    assert!(outcomes.len() >= 2, "{outcomes:?}");
    for o in &outcomes {
        assert!(is_static(&format!("/sweep/points/{o}")), "{o} points: {}", v["static"]);
    }
    assert!(is_static("/sweep/axes") && is_static("/sweep/legend"));
    assert_eq!(v["properties"]["/__properties"]["RecordingInfo:name"], "sweep small");
    assert_eq!(v["properties"]["/__properties/chimney"]["points"], "20");
    // A bad sink is refused before the sweep runs.
    let o = Command::new(env!("CARGO_BIN_EXE_chimney")).arg("batch").arg(&sweep).arg("--out").arg(dir.join("bad")).args(["--rerun", "map.png"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--rerun"), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.join("bad/results.jsonl").exists());
}

/// Which leg a link is drawn in, on a robot the test builds: SiLVIA with a sensor link
/// fixed below LF's tibia (it is LF's) and a camera on the body (it is the body's).
#[test]
fn every_link_takes_the_colour_of_the_leg_it_hangs_from() {
    let dir = common::scratch("link-legs");
    let silvia = std::path::Path::new(robots::ROBOTS_DIR).join("silvia");
    let extra = r#"<link name="LF_sensor"><inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial></link>
  <link name="camera"><inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
  <joint name="LF_sensor_mount" type="fixed"><parent link="LF_tibia"/><child link="LF_sensor"/><origin xyz="0.1 0 0" rpy="0 0 0"/></joint>
  <joint name="camera_mount" type="fixed"><parent link="body"/><child link="camera"/><origin xyz="0.1 0 0.05" rpy="0 0 0"/></joint>
</robot>"#;
    let urdf = std::fs::read_to_string(silvia.join("silvia.urdf")).unwrap().replace("</robot>", extra);
    std::fs::write(dir.join("silvia.urdf"), urdf).unwrap();
    std::fs::copy(silvia.join("robot.toml"), dir.join("robot.toml")).unwrap();
    let robot = robots::RobotModel::load(dir.join("robot.toml")).unwrap();
    let legs = sim::observers::record::layout::link_legs(&robot);
    let leg = |name: &str| robot.legs.iter().position(|l| l.name == name);
    assert_eq!(legs["LF_sensor"], leg("LF"));
    assert_eq!(legs["RM_femur"], leg("RM"));
    assert_eq!(legs["camera"], None);
    assert_eq!(legs["body"], None);
    assert_eq!(legs.len(), robot.urdf.links.len());
}
