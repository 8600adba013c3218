//! Helpers shared by the regression tests.
#![allow(dead_code)]

use std::path::PathBuf;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn brace() -> PathBuf {
    root().join("worlds/scenarios/brace.toml")
}

/// The scenario at `path` with `[physics] backlash = false`: SiLVIA's joints without gear
/// play, as the compliance model assumes them (it has no play; the tests that compare
/// it with the simulator do so with and without: tests/suite/world_features.rs).
pub fn without_play(path: PathBuf) -> sim::Loaded {
    let mut l = sim::Loaded::load(path).unwrap();
    l.scenario.physics.backlash = false;
    sim::Loaded::from_scenario(l.scenario).unwrap()
}

/// A fresh scratch folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("chimney-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The pinned Python clients the tests drive chimney with (the official ROBOTIS SDK, the
/// Rerun SDK + CLI, and SCIP as an independent MIP solver), from PyPI.
pub const PYTHON_PACKAGES: [&str; 3] = ["dynamixel-sdk==4.1.0", "rerun-sdk==0.36.3", "pyscipopt==6.3.0"];

/// A Python with those packages: `CHIMNEY_PYTHON` if set (`.ci/run` sets it), otherwise
/// the venv `.ci/run` uses (`~/.cache/chimney/venv`), created and filled on first use, so
/// that the README's test command works on a fresh machine too.
pub fn python() -> String {
    static PYTHON: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    PYTHON
        .get_or_init(|| {
            if let Ok(p) = std::env::var("CHIMNEY_PYTHON") {
                return p;
            }
            let home = std::env::var("HOME").unwrap_or_else(|_| ".".into());
            let venv = PathBuf::from(home).join(".cache/chimney/venv");
            let py = venv.join("bin/python");
            let ok = |py: &std::path::Path| {
                std::process::Command::new(py).args(["-c", "import dynamixel_sdk, rerun, pyscipopt"]).output().is_ok_and(|o| o.status.success())
            };
            if !ok(&py) {
                if !py.is_file() {
                    let s = std::process::Command::new("python3").args(["-m", "venv"]).arg(&venv).status().expect("python3 (to make a venv for the test clients)");
                    assert!(s.success(), "python3 -m venv {}", venv.display());
                }
                let s = std::process::Command::new(venv.join("bin/pip"))
                    .args(["install", "--quiet", "--disable-pip-version-check"])
                    .args(PYTHON_PACKAGES)
                    .status()
                    .expect("pip");
                assert!(s.success(), "pip install {PYTHON_PACKAGES:?} into {}", venv.display());
            }
            py.to_string_lossy().into_owned()
        })
        .clone()
}

/// `chimney run SCENARIO --dxl-pty` with `extra` flags, its `buses` buses on
/// pseudo-terminals for an outside client: runs `client` (a script under tests/python)
/// with the buses' paths in order, waits for both, and returns what the client printed
/// (JSON).
pub fn run_with_sdk_client(scenario: &str, buses: usize, extra: &[&str], client: &str) -> serde_json::Value {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let py = python();
    let probe = Command::new(&py).args(["-c", "import dynamixel_sdk"]).output();
    assert!(
        probe.as_ref().is_ok_and(|o| o.status.success()),
        "{py} cannot import dynamixel_sdk: run .ci/run, or `pip install dynamixel-sdk==4.1.0` and set CHIMNEY_PYTHON"
    );
    let mut sim = Command::new(env!("CARGO_BIN_EXE_chimney"))
        .args(["run", scenario, "--dxl-pty"])
        .args(extra)
        .current_dir(root())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(sim.stdout.take().unwrap()).lines();
    let mut paths = Vec::new();
    while paths.len() < buses {
        let line = lines.next().expect("chimney printed the pty paths").unwrap();
        if let Some(p) = line.strip_prefix("bus ").and_then(|l| l.rsplit(' ').next()) {
            paths.push(p.to_owned());
        }
    }
    let out = Command::new(&py).arg(root().join("tests/python").join(client)).args(&paths).output().unwrap();
    assert!(out.status.success(), "SDK client failed: {}", String::from_utf8_lossy(&out.stderr));
    for _ in lines {}
    sim.wait().unwrap();
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Entities, rows and static data of a Rerun recording, as the Python SDK's RrdReader
/// sees it (tests/python/check_rrd.py).
#[allow(dead_code)]
pub fn read_rrd(rrd: &std::path::Path) -> serde_json::Value {
    let out = std::process::Command::new(python()).arg(root().join("tests/python/check_rrd.py")).arg(rrd).output().unwrap();
    assert!(out.status.success(), "RrdReader: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// μ of the world's wall under each foothold of every round of `plan` (each foothold on
/// the face of one of its walls).
pub fn footing_mu(world: &worlds::World, plan: &planners::posture::PosturePlan) -> Vec<Vec<f64>> {
    plan.rounds
        .iter()
        .map(|r| {
            r.feet
                .iter()
                .map(|p| {
                    let p = nalgebra::Point3::from(*p);
                    let wall = (0..world.walls.len()).find(|&w| world.walls[w].face().is_some_and(|f| f.coordinates(&p).2.abs() < 1e-3)).expect("every foothold is on a wall");
                    world.wall_mu_at(wall, &p)
                })
                .collect()
        })
        .collect()
}
