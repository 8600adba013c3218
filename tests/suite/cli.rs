//! The `chimney` binary: exit codes, JSON output, and clear errors on bad input.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

fn chimney(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_chimney")).args(args).current_dir(common::root()).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Writes a copy of brace.toml into `dir` with `edit` applied, pointing at the shipped world.
fn scenario_copy(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(common::brace()).unwrap();
    let world = common::root().join("worlds/worlds/parallel_walls.toml");
    let text = text.replace("world = \"../worlds/parallel_walls.toml\"", &format!("world = \"{}\"", world.display()));
    let path = dir.join(name);
    std::fs::write(&path, edit(text)).unwrap();
    path.to_str().unwrap().to_owned()
}

#[test]
fn run_succeeds_and_writes_the_json_result() {
    let dir = common::scratch("cli-json");
    let json = dir.join("out.json");
    let o = chimney(&["run", "worlds/scenarios/brace.toml", "--duration", "1.5", "--json", json.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("SUCCESS"), "{stdout}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["outcome"]["success"], true);
    assert!((v["sim_time"].as_f64().unwrap() - 1.5).abs() < 1e-9);
    assert_eq!(v["feet"].as_array().unwrap().len(), 6);
    assert_eq!(v["joints"].as_array().unwrap().len(), 18);
    // The feet carry the robot: their normal forces are tens of newtons each.
    for f in v["feet"].as_array().unwrap() {
        assert!(f["final_contact"]["normal_force"].as_f64().unwrap() > 10.0, "{f}");
    }
}

#[test]
fn a_failing_scenario_exits_1_with_the_reason() {
    let dir = common::scratch("cli-fail");
    let world = dir.join("slippery.toml");
    std::fs::write(&world, "[chimney]\ndistance = 1.23\nmu = 0.2\n").unwrap();
    let scn = scenario_copy(&dir, "slide.toml", |t| {
        t.lines()
            .map(|l| if l.starts_with("world = ") { format!("world = \"{}\"", world.display()) } else { l.to_owned() })
            .collect::<Vec<_>>()
            .join("\n")
    });
    let o = chimney(&["run", &scn, "--duration", "2"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("FAILURE") && (stdout.contains("Fall") || stdout.contains("Slip")), "{stdout}");
}

#[test]
fn a_missing_field_is_exit_2_naming_file_and_field() {
    let dir = common::scratch("cli-missing");
    let scn = scenario_copy(&dir, "no_duration.toml", |t| t.lines().filter(|l| !l.starts_with("duration")).collect::<Vec<_>>().join("\n"));
    let o = chimney(&["run", &scn]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("no_duration.toml") && e.contains("duration"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn an_unknown_robot_is_exit_2() {
    let dir = common::scratch("cli-robot");
    let scn = scenario_copy(&dir, "robot.toml", |t| t.replace("robot = \"silvia\"", "robot = \"octopod\""));
    let o = chimney(&["run", &scn]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("unknown robot `octopod`") && e.contains("silvia") && e.contains("robot.toml"), "{e}");
}

#[test]
fn a_urdf_link_without_inertia_is_exit_2() {
    let dir = common::scratch("cli-urdf");
    let silvia = Path::new(robots::ROBOTS_DIR).join("silvia");
    let urdf = std::fs::read_to_string(silvia.join("silvia.urdf")).unwrap();
    let start = urdf.find("<link name=\"RR_femur\">").unwrap();
    let i0 = start + urdf[start..].find("<inertial>").unwrap();
    let i1 = i0 + urdf[i0..].find("</inertial>").unwrap() + "</inertial>".len();
    std::fs::write(dir.join("silvia.urdf"), format!("{}{}", &urdf[..i0], &urdf[i1..])).unwrap();
    std::fs::copy(silvia.join("robot.toml"), dir.join("robot.toml")).unwrap();
    let scn = scenario_copy(&dir, "scn.toml", |t| t.replace("robot = \"silvia\"", "robot = \"robot.toml\""));
    let o = chimney(&["run", &scn]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("silvia.urdf") && e.contains("RR_femur") && e.contains("inertial"), "{e}");
}

#[test]
fn bad_flags_and_missing_files_are_exit_2() {
    let o = chimney(&["run", "worlds/scenarios/brace.toml", "--duration", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--duration"));
    let o = chimney(&["run", "worlds/scenarios/brace.toml", "--no-such-flag"]);
    assert_eq!(o.status.code(), Some(2));
    let o = chimney(&["run", "nowhere.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nowhere.toml"));
    let o = chimney(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("Exit codes"));
}

#[test]
fn plan_prints_the_proof_and_exports_the_program() {
    let dir = common::scratch("cli-plan");
    let mps = dir.join("step.mps");
    let json = dir.join("plan.json");
    let o = chimney(&["plan", "worlds/scenarios/climb_step.toml", "--mps", mps.to_str().unwrap(), "--json", json.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("(proven)") && stdout.contains("84 binary") && stdout.contains("73 instants"), "{stdout}");
    let text = std::fs::read_to_string(&mps).unwrap();
    for section in ["ROWS", "COLUMNS", "'INTORG'", "RHS", "BOUNDS", "QUADOBJ", "QCMATRIX", "ENDATA"] {
        assert!(text.contains(section), "MPS lacks {section}");
    }
    // 6 rounds x 6 feet workspace balls, and the path formulation's perspective step
    // costs (rotated cones): one quadratic constraint each.
    let header = text.lines().next().unwrap();
    let rotated: usize = header.split(", ").find(|p| p.ends_with("rotated cones")).and_then(|p| p.split(' ').next()).unwrap().parse().unwrap();
    assert!(header.contains(", 36 cones,") && rotated > 0, "{header}");
    assert_eq!(text.matches("QCMATRIX").count(), 36 + rotated);
    let plan: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(plan["rounds"].as_array().unwrap().len(), 7);
    assert_eq!(plan["solution"]["proven"], true);
    // A scenario whose task is not a climb: exit 2 naming the field.
    let o = chimney(&["plan", "worlds/scenarios/brace.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("brace.toml") && stderr(&o).contains("task"), "{}", stderr(&o));
}

/// A copy of SiLVIA with `edit_urdf` and `edit_toml` applied, and a brace scenario using it;
/// returns chimney's answer to running it.
fn run_edited_robot(dir: &Path, edit_urdf: impl Fn(String) -> String, edit_toml: impl Fn(String) -> String) -> Output {
    let silvia = Path::new(robots::ROBOTS_DIR).join("silvia");
    std::fs::write(dir.join("silvia.urdf"), edit_urdf(std::fs::read_to_string(silvia.join("silvia.urdf")).unwrap())).unwrap();
    std::fs::write(dir.join("robot.toml"), edit_toml(std::fs::read_to_string(silvia.join("robot.toml")).unwrap())).unwrap();
    let scn = scenario_copy(dir, "scn.toml", |t| t.replace("robot = \"silvia\"", "robot = \"robot.toml\""));
    chimney(&["run", &scn, "--duration", "0.1"])
}

/// A change to a file's text.
type Edit = Box<dyn Fn(String) -> String>;

#[test]
fn a_robot_that_cannot_be_is_exit_2_naming_the_element() {
    // (The first femur in the file, LF's, takes each bad inertia.)
    let femur_inertia = "<inertia ixx=\"9e-05\" ixy=\"0\" ixz=\"0\" iyy=\"0.00147094\" iyz=\"0\" izz=\"0.00147094\"/>";
    let cases: Vec<(&str, Edit, Edit, Vec<&str>)> = vec![
        ("NaN inertia", Box::new(move |u: String| u.replacen(femur_inertia, "<inertia ixx=\"NaN\" ixy=\"0\" ixz=\"0\" iyy=\"0.00147094\" iyz=\"0\" izz=\"0.00147094\"/>", 1)), Box::new(|t| t), vec!["silvia.urdf", "LF_femur"]),
        (
            "triangle inequality",
            Box::new(move |u: String| u.replacen(femur_inertia, "<inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.001\"/>", 1)),
            Box::new(|t| t),
            vec!["silvia.urdf", "LF_femur", "triangle inequality"],
        ),
        (
            "not positive definite",
            Box::new(move |u: String| u.replacen(femur_inertia, "<inertia ixx=\"0.001\" ixy=\"0.002\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.001\"/>", 1)),
            Box::new(|t| t),
            vec!["LF_femur", "positive definite"],
        ),
        ("missing child link", Box::new(|u: String| u.replacen("<child link=\"RR_tibia\"/>", "<child link=\"RR_shin\"/>", 1)), Box::new(|t| t), vec!["silvia.urdf", "joint `RR_tibia`", "RR_shin"]),
        (
            "a link with two parents",
            Box::new(|u: String| u.replacen("</robot>", "<joint name=\"loop\" type=\"fixed\"><parent link=\"RM_femur\"/><child link=\"RR_tibia\"/></joint></robot>", 1)),
            Box::new(|t| t),
            vec!["RR_tibia", "two joints", "loop"],
        ),
        ("baud 0", Box::new(|u| u), Box::new(|t: String| t.replacen("baud = 1000000", "baud = 0", 1)), vec!["robot.toml", "buses.left.baud"]),
        ("unknown model", Box::new(|u| u), Box::new(|t: String| t.replacen("model_number = 321", "model_number = 999", 1)), vec!["robot.toml", "servo_models.MX-106.model_number", "999"]),
        ("a negative law stiffness", Box::new(|u| u), Box::new(|t: String| {
                let a = t.find("model_number = 321").unwrap();
                let b = a + t[a..].find("stall_current").unwrap();
                format!("{}law = {{ stiffness = -1.0, damping = 1.0, torque_limit = 25.0 }}\n{}", &t[..a], &t[b..])
            }), vec!["robot.toml", "servo_models.MX-106.law.stiffness"]),
        ("a foot point without a radius", Box::new(|u| u), Box::new(|t: String| t.replacen("foot = \"LF_foot\"", "foot = \"LF_toe\"\nfoot_point = [0.3, 0.0, 0.0]", 1)), vec!["robot.toml", "legs[0] (LF).foot_point"]),
        ("an unknown inertia policy", Box::new(|u| u), Box::new(|t: String| t.replacen("body_link = \"body\"", "body_link = \"body\"\ninvalid_inertia = \"maybe\"", 1)), vec!["robot.toml", "invalid_inertia"]),
        // A leg lists the joints its chain moves by, all of them, in order.
        ("a leg short of a joint", Box::new(|u| u), Box::new(|t: String| t.replacen(r#"joints = ["LF_coxa", "LF_femur", "LF_tibia"]"#, r#"joints = ["LF_coxa", "LF_femur"]"#, 1)), vec!["robot.toml", "legs[0] (LF).joints", "LF_tibia"]),
        // An actuator is a Dynamixel or a law, not both; a law has no P gain register.
        ("a Dynamixel with a law", Box::new(|u| u), Box::new(|t: String| t.replacen("stall_current = 5.2", "stall_current = 5.2\nlaw = { stiffness = 100.0, damping = 1.0, torque_limit = 25.0 }", 1)), vec!["robot.toml", "servo_models.MX-106.law", "model_number"]),
        (
            "a law actuator given a P gain",
            Box::new(|u| u),
            Box::new(|t: String| {
                let a = t.find("model_number = 321").unwrap();
                let b = a + t[a..].find("stall_current").unwrap();
                format!("{}law = {{ stiffness = 100.0, damping = 1.0, torque_limit = 25.0 }}\n{}", &t[..a], &t[b..])
            }),
            vec!["robot.toml", "joints.LF_coxa.p_gain", "not a Dynamixel"],
        ),
        // Bare frames (no <inertial>) are allowed, but not moved alone nor as the body.
        (
            "a moving bare link",
            Box::new(|u: String| {
                let start = u.find("<link name=\"LF_tibia\">").unwrap();
                let i0 = start + u[start..].find("<inertial>").unwrap();
                let i1 = i0 + u[i0..].find("</inertial>").unwrap() + "</inertial>".len();
                format!("{}{}", &u[..i0], &u[i1..])
            }),
            Box::new(|t| t),
            vec!["silvia.urdf", "joint `LF_tibia`", "no mass"],
        ),
        (
            "a bare body link",
            Box::new(|u: String| u.replacen("</robot>", "<link name=\"frame\"/><joint name=\"frame\" type=\"fixed\"><parent link=\"body\"/><child link=\"frame\"/></joint></robot>", 1)),
            Box::new(|t: String| t.replacen("body_link = \"body\"", "body_link = \"frame\"", 1)),
            vec!["robot.toml", "body_link", "bare frame"],
        ),
        // Link flexures ([[structure]]): the first entry is LF_femur's.
        ("flexure on no leg", Box::new(|u| u), Box::new(|t: String| t.replacen("\nlink = \"LF_femur\"", "\nlink = \"body\"", 1)), vec!["robot.toml", "structure[0].link", "body"]),
        ("two flexures on a link", Box::new(|u| u), Box::new(|t: String| t.replacen("\nlink = \"LF_tibia\"", "\nlink = \"LF_femur\"", 1)), vec!["robot.toml", "structure[1].link", "already has a flexure"]),
        ("zero flexure axis", Box::new(|u| u), Box::new(|t: String| t.replacen("axis = [0.0, 1.0, 0.0]", "axis = [0.0, 0.0, 0.0]", 1)), vec!["robot.toml", "structure[0].axis"]),
        ("negative flexure stiffness", Box::new(|u| u), Box::new(|t: String| t.replacen("stiffness = 99.0", "stiffness = -99.0", 1)), vec!["robot.toml", "structure[0].stiffness"]),
        ("NaN flexure point", Box::new(|u| u), Box::new(|t: String| t.replacen("at = [0.0975, 0.0, 0.0]", "at = [nan, 0.0, 0.0]", 1)), vec!["robot.toml", "structure[0].at"]),
        ("a loop closure naming a missing link", Box::new(|u| u), Box::new(|t: String| t.replacen("foot_link = \"LF_tibia\"", "foot_link = \"LF_tibia\"\nloops = [{ links = [\"LF_femur\", \"LF_hand\"] }]", 1)), vec!["robot.toml", "legs[0] (LF).loops[0].links", "LF_hand"]),
        ("a passive joint no loop fixes", Box::new(|u| u), Box::new(|t: String| t.replacen("foot_link = \"LF_tibia\"", "foot_link = \"LF_tibia\"\npassive = [\"LF_ankle\"]", 1)), vec!["robot.toml", "legs[0] (LF).passive", "LF_ankle"]),
        ("a body joint without a servo", Box::new(|u| u), Box::new(|t: String| t.replacen("body_link = \"body\"", "body_link = \"body\"\nbody_joints = [{ joint = \"waist\" }]", 1)), vec!["robot.toml", "body_joints[0].joint", "waist"]),
        ("a sensor on no link", Box::new(|u| u), Box::new(|t: String| t + "\n[[ft_sensors]]\nname = \"wrist\"\nlink = \"LF_hand\"\n"), vec!["robot.toml", "ft_sensors[0].link", "LF_hand"]),
    ];
    for (what, urdf, toml, words) in cases {
        let dir = common::scratch(&format!("cli-robot-{}", what.replace(' ', "-")));
        let o = run_edited_robot(&dir, urdf, toml);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: {e}");
        assert!(words.iter().all(|w| e.contains(w)) && !e.contains("panicked"), "{what}: {e}");
    }
}

#[test]
fn scenario_values_out_of_range_are_exit_2_naming_the_field() {
    let dir = common::scratch("cli-ranges");
    let climb = std::fs::read_to_string(common::root().join("worlds/scenarios/climb_parallel.toml")).unwrap().replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", common::root().display()));
    let hold_climb = std::fs::read_to_string(common::root().join("worlds/scenarios/scaler_climb.toml"))
        .unwrap()
        .replace("world = \"../worlds/", &format!("world = \"{}/worlds/worlds/", common::root().display()));
    let cases = [
        (scenario_copy(&dir, "g.toml", |t| t + "\n[physics]\ngravity = -9.81\n"), "physics.gravity"),
        (scenario_copy(&dir, "a.toml", |t| t + "\n[physics]\narticulation = \"chain\"\n"), "articulation"),
        (climb.replace("min_normal_force = 15.0", "min_normal_force = -1.0"), "stance.force_plan.min_normal_force"),
        (climb.replace("rounds = 6", "rounds = 100000"), "task.posture.rounds"),
        (climb.replace("[task.posture]", "[task.gait]\nswing = 0.0\n\n[task.posture]"), "task.gait.swing"),
        (scenario_copy(&dir, "f.toml", |t| t + "\n[faults]\npacket_corruption = 2.0\n"), "faults.packet_corruption"),
        (scenario_copy(&dir, "f2.toml", |t| t + "\n[faults]\nlost_status = 0.1\nstart = -1.0\n"), "faults.start"),
        (scenario_copy(&dir, "f3.toml", |t| t + "\n[[faults.servos]]\njoint = \"LF_knee\"\nkind = \"silent\"\nat = 1.0\n"), "faults.servos[0].joint"),
        (scenario_copy(&dir, "f4.toml", |t| t + "\n[[faults.servos]]\njoint = \"LF_femur\"\nid = 99\nkind = \"silent\"\nat = 1.0\n"), "faults.servos[0].id"),
        (scenario_copy(&dir, "f5.toml", |t| t + "\n[[faults.friction_drops]]\nwall = \"north\"\nu = [0.0, 1.0]\nv = [0.0, 1.0]\nmu = 0.1\nat = 1.0\n"), "faults.friction_drops[0].wall"),
        (scenario_copy(&dir, "f6.toml", |t| t + "\n[faults]\nimu_latency = 5.0\n"), "faults.imu_latency"),
        (scenario_copy(&dir, "f7.toml", |t| t + "\n[controller]\nsilent_after = 0\n"), "controller.silent_after"),
        (scenario_copy(&dir, "f8.toml", |t| t + "\n[bus]\nin_loop = false\n\n[faults]\npacket_corruption = 0.01\n"), "faults.packet_corruption"),
        (scenario_copy(&dir, "b1.toml", |t| t + "\n[bus]\nread_timeout = 0.0\n"), "bus.read_timeout"),
        (scenario_copy(&dir, "s1.toml", |t| t.replacen("LF = { wall = \"left\",", "LF = { ground = true,", 1)), "stance.feet.LF.z"),
        (scenario_copy(&dir, "s2.toml", |t| t.replacen("LF = { wall = \"left\",", "LF = { wall = \"left\", ground = true,", 1)), "stance.feet.LF.ground"),
        (scenario_copy(&dir, "s3.toml", |t| t.replacen("LF = { wall = \"left\", x = 0.28, z = -0.12 }", "LF = { hold = \"nowhere\" }", 1)), "stance.feet.LF.hold"),
        (scenario_copy(&dir, "s4.toml", |t| t.replacen("LF = { wall = \"left\",", "LF = { hold = \"h\", wall = \"left\",", 1)), "stance.feet.LF.hold"),
        (scenario_copy(&dir, "g1.toml", |t| t + "\n[grasping]\nreach = 0.0\n"), "grasping"),
        // A climb on holds: a grasp phase shorter than the finger's ramp and the closing
        // time, a negative admittance damping.
        (hold_climb.replace("admittance = 1000.0", "admittance = 1000.0\ngrasp = 0.2"), "task.gait.grasp"),
        (hold_climb.replace("admittance = 1000.0", "admittance = -1.0"), "task.gait.admittance"),
        (climb.replace("[task.posture]", "[task.gait]\nadmittance_limit = 0.0\n\n[task.posture]"), "task.gait.admittance_limit"),
        (climb.replace("rounds = 6", "rounds = 6\nhold_margin = -0.01"), "task.posture.hold_margin"),
        (climb.replace("rounds = 6", "rounds = 6\nw_goal_body = nan"), "task.posture.w_goal_body"),
        // Segments of 0 rounds or more than the climb's; a least adhesion below zero.
        (climb.replace("rounds = 6", "rounds = 6\nsegment_rounds = 0"), "task.posture.segment_rounds"),
        (climb.replace("rounds = 6", "rounds = 6\nsegment_rounds = 7"), "task.posture.segment_rounds"),
        (hold_climb.replace("w_goal_body = 100.0", "w_goal_body = 100.0\nmin_adhesion = -1.0"), "task.posture.min_adhesion"),
        // A payload without a mass, with a box of no size, far from the body.
        (hold_climb.replacen("[physics]", "[payload]\nmass = 0.0\n\n[physics]", 1), "payload.mass"),
        (hold_climb.replacen("[physics]", "[payload]\nmass = 3.0\nsize = [0.1, 0.0, 0.1]\n\n[physics]", 1), "payload.size"),
        (hold_climb.replacen("[physics]", "[payload]\nmass = 3.0\nposition = [0.0, 0.0, -5.0]\n\n[physics]", 1), "payload.position"),
        // The limbs' reachable boxes.
        (climb.clone() + "\n[task.posture.reach]\ngrid = 1\n", "task.posture.reach.grid"),
        (climb.clone() + "\n[task.posture.reach]\nmargin = -0.01\n", "task.posture.reach.margin"),
        (climb.clone() + "\n[task.posture.reach]\nstep = 0.0\n", "task.posture.reach.step"),
        (climb.clone() + "\n[task.posture.reach]\nsize = 1.0\n", "task.posture"),
    ];
    for (k, (text_or_path, field)) in cases.into_iter().enumerate() {
        let path = if text_or_path.ends_with(".toml") {
            text_or_path
        } else {
            let p = dir.join(format!("c{k}.toml"));
            std::fs::write(&p, text_or_path).unwrap();
            p.to_str().unwrap().to_owned()
        };
        let started = std::time::Instant::now();
        let o = chimney(&["run", &path, "--duration", "0.1"]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{field}: {e}");
        assert!(e.contains(field) && !e.contains("panicked"), "{field}: {e}");
        assert!(started.elapsed().as_secs() < 20, "{field}: took {:?}", started.elapsed());
    }
}

/// The same scenario and seed give the same result bytes, ten times over, and a sweep the
/// same results whatever `--jobs`: wall-clock figures are in the timings files only.
#[test]
fn reruns_and_job_counts_give_bit_identical_results() {
    let dir = common::scratch("cli-determinism");
    let mut first: Option<Vec<u8>> = None;
    for k in 0..10 {
        let json = dir.join(format!("r{k}.json"));
        let timings = dir.join(format!("t{k}.json"));
        let o = chimney(&["run", "worlds/scenarios/climb_step.toml", "--duration", "1.0", "--json", json.to_str().unwrap(), "--timings", timings.to_str().unwrap()]);
        assert!(o.status.code() == Some(1), "{}", stderr(&o)); // 1 s is too short to climb
        let bytes = std::fs::read(&json).unwrap();
        match &first {
            None => first = Some(bytes),
            Some(f) => assert!(*f == bytes, "run {k} differs from run 0"),
        }
        let t: serde_json::Value = serde_json::from_slice(&std::fs::read(&timings).unwrap()).unwrap();
        assert!(t["wall_time"].as_f64().unwrap() > 0.0 && t["posture_plan_time"].as_f64().unwrap() > 0.0, "{t}");
    }
    let v: serde_json::Value = serde_json::from_slice(&first.unwrap()).unwrap();
    assert!(v["climb"]["posture_solution"]["nodes"].is_number() && v["climb"]["posture_solution"].get("time").is_none());
    assert!(v["force_plan"].get("solve_time").is_none() && v["climb"].get("force_plan_time").is_none());
    let sweep = common::root().join("worlds/sweeps/alpha_mu.toml");
    let out = |jobs: &str| {
        let d = dir.join(format!("jobs{jobs}"));
        let o = chimney(&["batch", sweep.to_str().unwrap(), "--jobs", jobs, "--max-points", "60", "--out", d.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let mut lines: Vec<String> = std::fs::read_to_string(d.join("results.jsonl")).unwrap().lines().map(str::to_owned).collect();
        lines.sort();
        assert_eq!(std::fs::read_to_string(d.join("timings.jsonl")).unwrap().lines().count(), 60);
        (lines, std::fs::read(d.join("results.csv")).unwrap())
    };
    let (a, b) = (out("1"), out("2"));
    assert_eq!(a.0.len(), 60);
    assert!(a == b, "--jobs 1 and --jobs 2 differ");
}

#[test]
fn robot_describes_a_robot_or_names_what_is_wrong() {
    let out = chimney(&["robot", "silvia"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(text.contains("6 legs, 18 actuated joints") && text.contains("leg RR: 3 joints") && text.contains("simulator: can build it, its servos on the emulated buses"), "{text}");
    let dir = common::scratch("cli-robot");
    let toml = std::fs::read_to_string(common::root().join("robots/silvia/robot.toml")).unwrap().replace("urdf = \"silvia.urdf\"", &format!("urdf = {:?}", common::root().join("robots/silvia/silvia.urdf").display().to_string()));
    let path = dir.join("robot.toml");
    std::fs::write(&path, toml.replacen(r#"joints = ["LF_coxa", "LF_femur", "LF_tibia"]"#, r#"joints = ["LF_coxa", "LF_tibia"]"#, 1)).unwrap();
    let out = chimney(&["robot", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("robot.toml") && err.contains("legs[0] (LF).joints"), "{err}");
    // It loads, but no emulated Dynamixel has model number 999.
    std::fs::write(&path, toml.replacen("model_number = 321", "model_number = 999", 1)).unwrap();
    let out = chimney(&["robot", path.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("cannot build it") && err.contains("servo_models.MX-106.model_number") && err.contains("999"), "{err}");
}

#[test]
fn a_hold_off_its_wall_is_exit_2_naming_the_world_and_the_hold() {
    let dir = common::scratch("cli-hold");
    let world = dir.join("holds.toml");
    let base = std::fs::read_to_string(common::root().join("worlds/worlds/parallel_walls.toml")).unwrap();
    std::fs::write(&world, base + "\n[[holds]]\nname = \"far\"\nwall = \"left\"\nu = 5.0\nv = 0.5\nsize = [0.05, 0.05, 0.03]\nmu = 0.9\n").unwrap();
    let scenario = scenario_copy(&dir, "hold.toml", |t| t.replace(&common::root().join("worlds/worlds/parallel_walls.toml").display().to_string(), &world.display().to_string()));
    let o = chimney(&["run", &scenario]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("holds.toml") && e.contains("holds[0] (far).u/v") && e.contains("outside wall `left`"), "{e}");
}

/// A tube whose cross-section folds in (its walls would stand in the shaft) is exit 2
/// naming the world file, the tube and the corner.
#[test]
fn a_tube_that_folds_in_is_exit_2_naming_the_world_and_the_corner() {
    let dir = common::scratch("cli-tube");
    let world = dir.join("folded.toml");
    let base = std::fs::read_to_string(common::root().join("worlds/worlds/tube.toml")).unwrap();
    std::fs::write(&world, base.replace("[0.15, 0.615],", "[0.15, 0.3],")).unwrap();
    let scenario = std::fs::read_to_string(common::root().join("worlds/scenarios/climb_tube.toml")).unwrap().replace("world = \"../worlds/tube.toml\"", &format!("world = \"{}\"", world.display()));
    let path = dir.join("tube.toml");
    std::fs::write(&path, scenario).unwrap();
    let o = chimney(&["plan", path.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("folded.toml") && e.contains("tubes[0] (shaft).corners") && e.contains("not convex at corner 2"), "{e}");
}

/// Output into a pipe nobody reads (`chimney plan … | head -1` once head has gone) ends
/// the process quietly, not with a panic on the broken pipe.
#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_the_cli_without_a_panic() {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let o = Command::new(env!("CARGO_BIN_EXE_chimney"))
        .args(["plan", "worlds/scenarios/climb_parallel.toml"])
        .current_dir(common::root())
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap();
    let e = stderr(&o);
    assert!(!e.contains("panicked"), "{e}");
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(o.status.signal(), Some(13), "ended by SIGPIPE (13 on Linux): {:?}: {e}", o.status);
}
