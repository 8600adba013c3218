//! chimney against MuJoCo on one task, in the same run (issue 19): SiLVIA braced
//! between the parallel walls (brace.toml), 18 servos τ = clamp(k(q*−q) − b·q̇, ±τ_max),
//! six sphere feet on two wall planes, dt 1 ms, one thread.
//!
//! chimney settles the brace (hand, push ramp, release), then times its physics-only
//! loop (rapier's step, the servo springs held) for each articulation (`[physics]
//! articulation`: `robot`, one multibody; `limbs`, one per leg). It writes the task
//! (its URDF, the settled pose, each servo's rest, k, b and τ_max, the walls) for
//! `engines/mujoco_brace.py`, which loads the same URDF into MuJoCo (from PyPI:
//! `pip install mujoco`) and times `mj_step` on it, and `engines/pybullet_brace.py`,
//! PyBullet (`pip install pybullet`) on the same. Printed: steps/s, the ratios to MuJoCo
//! (the goal) and PyBullet (the first bar), the total normal force and the body's
//! creep in each engine.
//!
//! Python: `CHIMNEY_PYTHON`, else `python3`; without MuJoCo there, chimney's rows alone.
//! `CHIMNEY_KEEP_TASK=1` keeps the task folder (URDF + task.json) to run the script by hand.
//!
//! With `--features profiler`, rapier's own timers split its step into stages.
//!
//! Run: `cargo bench -p sim --bench engines` (`-- --steps N`, default 20000).

use sim::{Run, Setup};
use std::time::Instant;
use worlds::Articulation;

struct Measured {
    steps_per_s: f64,
    normal_force: f64,
    creep_speed: f64,
}

/// Rapier's own timers (its `counters`) summed over `steps` more steps, as shares of
/// its step time.
fn stages(run: &mut Run, steps: usize) -> String {
    run.physics_mut().enable_counters();
    let mut sum = [0.0f64; 6];
    for _ in 0..steps {
        run.physics_mut().step(1.0);
        let c = run.physics().counters();
        let t = [c.step_time.time_ms(), c.stages.collision_detection_time.time_ms(), c.stages.island_construction_time.time_ms(), c.stages.update_time.time_ms(), c.stages.solver_time.time_ms(), c.stages.ccd_time.time_ms()];
        for (s, v) in sum.iter_mut().zip(t) {
            *s += v;
        }
    }
    if sum[0] == 0.0 {
        return "not measured (`--features profiler` turns rapier's timers on)".into();
    }
    let share = |k: usize| sum[k] / sum[0] * 100.0;
    format!(
        "{:.1} µs a step: collision detection {:.0} %, islands {:.0} %, update {:.0} %, solver {:.0} % (the multibodies' mass matrices and the constraints), CCD {:.0} %",
        sum[0] / steps as f64 * 1e3,
        share(1),
        share(2),
        share(3),
        share(4),
        share(5)
    )
}

/// Settles `setup`'s brace, then times `steps` physics-only steps.
fn measure(setup: &Setup, steps: usize) -> (Measured, Run<'_>) {
    let mut run = Run::new(setup, Default::default()).unwrap();
    while run.physics().time < setup.scenario.settle_time() + 0.5 {
        run.step();
    }
    let z0 = run.physics().body_pose().translation.z;
    let t0 = Instant::now();
    for _ in 0..steps {
        run.physics_mut().step(1.0);
    }
    let wall = t0.elapsed().as_secs_f64();
    let z1 = run.physics().body_pose().translation.z;
    run.step(); // the sensors read the feet
    let normal_force = run.feet().iter().map(|(f, _)| f.normal_force).sum();
    assert!(run.monitor().failures.is_empty(), "the braced robot must hold: {:?}", run.monitor().failures);
    let dt = setup.scenario.physics.dt;
    (Measured { steps_per_s: steps as f64 / wall, normal_force, creep_speed: (z1 - z0).abs() / (steps as f64 * dt) }, run)
}

/// The task for the MuJoCo script, from a settled run.
fn task_json(setup: &Setup, run: &Run, urdf_path: &std::path::Path, steps: usize) -> serde_json::Value {
    let robot = &setup.robot;
    let q = run.physics().joint_positions();
    let joints: Vec<serde_json::Value> = robot
        .joints
        .iter()
        .zip(run.servos())
        .zip(&q)
        .map(|((j, s), qi)| {
            let (rest, k, b) = s.spring_command(0.0);
            serde_json::json!({ "name": j.name, "q": qi, "rest": rest, "k": k, "b": b, "tau_max": s.law.torque_max })
        })
        .collect();
    let walls: Vec<serde_json::Value> = setup
        .world
        .contact_surfaces()
        .iter()
        .filter(|s| s.kind == worlds::SurfaceKind::Wall)
        .map(|s| serde_json::json!({ "point": [s.polygon[0].x, s.polygon[0].y, s.polygon[0].z], "normal": [s.normal.x, s.normal.y, s.normal.z], "mu": s.mu }))
        .collect();
    let pose = run.physics().body_pose();
    let r = pose.rotation;
    serde_json::json!({
        "urdf": urdf_path,
        "body_link": robot.body_link,
        "dt": setup.scenario.physics.dt,
        "gravity": setup.scenario.physics.gravity,
        "body_position": [pose.translation.x, pose.translation.y, pose.translation.z],
        "body_quaternion_wxyz": [r.w, r.i, r.j, r.k],
        "joints": joints,
        "walls": walls,
        "settle_steps": 1000,
        "steps": steps,
    })
}

/// Runs `engines/<script>` on the task; each line it prints is one measured variant.
fn engine(script: &str, task: &serde_json::Value, dir: &std::path::Path) -> Result<Vec<serde_json::Value>, String> {
    let path = dir.join("task.json");
    std::fs::write(&path, serde_json::to_string_pretty(task).unwrap()).map_err(|e| e.to_string())?;
    let python = std::env::var("CHIMNEY_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = format!("{}/benches/engines/{script}", env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new(&python).arg(script).arg(&path).output().map_err(|e| format!("{python}: {e}"))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(err.lines().last().unwrap_or("failed").to_string());
    }
    String::from_utf8_lossy(&out.stdout).lines().map(|line| serde_json::from_str(line).map_err(|e| format!("{e}: {line}"))).collect()
}

fn main() {
    let mut steps = 20_000usize;
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--steps") {
        steps = args.get(i + 1).and_then(|s| s.parse().ok()).expect("--steps N");
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../worlds/scenarios/brace.toml");
    let base = Setup::load(path).unwrap();
    let with = |a: Articulation| {
        let mut l = base.loaded();
        l.scenario.physics.articulation = a;
        Setup::plan(l).unwrap()
    };
    let (one, limbs) = (with(Articulation::Robot), with(Articulation::Limbs));
    let _warm = measure(&limbs, steps / 10);
    let (m_one, mut run_one) = measure(&one, steps);
    let (m_limbs, mut run) = measure(&limbs, steps);
    let stages_one = stages(&mut run_one, steps / 4);
    let stages_limbs = stages(&mut run, steps / 4);

    let dir = std::env::temp_dir().join(format!("chimney-engines-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (urdf, _) = sim::structure::flexed_urdf(&base.robot);
    let urdf_path = dir.join("robot.urdf");
    std::fs::write(&urdf_path, urdf_rs::write_to_string(&urdf).unwrap()).unwrap();
    let task = task_json(&limbs, &run, &urdf_path, steps);
    let mj = engine("mujoco_brace.py", &task, &dir);
    let pb = engine("pybullet_brace.py", &task, &dir);
    if std::env::var_os("CHIMNEY_KEEP_TASK").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    } else {
        println!("task kept in {}", dir.display());
    }

    let dt = base.scenario.physics.dt;
    println!("braced SiLVIA (18 servos, 6 feet on 2 walls), dt = {} ms, {} steps, one thread, physics only", dt * 1e3, steps);
    let row = |name: &str, m: &Measured| {
        println!("  {name:<34} {:8.0} steps/s ({:5.1}x real time)  normal force {:6.1} N  creep {:.4} mm/s", m.steps_per_s, m.steps_per_s * dt, m.normal_force, m.creep_speed * 1e3);
    };
    row("chimney, articulation = robot", &m_one);
    row("chimney, articulation = limbs", &m_limbs);
    println!("  limbs / robot: {:.2}x", m_limbs.steps_per_s / m_one.steps_per_s);
    println!("  rapier's counters, robot: {stages_one}");
    println!("  rapier's counters, limbs: {stages_limbs}");
    match mj {
        Ok(variants) => {
            for (k, v) in variants.iter().enumerate() {
                let m = Measured {
                    steps_per_s: v["steps_per_s"].as_f64().unwrap_or(f64::NAN),
                    normal_force: v["normal_force"].as_f64().unwrap_or(f64::NAN),
                    creep_speed: v["creep_speed"].as_f64().unwrap_or(f64::NAN),
                };
                row(v["engine"].as_str().unwrap_or("mujoco"), &m);
                if k == 0 {
                    // The comparison that holds the brace as chimney does (no creep).
                    println!(
                        "  chimney / MuJoCo (holding): robot {:.2}x, limbs {:.2}x the steps/s (goal >= 1: {}); normal force {:+.2} % of MuJoCo's",
                        m_one.steps_per_s / m.steps_per_s,
                        m_limbs.steps_per_s / m.steps_per_s,
                        if m_limbs.steps_per_s.max(m_one.steps_per_s) >= m.steps_per_s { "met" } else { "NOT met" },
                        (m_one.normal_force / m.normal_force - 1.0) * 100.0
                    );
                }
            }
        }
        Err(e) => println!("  MuJoCo: not measured ({e}; `pip install mujoco` into CHIMNEY_PYTHON's environment)"),
    }
    match pb {
        Ok(variants) => {
            for v in &variants {
                let m = Measured {
                    steps_per_s: v["steps_per_s"].as_f64().unwrap_or(f64::NAN),
                    normal_force: v["normal_force"].as_f64().unwrap_or(f64::NAN),
                    creep_speed: v["creep_speed"].as_f64().unwrap_or(f64::NAN),
                };
                row(v["engine"].as_str().unwrap_or("pybullet"), &m);
                println!("    (with the servo law in Python each step: {:.0} steps/s)", v["loop_steps_per_s"].as_f64().unwrap_or(f64::NAN));
                println!(
                    "  chimney / PyBullet: robot {:.2}x, limbs {:.2}x the steps/s (bar >= 1: {})",
                    m_one.steps_per_s / m.steps_per_s,
                    m_limbs.steps_per_s / m.steps_per_s,
                    if m_limbs.steps_per_s.max(m_one.steps_per_s) >= m.steps_per_s { "met" } else { "NOT met" }
                );
            }
        }
        Err(e) => println!("  PyBullet: not measured ({e}; `pip install pybullet` into CHIMNEY_PYTHON's environment)"),
    }
}
