//! General limb kinematics from URDF chains (issue #12): forward kinematics against
//! SiLVIA's analytic legs, Jacobians against finite differences, and inverse kinematics
//! round trips, on SiLVIA, on robots these tests build (a quadruped with 2-DoF legs and
//! a hexapod with 4-DoF legs, with fixed joints, joint offsets, a prismatic foot and a
//! mimic joint), and on public URDFs not written for chimney (../shared/robots).

use nalgebra::{DMatrix, Point3};
use robots::chain::{Chain, IkSettings};
use std::path::{Path, PathBuf};

use worlds::SplitMix64 as Rng;

/// Coordinates drawn inside the limits (continuous joints within ±π), away from the
/// limits by 5 % of the range.
fn sample(chain: &Chain, rng: &mut Rng) -> Vec<f64> {
    chain.coordinates().iter().map(|j| {
        let (lo, hi) = (j.limits[0].max(-std::f64::consts::PI), j.limits[1].min(std::f64::consts::PI));
        let m = 0.05 * (hi - lo);
        lo + m + rng.unit() * (hi - lo - 2.0 * m)
    }).collect()
}

fn finite_difference(chain: &Chain, q: &[f64], at: &Point3<f64>) -> DMatrix<f64> {
    let h = 1e-6;
    let mut j = DMatrix::zeros(3, q.len());
    for k in 0..q.len() {
        let (mut a, mut b) = (q.to_vec(), q.to_vec());
        a[k] += h;
        b[k] -= h;
        let d = (chain.point(&a, at) - chain.point(&b, at)) / (2.0 * h);
        for r in 0..3 {
            j[(r, k)] = d[r];
        }
    }
    j
}

/// Jacobian against finite differences and IK round trips at `n` random reachable
/// targets (each from the chain's own forward kinematics), the IK starting from `reference`.
fn check(name: &str, chain: &Chain, at: &Point3<f64>, reference: &[f64], n: usize, seed: u64) {
    let mut rng = Rng(seed);
    let mut worst_j: f64 = 0.0;
    let mut solved = 0;
    for _ in 0..n {
        let q = sample(chain, &mut rng);
        let j = chain.jacobian(&q, at);
        let fd = finite_difference(chain, &q, at);
        worst_j = worst_j.max((&j - &fd).abs().max() / fd.abs().max().max(1e-3));
        // Measured at most 9.6e-10 of the largest entry (central differences, h = 1e-6).
        assert!(worst_j < 2e-9, "{name}: Jacobian off finite differences by {worst_j} at {q:?}:\n{j}\n{fd}");
        let target = chain.point(&q, at);
        let sol = chain.inverse(name, &target, at, reference, &IkSettings::default()).unwrap_or_else(|e| panic!("{name}: {e} (from {q:?})"));
        let miss = (chain.point(&sol, at) - target).norm();
        assert!(miss < 1e-7, "{name}: IK missed by {miss} m");
        for (v, c) in sol.iter().zip(chain.coordinates()) {
            assert!(*v >= c.limits[0] - 1e-12 && *v <= c.limits[1] + 1e-12, "{name}: {} = {v} outside {:?}", c.name, c.limits);
        }
        solved += 1;
    }
    println!("{name}: {} DoF, Jacobian within {worst_j:.1e} of finite differences, {solved}/{n} IK round trips", chain.dof());
    assert!(worst_j < 2e-9, "{name}: Jacobian off finite differences by {worst_j}");
}

fn load(path: &Path) -> urdf_rs::Robot {
    urdf_rs::read_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn silvias_chains_equal_its_analytic_legs() {
    let dir = Path::new(robots::ROBOTS_DIR).join("silvia");
    let robot = robots::RobotModel::load(dir.join("robot.toml")).unwrap();
    let mut rng = Rng(3);
    for leg in &robot.legs {
        let chain = Chain::from_urdf(&robot.urdf, &robot.urdf_path, &robot.body_link, &leg.foot_link).unwrap();
        assert_eq!(chain.dof(), 3);
        let kin = &leg.kinematics;
        let closed = kin.analytic.expect("SiLVIA's legs have the closed form");
        let foot = kin.foot_point;
        for _ in 0..50 {
            let q = sample(&chain, &mut rng);
            // The chain's forward kinematics is the closed form's.
            assert!((chain.point(&q, &foot) - closed.foot_center(&q)).norm() < 1e-12, "{}", leg.name);
            assert!((kin.foot_center(&q) - closed.foot_center(&q)).norm() < 1e-12, "{}", leg.name);
            // The Jacobian is the chain's, and that of the closed form by finite differences.
            let j = kin.point_jacobian(&kin.frames(&q), &kin.foot_center(&q), usize::MAX);
            let h = 1e-6;
            for k in 0..3 {
                let (mut a, mut b) = (q.clone(), q.clone());
                a[k] += h;
                b[k] -= h;
                let col = (closed.foot_center(&a) - closed.foot_center(&b)) / (2.0 * h);
                assert!((j.column(k) - col).norm() < 1e-8, "{} column {k}", leg.name);
            }
        }
        check(&format!("SiLVIA {}", leg.name), &chain, &foot, &leg.rest, 30, 11);
        // The analytic inverse (knee up) is the general one's answer from the rest pose
        // (knee up too): the analytic path may stay as SiLVIA's fast path.
        let mut equal = 0;
        for _ in 0..30 {
            let q = sample(&chain, &mut rng);
            let target = chain.point(&q, &foot);
            let Ok(a) = kin.inverse(&target) else { continue };
            let g = kin.inverse_numerical(&target, &leg.rest).unwrap();
            // The same branch to 1e-4 rad (both meet the target to 1e-9 m; near the straight
            // knee, a singular posture, that leaves the angles a few µrad of play).
            assert!(a.iter().zip(&g).all(|(x, y)| (x - y).abs() < 1e-4), "{}: analytic {a:?}, general {g:?}", leg.name);
            equal += 1;
        }
        assert!(equal >= 10, "{}: only {equal} targets in the analytic branch's reach", leg.name);
    }
}

/// A URDF of `legs` legs, each a chain of `joints` (name, type, origin xyz, rpy, axis,
/// limits) with fixed mounting links, written as a robot description would be.
/// A generated joint: name, URDF type, origin xyz and rpy, axis, limits.
type JointSpec<'a> = (&'a str, &'a str, [f64; 3], [f64; 3], [f64; 3], [f64; 2]);

fn generated(name: &str, legs: &[(&str, [f64; 3], f64)], joints: &[JointSpec], mimic: Option<(&str, &str, f64)>) -> String {
    let inertial = r#"<inertial><origin xyz="0 0 0"/><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>"#;
    let mut s = format!("<robot name=\"{name}\"><link name=\"body\">{inertial}</link>");
    for (leg, at, yaw) in legs {
        s += &format!("<link name=\"{leg}_mount\"/><joint name=\"{leg}_mount\" type=\"fixed\"><origin xyz=\"{} {} {}\" rpy=\"0 0 {yaw}\"/><parent link=\"body\"/><child link=\"{leg}_mount\"/></joint>", at[0], at[1], at[2]);
        let mut parent = format!("{leg}_mount");
        for (jn, ty, xyz, rpy, axis, lim) in joints {
            let child = format!("{leg}_{jn}");
            let m = match mimic {
                Some((j, master, mult)) if j == *jn => format!("<mimic joint=\"{leg}_{master}\" multiplier=\"{mult}\" offset=\"0.1\"/>"),
                _ => String::new(),
            };
            s += &format!(
                "<link name=\"{child}\">{inertial}</link><joint name=\"{leg}_{jn}\" type=\"{ty}\"><origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/><parent link=\"{parent}\"/><child link=\"{child}\"/><axis xyz=\"{} {} {}\"/><limit lower=\"{}\" upper=\"{}\" effort=\"10\" velocity=\"5\"/>{m}</joint>",
                xyz[0], xyz[1], xyz[2], rpy[0], rpy[1], rpy[2], axis[0], axis[1], axis[2], lim[0], lim[1]
            );
            parent = child;
        }
        s += &format!("<link name=\"{leg}_foot\"/><joint name=\"{leg}_foot\" type=\"fixed\"><origin xyz=\"0 0 -0.2\"/><parent link=\"{parent}\"/><child link=\"{leg}_foot\"/></joint>");
    }
    s + "</robot>"
}

#[test]
fn a_quadruped_with_two_joint_legs_the_test_builds() {
    let legs = [("FL", [0.2, 0.1, 0.0], 0.0), ("FR", [0.2, -0.1, 0.0], 0.0), ("HL", [-0.2, 0.1, 0.0], std::f64::consts::PI), ("HR", [-0.2, -0.1, 0.0], std::f64::consts::PI)];
    // Hip pitch with a tilted frame, knee pitch offset along the thigh.
    let joints = [
        ("hip", "revolute", [0.0, 0.05, 0.0], [0.1, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.2, 1.2]),
        ("knee", "revolute", [0.0, 0.0, -0.25], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-2.5, -0.2]),
    ];
    let text = generated("quad2", &legs, &joints, None);
    let urdf = urdf_rs::read_from_string(&text).unwrap();
    for (leg, _, _) in &legs {
        let chain = Chain::from_urdf(&urdf, Path::new("quad2.urdf"), "body", &format!("{leg}_foot")).unwrap();
        assert_eq!(chain.dof(), 2);
        // Two joints reach a curve of the sagittal plane: targets from its own FK.
        check(&format!("quadruped {leg}"), &chain, &Point3::origin(), &[0.0, -1.0], 30, 5);
    }
}

#[test]
fn a_hexapod_with_four_joint_legs_a_prismatic_foot_and_a_mimic_joint() {
    let legs: Vec<(&str, [f64; 3], f64)> = (0..6).map(|i| {
        let a = i as f64 * std::f64::consts::TAU / 6.0;
        (["L1", "L2", "L3", "L4", "L5", "L6"][i], [0.2 * a.cos(), 0.2 * a.sin(), 0.0], a)
    }).collect();
    let joints = [
        ("coxa", "revolute", [0.03, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 1.0]),
        ("femur", "revolute", [0.05, 0.0, 0.0], [1.2, 0.0, 0.0], [0.0, 0.0, -1.0], [-1.5, 1.5]),
        ("tibia", "revolute", [0.12, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [-2.0, 2.0]),
        ("tarsus", "revolute", [0.15, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 1.0]),
    ];
    let text = generated("hex4", &legs, &joints, None);
    let urdf = urdf_rs::read_from_string(&text).unwrap();
    for (leg, _, _) in &legs {
        let chain = Chain::from_urdf(&urdf, Path::new("hex4.urdf"), "body", &format!("{leg}_foot")).unwrap();
        assert_eq!(chain.dof(), 4);
        // Redundant (4 joints, 3 coordinates of the foot): the solution nearest the reference.
        check(&format!("hexapod {leg}"), &chain, &Point3::origin(), &[0.0, 0.3, 0.8, 0.2], 20, 7);
    }
    // The tarsus mimics the tibia (×0.5 + 0.1) and a prismatic foot slides along it.
    let mut joints_m = joints.to_vec();
    joints_m.push(("slide", "prismatic", [0.05, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.04]));
    let text = generated("hex4m", &legs[..1], &joints_m, Some(("tarsus", "tibia", 0.5)));
    let urdf = urdf_rs::read_from_string(&text).unwrap();
    let chain = Chain::from_urdf(&urdf, Path::new("hex4m.urdf"), "body", "L1_foot").unwrap();
    assert_eq!((chain.joints.len(), chain.dof()), (5, 4));
    // The mimic follows: the tarsus at 0.5·tibia + 0.1 is the same pose as the four
    // plain joints with that value.
    let plain = Chain::from_urdf(&urdf_rs::read_from_string(&generated("p", &legs[..1], &joints_m, None)).unwrap(), Path::new("p"), "body", "L1_foot").unwrap();
    let q = [0.2, -0.4, 0.9, 0.02];
    let p_mimic = chain.point(&q, &Point3::origin());
    let p_plain = plain.point(&[0.2, -0.4, 0.9, 0.5 * 0.9 + 0.1, 0.02], &Point3::origin());
    assert!((p_mimic - p_plain).norm() < 1e-12);
    check("hexapod with mimic and prismatic", &chain, &Point3::origin(), &[0.0, 0.3, 0.8, 0.02], 20, 9);
}

/// A public URDF, where the workplace keeps them (`robots::shared_robots_dir`).
fn shared(robot: &str) -> PathBuf {
    robots::shared_robots_dir().expect("a shared/robots folder beside the checkout or at /work/shared (set CHIMNEY_SHARED to the folder holding robots/)").join(robot)
}

/// Real URDFs as they come: fixed joints and mounting links, offsets along joint axes,
/// rotated joint frames, no foot link (PhantomX: a point of the tibia instead).
#[test]
fn public_urdfs_give_working_chains() {
    // (file, robot, root link, tip links, foot point in the tip's frame)
    type Case<'a> = (&'a str, &'a str, &'a str, Vec<&'a str>, Point3<f64>);
    let cases: [Case; 3] = [
        ("go1/go1.urdf", "Go1", "base", vec!["FR_foot", "FL_foot", "RR_foot", "RL_foot"], Point3::origin()),
        ("anymal_c/anymal_c.urdf", "ANYmal C", "base", vec!["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"], Point3::origin()),
        ("phantomx/phantomx.urdf", "PhantomX", "base_link", vec!["tibia_rf", "tibia_rm", "tibia_rr", "tibia_lf", "tibia_lm", "tibia_lr"], Point3::new(0.0, 0.0, -0.1)),
    ];
    for (file, name, root, tips, at) in cases {
        let path = shared(file);
        let urdf = load(&path);
        for tip in tips {
            let chain = Chain::from_urdf(&urdf, &path, root, tip).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(chain.dof(), 3, "{name} {tip}");
            let mid: Vec<f64> = chain.coordinates().iter().map(|j| 0.5 * (j.limits[0].max(-3.0) + j.limits[1].min(3.0))).collect();
            check(&format!("{name} {tip}"), &chain, &at, &mid, 15, 13);
        }
    }
}

#[test]
fn a_chain_that_cannot_be_is_a_clear_error() {
    let legs = [("A", [0.0, 0.0, 0.0], 0.0)];
    let joints = [("j", "revolute", [0.1, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 1.0])];
    let urdf = urdf_rs::read_from_string(&generated("e", &legs, &joints, None)).unwrap();
    let p = Path::new("e.urdf");
    let msg = |r: Result<Chain, robots::RobotError>| r.unwrap_err().to_string();
    assert!(msg(Chain::from_urdf(&urdf, p, "body", "B_foot")).contains("no link `B_foot`"));
    assert!(msg(Chain::from_urdf(&urdf, p, "A_j", "body")).contains("does not hang from"));
    let planar = generated("e", &legs, &[("j", "planar", [0.1, 0.0, 0.0], [0.0; 3], [0.0, 1.0, 0.0], [-1.0, 1.0])], None);
    let e = msg(Chain::from_urdf(&urdf_rs::read_from_string(&planar).unwrap(), p, "body", "A_foot"));
    assert!(e.contains("e.urdf") && e.contains("A_j") && e.contains("Planar"), "{e}");
    // A target beyond the reach: a clear error naming the limb, not a wrong answer.
    let chain = Chain::from_urdf(&urdf, p, "body", "A_foot").unwrap();
    let e = chain.inverse("A", &Point3::new(2.0, 0.0, 0.0), &Point3::origin(), &[0.0], &IkSettings::default()).unwrap_err().to_string();
    assert!(e.contains("limb A") && e.contains("out of reach"), "{e}");
}
