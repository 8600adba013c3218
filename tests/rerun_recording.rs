//! Rerun recordings of a run, checked with the official tools: `rerun rrd verify` and the
//! Python SDK's `RrdReader` (rerun-sdk==0.36.3, installed by .ci/run). Recording never
//! changes the physics.
#![cfg(feature = "rerun")]

mod common;

use sim::{run, RunOptions, Setup};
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

/// Entities, rows and static data of a recording, as the Python SDK's RrdReader sees it.
fn read_rrd(rrd: &std::path::Path) -> serde_json::Value {
    let out = Command::new(python()).arg(common::root().join("tests/python/check_rrd.py")).arg(rrd).output().unwrap();
    assert!(out.status.success(), "RrdReader: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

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
}
