//! Closed linkages (issue #12 item 2): SCALER's 5-bar legs and a 5-bar leg these tests
//! build with other dimensions, through robot.toml loop closures and passive joints.
//! Forward kinematics closes the loops, the foot Jacobian in the actuated coordinates
//! equals finite differences through the linkage, inverse kinematics round-trips,
//! gravity's torque on the servos is the gradient of the potential energy of every link
//! (the loop's too), and bad loop descriptions are clear errors naming the field.

use nalgebra::{DMatrix, Point3, Vector3};
use robots::{LegKinematics, RobotModel};
use std::path::{Path, PathBuf};

use worlds::SplitMix64 as Rng;

fn scaler() -> RobotModel {
    RobotModel::load(robots::find_robot("scaler", Path::new(".")).unwrap()).unwrap()
}

/// A one-leg robot whose leg is a 5-bar of other dimensions than SCALER's: pivots side by
/// side (not above each other), a foot beyond the closure on the straight line of link E,
/// its cranks about −y, and the URDF's zero not assembled (the loader closes it).
fn generated(dir: &Path, extra_toml: &str, loops: &str) -> Result<RobotModel, robots::RobotError> {
    let urdf = r#"<?xml version="1.0"?>
<robot name="fivebar">
  <link name="base"><inertial><mass value="1.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="hip"><inertial><origin xyz="0 0 -0.02"/><mass value="0.3"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>
  <link name="a"><inertial><origin xyz="0.03 0 -0.03"/><mass value="0.05"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="4e-5" iyz="0" izz="2e-5"/></inertial></link>
  <link name="b"><inertial><origin xyz="-0.045 0 -0.07"/><mass value="0.06"/><inertia ixx="5e-5" ixy="0" ixz="0" iyy="6e-5" iyz="0" izz="1e-5"/></inertial></link>
  <link name="f"><inertial><origin xyz="-0.03 0 -0.03"/><mass value="0.05"/><inertia ixx="2e-5" ixy="0" ixz="0" iyy="4e-5" iyz="0" izz="2e-5"/></inertial></link>
  <link name="e"><inertial><origin xyz="0.09 0 -0.105"/><mass value="0.12"/><inertia ixx="2e-4" ixy="0" ixz="0" iyy="2.4e-4" iyz="0" izz="4e-5"/></inertial>
    <collision name="toe"><origin xyz="0.18 0 -0.21"/><geometry><sphere radius="0.015"/></geometry></collision></link>
  <joint name="yaw" type="revolute"><parent link="base"/><child link="hip"/><origin xyz="0.1 0.05 0" rpy="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="5"/></joint>
  <joint name="left" type="revolute"><parent link="hip"/><child link="a"/><origin xyz="0.03 0 -0.05"/><axis xyz="0 -1 0"/><limit lower="-1.5" upper="1.5" effort="5" velocity="5"/></joint>
  <joint name="knee_b" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0.06 0 -0.06"/><axis xyz="0 -1 0"/></joint>
  <joint name="right" type="revolute"><parent link="hip"/><child link="f"/><origin xyz="-0.03 0 -0.05"/><axis xyz="0 -1 0"/><limit lower="-1.5" upper="1.5" effort="5" velocity="5"/></joint>
  <joint name="knee_e" type="continuous"><parent link="f"/><child link="e"/><origin xyz="-0.06 0 -0.06"/><axis xyz="0 -1 0"/></joint>
</robot>
"#;
    // Closure: b's point (-0.09, 0, -0.14) and e's (0.12, 0, -0.14) are 3 cm apart at
    // zero (couplers of 166 and 184 mm); the loader turns the passive knees to close it.
    std::fs::write(dir.join("fivebar.urdf"), urdf).unwrap();
    let toml = format!(
        r#"name = "five-bar"
urdf = "fivebar.urdf"
body_link = "base"
[servo_models.servo]
law = {{ stiffness = 30.0, damping = 0.5, torque_limit = 5.0 }}
[[legs]]
name = "L"
joints = ["yaw", "right", "left"]
passive = ["knee_e", "knee_b"]
foot = "toe"
foot_link = "e"
rest = [0.0, 0.0, 0.0]
{loops}
[joints.yaw]
servo = "servo"
ids = [1]
torque_limit = 5.0
limits = [-1.0, 1.0]
[joints.left]
servo = "servo"
ids = [2]
torque_limit = 5.0
limits = [-1.5, 1.5]
[joints.right]
servo = "servo"
ids = [3]
torque_limit = 5.0
limits = [-1.5, 1.5]
{extra_toml}"#
    );
    std::fs::write(dir.join("robot.toml"), toml).unwrap();
    RobotModel::load(dir.join("robot.toml"))
}

const GENERATED_LOOP: &str = r#"loops = [{ links = ["b", "e"], points = [[-0.09, 0.0, -0.14], [0.12, 0.0, -0.14]] }]"#;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("chimney-linkage-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The planar closed form (`robots::linkage::Planar`, a 5-bar's circle intersection)
/// equals Gauss-Newton's assembly at `n` random postures the linkage closes at, and its
/// actuation map (from the circles' frames) the general one at the closed posture.
fn closed_form_is_the_general_one(name: &str, leg: &LegKinematics, n: usize, seed: u64) {
    let link = leg.linkage.as_ref().unwrap();
    assert!(link.planar.is_some(), "{name}: a planar loop");
    let mut rng = Rng(seed);
    let (mut worst, mut worst_map, mut done) = (0.0f64, 0.0f64, 0);
    while done < n {
        let a: Vec<f64> = leg.limits.iter().zip(&leg.reference).map(|(l, r)| ((r - 0.6).max(l[0])) + rng.unit() * ((r + 0.6).min(l[1]) - (r - 0.6).max(l[0]))).collect();
        let (Some(fast), Some(general)) = (link.assemble(&a), link.assemble_general(&a)) else { continue };
        worst = worst.max(fast.iter().zip(&general).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max));
        let map = &link.assembly(&a).unwrap().1;
        worst_map = worst_map.max((map - link.actuation(&general)).abs().max());
        done += 1;
    }
    println!("{name}: the closed form within {worst:.1e} rad of Gauss-Newton at {n} postures, its actuation map within {worst_map:.1e}");
    assert!(worst < 1e-9, "{name}: closed form {worst} rad off");
    assert!(worst_map < 1e-8, "{name}: the closed form's actuation map {worst_map} off");
}

/// The leg's loops close, its Jacobian equals finite differences of the foot through the
/// linkage, IK round-trips, and gravity's torque is the potential's gradient, at `n`
/// random postures inside 80 % of the limits that the linkage can assemble.
fn check(name: &str, leg: &LegKinematics, n: usize, seed: u64) {
    check_closing(name, leg, n, seed, 1e-11);
}

/// [`check`] with the loops closed to `gap` (m).
fn check_closing(name: &str, leg: &LegKinematics, n: usize, seed: u64, gap: f64) {
    let link = leg.linkage.as_ref().expect("a closed linkage");
    let mut rng = Rng(seed);
    let (mut tried, mut done) = (0, 0);
    let (mut worst_j, mut worst_g, mut worst_ik): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let mut worst_w: f64 = 0.0;
    let g = Vector3::new(0.3, -1.1, -9.81);
    while done < n {
        tried += 1;
        assert!(tried < 20 * n, "{name}: the linkage assembles at {done} of {tried} postures");
        let q: Vec<f64> = leg.limits.iter().zip(&leg.reference).map(|(l, r)| {
            let (lo, hi) = ((r - 0.6).max(l[0]), (r + 0.6).min(l[1]));
            lo + (0.1 + 0.8 * rng.unit()) * (hi - lo)
        }).collect();
        let Some(u) = link.assemble(&q) else { continue };
        assert!(link.residual(&u).norm() < gap, "{name}: the loops are open by {} m at {q:?}", link.residual(&u).norm());
        // The Jacobian against central differences of the foot through the linkage.
        let h = 1e-6;
        let fr = leg.frames(&q);
        let j = leg.point_jacobian(&fr, &fr.foot_center, usize::MAX);
        let w = leg.angular_jacobian(&fr, usize::MAX);
        let mut fd = DMatrix::zeros(3, q.len());
        let potential = |q: &[f64]| -> f64 { leg.mass_points(q).iter().map(|(m, c)| -m * g.dot(&c.coords)).sum() };
        let tau = leg.gravity_torque(&q, &g);
        for k in 0..q.len() {
            let (mut a, mut b) = (q.clone(), q.clone());
            a[k] += h;
            b[k] -= h;
            let d = (leg.foot_center(&a) - leg.foot_center(&b)) / (2.0 * h);
            fd.set_column(k, &d);
            // The foot link's axes turn as ω × v.
            let (ra, rb) = (leg.frames(&a).foot_link.rotation, leg.frames(&b).foot_link.rotation);
            for v in [Vector3::x(), Vector3::y(), Vector3::z()] {
                let dv = (ra * v - rb * v) / (2.0 * h);
                worst_w = worst_w.max((dv - w.column(k).cross(&(fr.foot_link.rotation * v))).abs().max());
            }
            let generalized = -(potential(&a) - potential(&b)) / (2.0 * h);
            worst_g = worst_g.max((generalized - tau[k]).abs());
        }
        worst_j = worst_j.max((DMatrix::from_column_slice(3, q.len(), j.as_slice()) - &fd).abs().max());
        // IK from the reference back to this foot position.
        let target = leg.foot_center(&q);
        let sol = leg.inverse(&target).unwrap_or_else(|e| panic!("{name}: {e} at {q:?}"));
        worst_ik = worst_ik.max((leg.foot_center(&sol) - target).norm());
        for (v, l) in sol.iter().zip(&leg.limits) {
            assert!(*v >= l[0] - 1e-12 && *v <= l[1] + 1e-12, "{name}: IK left the limits: {sol:?}");
        }
        done += 1;
    }
    println!("{name}: {n} postures ({tried} drawn): Jacobian within {worst_j:.1e} m/rad of finite differences, angular {worst_w:.1e}, gravity within {worst_g:.1e} N·m of the potential's gradient, IK within {worst_ik:.1e} m");
    // Central differences with h = 1e-6 through a Newton-closed linkage (closed to 1e-12 m;
    // a linkage that keeps a gap `gap` is smooth only to about ten times it).
    let tolerance = 1e-6 + 10.0 * gap;
    assert!(worst_j < tolerance, "{name}: Jacobian off finite differences by {worst_j}");
    assert!(worst_w < 10.0 * tolerance, "{name}: angular Jacobian off finite differences by {worst_w}");
    assert!(worst_g < tolerance, "{name}: gravity torque off the potential's gradient by {worst_g}");
    assert!(worst_ik < 1e-7, "{name}: IK missed by {worst_ik} m");
}

#[test]
fn scaler_walking_matches_table_3_2_and_its_5_bar_legs_close() {
    let r = scaler();
    assert!((r.total_mass - 6.3).abs() < 1e-9, "Table 3.2: 6.3 kg, got {}", r.total_mass);
    assert!((r.body_inertial().0 - 2.5).abs() < 1e-9);
    assert_eq!((r.legs.len(), r.joints.len()), (4, 12));
    for leg in &r.legs {
        let link = leg.kinematics.linkage.as_ref().expect("5-bar");
        assert_eq!(link.passive.len(), 2);
        let leg_mass: f64 = leg.kinematics.mass_points(&leg.rest).iter().map(|m| m.0).sum();
        assert!((leg_mass - 0.95).abs() < 1e-9, "{}: a leg of {leg_mass} kg (Table 3.2: 0.95)", leg.name);
    }
    // Paired XM430-W350s: 9.6 N·m a pair at 14.8 V (Table 3.2: 10 N·m).
    assert!(r.joints.iter().all(|j| j.model_number == Some(1020) && j.ids.len() == 2 && (j.law.torque_max - 9.6).abs() < 1e-9));
    for leg in &r.legs {
        check(&leg.name, &leg.kinematics, 20, 7);
        closed_form_is_the_general_one(&leg.name, &leg.kinematics, 50, 17);
    }
}

#[test]
fn scaler_climbing_matches_table_3_2_and_its_limbs_close() {
    let r = RobotModel::load(robots::find_robot("scaler/climbing", Path::new(".")).unwrap()).unwrap();
    // Table 3.2: 8.8 kg, a leg 1.57 kg (8.78 kg in the model: 2.5 kg of body and
    // parallelogram, four legs of 1.57 kg).
    assert!((r.total_mass - 8.78).abs() < 1e-9, "{}", r.total_mass);
    assert_eq!((r.legs.len(), r.body_joints.len()), (4, 1));
    let parts: f64 = r.body_parts.iter().map(|p| p.0).sum();
    assert!((r.body_inertial().0 + parts - 2.5).abs() < 1e-9, "body {} + parts {parts}", r.body_inertial().0);
    for leg in &r.legs {
        // 7 DoF a limb: the 3 of walking, the 3 of the wrist (these six its kinematics'),
        // and the gripper's finger, which the leg carries.
        assert_eq!(leg.kinematics.dof(), 6);
        assert!(r.joint_index(&format!("{}_finger", leg.name)).is_some());
        let mass: f64 = leg.kinematics.mass_points(&leg.rest).iter().map(|m| m.0).sum();
        assert!((mass - 1.57).abs() < 1e-9, "{}: {mass} kg", leg.name);
        check(&leg.name, &leg.kinematics, 15, 5);
        closed_form_is_the_general_one(&leg.name, &leg.kinematics, 20, 19);
    }
    // A force/torque sensor at each wrist, carrying the wrist's last link, the gripper
    // and its finger.
    assert_eq!(r.ft_sensors.len(), 4);
    assert_eq!(r.ft_sensors[0].carries, ["LF_wrist3", "LF_gripper", "LF_finger"]);
}

#[test]
fn a_generated_5_bar_leg_closes_from_an_unassembled_zero() {
    let dir = temp("generated");
    let r = generated(&dir, "", GENERATED_LOOP).unwrap();
    let leg = &r.legs[0].kinematics;
    let link = leg.linkage.as_ref().unwrap();
    assert_eq!(link.coordinates, ["yaw", "right", "knee_e", "left", "knee_b"]);
    // The URDF's zero is open; the loader closed it at the reference.
    assert!(link.residual(&[0.0; 5]).norm() > 0.01);
    assert!(link.residual(&link.reference).norm() < 1e-12);
    check("generated", leg, 30, 11);
    closed_form_is_the_general_one("generated", leg, 50, 13);
}

/// Stiffness through the linkage: the compliance `J K⁻¹ Jᵀ` (eq 4.7) with `J` through the
/// 5-bar gives the foot displacement of the linkage under a foot force, computed here
/// independently by minimising the springs' energy minus the force's work over the
/// actuated angles (the servos the only springs).
#[test]
fn the_servos_stiffness_maps_through_the_linkage_to_the_foot() {
    let r = scaler();
    let leg = &r.legs[0];
    let kin = &leg.kinematics;
    let k = r.leg_joint_stiffness(0);
    let q0 = vec![0.1, 0.2, -0.15];
    let toward = -Vector3::z();
    let j = kin.contact_jacobian(&q0, &toward);
    let kinv = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(3, k.iter().map(|v| 1.0 / v)));
    let jd = DMatrix::from_column_slice(3, 3, j.as_slice());
    let c = &jd * kinv * jd.transpose();
    // A small force; the linear model holds to second order.
    let f = Vector3::new(0.3, -0.2, 0.5);
    let predicted = &c * nalgebra::DVector::from_column_slice(f.as_slice());
    // Energy minimum: Newton on q with springs k about q0 and the force at the contact.
    let mut q = q0.clone();
    // The contact is a material point of the foot (the Jacobian's point).
    let material = kin.frames(&q0).foot_link.inverse() * kin.contact_point(&q0, &toward);
    let p = |q: &[f64]| kin.frames(q).foot_link * material;
    for _ in 0..20 {
        let jq = kin.contact_jacobian(&q, &toward);
        let grad: Vec<f64> = (0..3).map(|i| k[i] * (q[i] - q0[i]) - (jq.column(i).dot(&f))).collect();
        let hess = DMatrix::from_fn(3, 3, |a, b| if a == b { k[a] } else { 0.0 });
        let dq = hess.lu().solve(&nalgebra::DVector::from_vec(grad)).unwrap();
        for i in 0..3 {
            q[i] -= dq[i];
        }
    }
    let moved = p(&q) - p(&q0);
    let err = (moved - Vector3::new(predicted[0], predicted[1], predicted[2])).norm() / moved.norm();
    println!("foot moved {:.3e} m, the compliance model {:.3e} m: {:.2} % apart", moved.norm(), predicted.norm(), 100.0 * err);
    assert!(err < 0.01, "compliance through the linkage off by {:.2} %", 100.0 * err);
}

#[test]
fn bad_loops_are_clear_errors_naming_the_field() {
    let dir = temp("bad");
    let cases: [(&str, &str, &[&str]); 6] = [
        (r#"loops = [{ links = ["b", "nowhere"] }]"#, "", &["legs[0] (L).loops[0].links", "nowhere"]),
        (r#"loops = [{ links = ["b", "b"] }]"#, "", &["loops[0].links", "twice"]),
        (r#"loops = [{ links = ["b", "e"], points = [[-0.09, 0.0, -0.14], [0.12, 0.0, -0.14]], axis = [0.0, 0.0, 0.0] }]"#, "", &["loops[0].axis"]),
        // Points 1 m apart: the loop cannot close.
        (r#"loops = [{ links = ["b", "e"], points = [[0.91, 0.0, -0.14], [0.12, 0.0, -0.14]] }]"#, "", &["legs[0] (L).loops", "cannot close"]),
        // A passive joint with a servo too.
        (GENERATED_LOOP, "[joints.knee_b]\nservo = \"servo\"\nids = [9]\ntorque_limit = 5.0\nlimits = [-1.0, 1.0]\n", &["legs[0] (L).passive", "knee_b", "actuated or passive"]),
        // No loop: the passive joints would swing.
        ("", "", &["legs[0] (L).passive", "loop closures"]),
    ];
    for (loops, extra, want) in cases {
        let e = generated(&dir, extra, loops).expect_err(loops);
        let msg = e.to_string();
        assert!(msg.contains("robot.toml"), "{msg}");
        for w in want {
            assert!(msg.contains(w), "{loops}: `{w}` not in: {msg}");
        }
    }
    // A loop that leaves a passive joint free: closing `b` on the hip holds `knee_b` (and
    // `left` with it), but nothing holds `knee_e`.
    let e = generated(&dir, "", r#"loops = [{ links = ["b", "hip"], points = [[-0.09, 0.0, -0.14], [0.0, 0.0, -0.25]] }]"#).unwrap_err().to_string();
    assert!(e.contains("legs[0] (L).") && e.contains("swing"), "{e}");
    // The wrong actuated order names the expected one.
    let toml_dir = temp("order");
    generated(&toml_dir, "", GENERATED_LOOP).unwrap();
    let text = std::fs::read_to_string(toml_dir.join("robot.toml")).unwrap().replace(r#"joints = ["yaw", "right", "left"]"#, r#"joints = ["yaw", "left", "right"]"#);
    std::fs::write(toml_dir.join("robot.toml"), text).unwrap();
    let e = RobotModel::load(toml_dir.join("robot.toml")).unwrap_err().to_string();
    assert!(e.contains("legs[0] (L).joints") && e.contains(r#"["yaw", "right", "left"]"#), "{e}");
    let _ = Point3::<f64>::origin();
}

/// SCALER as ClimbSim models it (../shared/robots/scaler, not written for chimney): its
/// robot.toml, written here. Four 6-DoF limbs, each a 5-bar (passive `B`, `E`, closed
/// where `C_Link_0` meets `C_Link_1`) and a 3-DoF wrist to a gripper whose two fingers
/// slide; the body's own joint (`BodyTopleft_Joint`, two mimic joints following it)
/// between the rear half, the body link, and the front half that carries legs 0 and 1.
fn climbsim_scaler(dir: &Path, invalid_inertia: &str) -> Result<RobotModel, robots::RobotError> {
    let urdf = robots::shared_robots_dir().expect("../shared/robots").join("scaler/scaler.urdf");
    let mut t = format!(
        "name = \"SCALER (ClimbSim)\"\nurdf = {:?}\nbody_link = \"BodyLeft_Link\"\ninvalid_inertia = \"{invalid_inertia}\"\nbody_joints = [{{ joint = \"BodyTopleft_Joint\" }}]\n\n[servo_models.XM430-W350]\nmodel_number = 1020\nfirmware = \"46\"\nstall_torque = 4.8\nno_load_speed = 5.97\n\n[servo_models.finger]\nlaw = {{ stiffness = 2000.0, damping = 5.0, torque_limit = 20.0 }}\n\n",
        urdf.display().to_string()
    );
    let mut joints = String::new();
    let mut id = 1;
    let mut servo = |name: &str, limits: [f64; 2], joints: &mut String| {
        joints.push_str(&format!("[joints.{name}]\nservo = \"XM430-W350\"\nids = [{id}, {}]\np_gain = 800\ntorque_limit = 9.6\nlimits = [{}, {}]\n\n", id + 1, limits[0], limits[1]));
        id += 2;
    };
    servo("BodyTopleft_Joint", [-0.5, 0.5], &mut joints);
    for i in 0..4 {
        t += &format!(
            "[[legs]]\nname = \"leg{i}\"\njoints = [\"Shoulder_Joint{i}\", \"F_Joint{i}\", \"wrist1_Joint{i}\", \"wrist2_Joint{i}\", \"wrist3_Joint{i}\", \"A_Joint{i}\"]\npassive = [\"E_Joint{i}\", \"B_Joint{i}\"]\nfoot = \"gripper{i}\"\nfoot_link = \"fk_gripper{i}_link\"\nfoot_point = [0.0, 0.0, 0.0]\nfoot_radius = 0.01\nloops = [{{ links = [\"C_Link{i}0\", \"C_Link{i}1\"], axis = [0.0, 0.0, 1.0] }}]\n\n"
        );
        for j in ["Shoulder", "F", "A"] {
            servo(&format!("{j}_Joint{i}"), [-1.5, 1.5], &mut joints);
        }
        for w in 1..=3 {
            servo(&format!("wrist{w}_Joint{i}"), [-3.1, 3.1], &mut joints);
        }
        let suffix = if i == 0 { String::new() } else { i.to_string() };
        for (finger, limits) in [("right", [0.01, 0.065]), ("left", [-0.065, -0.01])] {
            joints.push_str(&format!("[joints.base_joint_gripper_{finger}{i}]\nservo = \"finger\"\nids = [{}]\ntorque_limit = 20.0\nlimits = [{}, {}]\n\n", 200 + 2 * i + usize::from(finger == "left"), limits[0], limits[1]));
            let _ = &suffix;
        }
    }
    std::fs::write(dir.join("robot.toml"), t + &joints).unwrap();
    RobotModel::load(dir.join("robot.toml"))
}

#[test]
fn scaler_as_climbsim_models_it_loads_with_its_body_joint_loops_and_grippers() {
    let dir = temp("climbsim");
    // Its inertias as they come are physical (positive definite, triangle inequality).
    let r = climbsim_scaler(&dir, "refuse").unwrap_or_else(|e| panic!("{e}"));
    println!("{}", r.summary());
    assert!(r.repaired_inertias.is_empty());
    assert!((r.total_mass - 3.0807).abs() < 1e-3, "{}", r.total_mass);
    assert_eq!((r.legs.len(), r.joints.len(), r.body_joints.len()), (4, 1 + 4 * 6 + 8, 1));
    // The links the body joint moves (its parallelogram's three links) count in the
    // robot's centre of mass: the whole robot weighs what its URDF's links do.
    let urdf_mass: f64 = r.urdf.links.iter().map(|l| l.inertial.mass.value).sum();
    assert!((r.total_mass - urdf_mass).abs() < 1e-9);
    let parts: f64 = r.body_parts.iter().map(|p| p.0).sum();
    let legs: f64 = r.legs.iter().map(|l| l.kinematics.mass_points(&l.rest).iter().map(|m| m.0).sum::<f64>()).sum();
    let fingers: f64 = r.urdf.links.iter().filter(|l| l.name.contains("finger")).map(|l| l.inertial.mass.value).sum();
    println!("body {:.3} kg, body parts {parts:.3} kg, legs {legs:.3} kg (fingers {fingers:.3} kg with them), total {:.3} kg", r.body_inertial().0, r.total_mass);
    // Every link counted once: the body, what the body joint moves, and the legs with
    // their grippers' fingers.
    assert!((r.body_inertial().0 + parts + legs - r.total_mass).abs() < 1e-9);
    for leg in &r.legs {
        let l = leg.kinematics.linkage.as_ref().expect("a 5-bar");
        assert_eq!((leg.kinematics.dof(), l.passive.len()), (6, 2));
        // Its loops keep a gap (rounded frames): no closed form, Gauss-Newton.
        assert!(l.planar.is_none());
        // Its 5-bars' frames are rounded (CAD export): each keeps a gap of a few
        // micrometres that no passive joint moves.
        println!("{}: gap at rest {:.2e} m", leg.name, l.residual(&l.reference).norm());
        check_closing(&leg.name, &leg.kinematics, 10, 3, robots::linkage::GAP);
    }
}

#[test]
fn a_body_joint_must_be_named_and_actuated() {
    let dir = temp("climbsim-bad");
    climbsim_scaler(&dir, "refuse").unwrap();
    let good = std::fs::read_to_string(dir.join("robot.toml")).unwrap();
    let load = |text: String| {
        std::fs::write(dir.join("robot.toml"), text).unwrap();
        RobotModel::load(dir.join("robot.toml")).map(|_| ()).unwrap_err().to_string()
    };
    // Without it, the front legs' chains move by the body joint too.
    let e = load(good.replace("body_joints = [{ joint = \"BodyTopleft_Joint\" }]\n", ""));
    assert!(e.contains("legs[0] (leg0).joints") && e.contains("BodyTopleft_Joint"), "{e}");
    let e = load(good.replace("joint = \"BodyTopleft_Joint\"", "joint = \"NoSuchJoint\""));
    assert!(e.contains("body_joints[0].joint") && e.contains("NoSuchJoint"), "{e}");
    let e = load(good.replace("body_joints = [{ joint = \"BodyTopleft_Joint\" }]", "body_joints = [{ joint = \"BodyTopleft_Joint\", angle = 2.0 }]"));
    assert!(e.contains("body_joints[0].angle"), "{e}");
}

#[test]
fn a_force_torque_sensor_must_sit_on_a_link_and_beyond_any_loop() {
    let dir = temp("ft-bad");
    let e = generated(&dir, "[[ft_sensors]]\nname = \"x\"\nlink = \"nowhere\"\n", GENERATED_LOOP).unwrap_err().to_string();
    assert!(e.contains("ft_sensors[0].link") && e.contains("nowhere"), "{e}");
    // On link `e`, the closure from `b` would cross it.
    let e = generated(&dir, "[[ft_sensors]]\nname = \"x\"\nlink = \"e\"\n", GENERATED_LOOP).unwrap_err().to_string();
    assert!(e.contains("ft_sensors[0].link") && e.contains("loop closure"), "{e}");
    // On the hip, the whole loop is beyond it: fine.
    let r = generated(&dir, "[[ft_sensors]]\nname = \"x\"\nlink = \"hip\"\n", GENERATED_LOOP).unwrap();
    assert_eq!(r.ft_sensors[0].carries.len(), 5);
}

/// SCALER (climbing) with its body joint at `angle`, from a copy of its robot.toml.
fn scaler_climbing_at(dir: &Path, angle: f64) -> RobotModel {
    let source = Path::new(robots::ROBOTS_DIR).join("scaler");
    let text = std::fs::read_to_string(source.join("climbing.toml")).unwrap();
    let urdf = source.join("scaler_climbing.urdf");
    let shear = source.join("grasp_shear.csv");
    let text = text
        .replace("shear_data = \"grasp_shear.csv\"", &format!("shear_data = {:?}", shear.display().to_string()))
        .replacen("urdf = \"scaler_climbing.urdf\"", &format!("urdf = {:?}", urdf.display().to_string()), 1)
        .replacen("{ joint = \"body_shift\", angle = 0.0 }", &format!("{{ joint = \"body_shift\", angle = {angle:e} }}"), 1);
    let path = dir.join(format!("climbing-{angle:e}.toml"));
    std::fs::write(&path, text).unwrap();
    RobotModel::load(path).unwrap()
}

#[test]
fn a_body_joints_motion_and_load_are_its_kinematics_derivatives() {
    // SCALER's parallelogram body joint (`body_shift` and its two mimics): the motion
    // `robots::body_joint` gives each leg's mount and body part is the derivative of
    // where they are with the joint turned (robot.toml loaded at ±1e-4 rad), and the
    // generalized gravity force on it is minus the derivative of the potential energy.
    let dir = temp("body-joint");
    let r = scaler_climbing_at(&dir, 0.0);
    let h = 1e-4;
    let (up, down) = (scaler_climbing_at(&dir, h), scaler_climbing_at(&dir, -h));
    assert_eq!(r.body_joint_motion.len(), 1);
    let motion = &r.body_joint_motion[0];
    let hanging = motion.legs.iter().filter(|m| m.is_some()).count();
    assert_eq!(hanging, 2, "the front legs hang from the body joint");
    let mut worst: f64 = 0.0;
    for (li, leg) in r.legs.iter().enumerate() {
        let q = &leg.rest;
        let fd = (up.legs[li].kinematics.foot_center(q) - down.legs[li].kinematics.foot_center(q)) / (2.0 * h);
        let said = motion.legs[li].map_or(Vector3::zeros(), |m| m.of(&leg.kinematics.foot_center(q)));
        println!("{}: foot moves {:.5?} m/rad (differences {:.5?})", leg.name, said, fd);
        worst = worst.max((said - fd).norm());
    }
    for (k, ((_, c), m)) in r.body_parts.iter().zip(&motion.parts).enumerate() {
        let fd = (up.body_parts[k].1 - down.body_parts[k].1) / (2.0 * h);
        worst = worst.max((m.unwrap().of(c) - fd).norm());
    }
    // A parallelogram shifts the front sideways: at its bars' 0.1 m length, 0.1 m/rad.
    let front = motion.legs.iter().flatten().next().unwrap().of(&Point3::origin());
    assert!((front.norm() - 0.1).abs() < 0.02, "{front:?}");
    assert!(worst < 1e-6, "motion off the differences by {worst:e} m/rad");
    // Gravity along the shift (the robot on its side): Q = −dV/dθ = M g · dc/dθ.
    let g = Vector3::new(0.0, -9.81, 0.0);
    let q: Vec<f64> = {
        let mut q = vec![0.0; r.joints.len()];
        for leg in &r.legs {
            for (&j, a) in leg.joints.iter().zip(&leg.rest) {
                q[j] = *a;
            }
        }
        q
    };
    let dc = (up.center_of_mass(&q) - down.center_of_mass(&q)) / (2.0 * h);
    let want = r.total_mass * g.dot(&dc);
    let got = r.body_joint_loads(&q, &[], &g)[0];
    println!("gravity on the body joint: {got:.6} N·m, the potential's derivative {want:.6}");
    assert!(want.abs() > 0.1 && (got - want).abs() < 1e-6 * want.abs().max(1.0), "{got} vs {want}");
    // A force on a front foot: its virtual work, f · ∂p/∂θ.
    let li = motion.legs.iter().position(Option::is_some).unwrap();
    let p = r.legs[li].kinematics.foot_center(&r.legs[li].rest);
    let f = Vector3::new(3.0, -20.0, 5.0);
    let with = r.body_joint_loads(&q, &[(li, p, f)], &g)[0];
    let fd = (up.legs[li].kinematics.foot_center(&r.legs[li].rest) - down.legs[li].kinematics.foot_center(&r.legs[li].rest)) / (2.0 * h);
    assert!((with - got - f.dot(&fd)).abs() < 1e-6, "{} vs {}", with - got, f.dot(&fd));
}

#[test]
fn a_gripper_must_end_its_limb_and_carry_its_finger() {
    let dir = temp("grippers-bad");
    let good = scaler_climbing_at(&dir, 0.0);
    assert_eq!(good.grippers.len(), 4);
    let g = &good.grippers[0];
    assert!(good.legs[g.leg].name == "LF" && good.joints[g.finger].name == "LF_finger" && g.closed == 0.0 && g.open == 0.03);
    let text = std::fs::read_to_string(dir.join("climbing-0e0.toml")).unwrap();
    let load = |from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        let path = dir.join("bad.toml");
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
        RobotModel::load(&path).map(|_| ()).unwrap_err().to_string()
    };
    let e = load("leg = \"LF\"\nfinger", "leg = \"XX\"\nfinger");
    assert!(e.contains("bad.toml") && e.contains("grippers[0].leg") && e.contains("no limb `XX`"), "{e}");
    let e = load("finger = \"LF_finger\"", "finger = \"LF_wrist1\"");
    assert!(e.contains("grippers[0].finger") && e.contains("not a finger"), "{e}");
    let e = load("finger = \"LF_finger\"", "finger = \"RF_finger\"");
    assert!(e.contains("grippers[0].finger") && e.contains("not carried by limb `LF`"), "{e}");
    let e = load("finger = \"LF_finger\"", "finger = \"LF_thumb\"");
    assert!(e.contains("grippers[0].finger") && e.contains("no servo"), "{e}");
    let e = load("closed = 0.0\nopen = 0.03", "closed = 0.5\nopen = 0.03");
    assert!(e.contains("grippers[0].closed") && e.contains("outside"), "{e}");
    let e = load("approach = [0.3845, 0.0, -0.9231]", "approach = [0.0, 0.0, 0.0]");
    assert!(e.contains("grippers[0].approach"), "{e}");
    let e = load("leg = \"RF\"\nfinger", "leg = \"LF\"\nfinger");
    assert!(e.contains("grippers[1].leg") && e.contains("has a gripper already"), "{e}");
    assert_eq!(g.pull_off, 40.0, "SCALER's gripper pinches its hold");
    let e = load("pull_off = 40.0", "pull_off = -1.0");
    assert!(e.contains("grippers[0].pull_off") && e.contains(">= 0"), "{e}");
}
