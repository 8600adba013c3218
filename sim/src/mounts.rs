//! Limb mounts for `[physics] articulation = "limbs"` (`crate::articulation`): each
//! leg's first joint gets a small link of its own between it and the link carrying it
//! (`<child>__mount`, at the joint's origin, fixed to that link), so that the leg's
//! multibody can be rooted at it and the servo at the leg's first joint stays a
//! multibody spring (exact). The mounts' mass is taken out of the carrying link's, so
//! that link and mounts together are the URDF's link: same mass, centre and inertia.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use robots::RobotModel;
use urdf_rs::{Inertia, Inertial, Joint, JointLimit, JointType, Link, LinkName, Mass, Pose, Vec3};

/// Each mount's share of the body's mass (small: the body keeps nearly all of it, and
/// a mount's articulated inertia is its limb's).
pub const MASS_SHARE: f64 = 0.01;
/// Radius of the solid sphere each mount's inertia is, m.
const RADIUS: f64 = 0.02;

/// Name of the mount of the limb whose first link is `child`.
pub fn mount(child: &str) -> String {
    format!("{child}__mount")
}

/// Name of the body's anchor: a small link fixed to the body by a multibody joint, so
/// that the body is a multibody's free root even when all its legs hang from mounts
/// (the hand of section 4.2 holds the body by that root's implicit springs, as with
/// one multibody for the robot; an impulse joint's motors in its place loaded the
/// brace differently: PhantomX's feet slid 1-4 mm and a foot's force came out 35 % off
/// the compliance model).
pub fn anchor(body: &str) -> String {
    format!("{body}__anchor")
}

/// Name of a mount's fixed joint to the body.
pub fn mount_joint(child: &str) -> String {
    format!("{child}__mount_joint")
}

/// Adds a mount for each leg's first joint (`RobotModel::legs`), the joint then
/// starting at its mount; the link that carried the joint (the body, or a link of a
/// body joint: SCALER's shifting half) gives up the mount's mass. A leg whose first
/// joint hangs from a massless link keeps no mount (and stays in its parent's
/// multibody). Returns the mounts' fixed joints' names.
pub fn add_mounts(robot: &RobotModel, urdf: &mut urdf_rs::Robot) -> Vec<String> {
    let firsts: Vec<&str> = robot.legs.iter().filter_map(|l| l.joints.first()).map(|&j| robot.joints[j].name.as_str()).collect();
    let hips: Vec<usize> = (0..urdf.joints.len()).filter(|&k| firsts.contains(&urdf.joints[k].name.as_str())).collect();
    let mut parents: Vec<String> = Vec::new();
    for &k in &hips {
        if !parents.contains(&urdf.joints[k].parent.link) {
            parents.push(urdf.joints[k].parent.link.clone());
        }
    }
    let mut names = Vec::new();
    for parent in parents {
        let Some(pk) = urdf.links.iter().position(|l| l.name == parent) else { continue };
        let old = urdf.links[pk].inertial.clone();
        if old.mass.value <= 0.0 {
            continue;
        }
        let (m, c, i) = (old.mass.value, origin(&old.origin).translation.vector, inertia_in_link(&old));
        let mi = MASS_SHARE * m;
        let ii = Matrix3::identity() * (0.4 * mi * RADIUS * RADIUS);
        let mut placed: Vec<Vector3<f64>> = Vec::new();
        let carried: Vec<usize> = hips.iter().copied().filter(|&k| urdf.joints[k].parent.link == parent).collect();
        for k in carried {
            let child = urdf.joints[k].child.link.clone();
            let at = urdf.joints[k].origin.clone();
            placed.push(origin(&at).translation.vector);
            urdf.links.push(Link {
                name: mount(&child),
                inertial: Inertial { origin: Pose::default(), mass: Mass { value: mi }, inertia: to_urdf(&ii) },
                visual: Vec::new(),
                collision: Vec::new(),
            });
            urdf.joints.push(fixed(mount_joint(&child), &parent, mount(&child), at));
            let j = &mut urdf.joints[k];
            j.parent.link = mount(&child);
            j.origin = Pose::default();
            names.push(mount_joint(&child));
        }
        // The parent without its mounts: mass, centre and inertia such that parent +
        // mounts is the URDF's link (parallel axes: S(d) = |d|² 1 − d dᵀ).
        let s = |d: Vector3<f64>| Matrix3::identity() * d.norm_squared() - d * d.transpose();
        let mb = m - mi * placed.len() as f64;
        let cb = (m * c - placed.iter().map(|p| mi * p).sum::<Vector3<f64>>()) / mb;
        let ib = i - mb * s(cb - c) - placed.iter().map(|p| ii + mi * s(p - c)).sum::<Matrix3<f64>>();
        urdf.links[pk].inertial = Inertial { origin: Pose { xyz: Vec3([cb.x, cb.y, cb.z]), rpy: Vec3([0.0; 3]) }, mass: Mass { value: mb }, inertia: to_urdf(&ib) };
    }
    add_anchor(&robot.body_link, urdf);
    names
}

/// The body's anchor (`anchor`): at the body's centre of mass, a share of its mass taken
/// from it there (centre and inertia unchanged but for the anchor's own small sphere).
fn add_anchor(body: &str, urdf: &mut urdf_rs::Robot) {
    let Some(bk) = urdf.links.iter().position(|l| l.name == body) else { return };
    let old = urdf.links[bk].inertial.clone();
    if old.mass.value <= 0.0 {
        return;
    }
    let mi = MASS_SHARE * old.mass.value;
    let ii = Matrix3::identity() * (0.4 * mi * RADIUS * RADIUS);
    let c = origin(&old.origin).translation.vector;
    let ib = inertia_in_link(&old) - ii;
    urdf.links[bk].inertial = Inertial { origin: Pose { xyz: Vec3([c.x, c.y, c.z]), rpy: Vec3([0.0; 3]) }, mass: Mass { value: old.mass.value - mi }, inertia: to_urdf(&ib) };
    urdf.links.push(Link { name: anchor(body), inertial: Inertial { origin: Pose::default(), mass: Mass { value: mi }, inertia: to_urdf(&ii) }, visual: Vec::new(), collision: Vec::new() });
    urdf.joints.push(fixed(format!("{}__joint", anchor(body)), body, anchor(body), Pose { xyz: Vec3([c.x, c.y, c.z]), rpy: Vec3([0.0; 3]) }));
}

/// A fixed joint `name` holding link `child` to `parent` at `origin`.
fn fixed(name: String, parent: &str, child: String, origin: Pose) -> Joint {
    Joint {
        name,
        joint_type: JointType::Fixed,
        origin,
        parent: LinkName { link: parent.to_string() },
        child: LinkName { link: child },
        axis: Default::default(),
        limit: JointLimit::default(),
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    }
}

fn origin(p: &Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::from_euler_angles(r, pi, ya))
}

/// A link's inertia about its centre, in the link's axes.
fn inertia_in_link(i: &Inertial) -> Matrix3<f64> {
    let t = &i.inertia;
    let local = Matrix3::new(t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz);
    let r = origin(&i.origin).rotation.to_rotation_matrix();
    r.matrix() * local * r.matrix().transpose()
}

fn to_urdf(i: &Matrix3<f64>) -> Inertia {
    Inertia { ixx: i[(0, 0)], ixy: i[(0, 1)], ixz: i[(0, 2)], iyy: i[(1, 1)], iyz: i[(1, 2)], izz: i[(2, 2)] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_and_mounts_are_the_urdfs_body() {
        for name in ["silvia", "scaler/climbing"] {
            body_and_mounts(name);
        }
    }

    fn body_and_mounts(name: &str) {
        let robot = RobotModel::load(robots::find_robot(name, std::path::Path::new(".")).unwrap()).unwrap();
        let mut urdf = robot.urdf.clone();
        let original = urdf.clone();
        let joints = add_mounts(&robot, &mut urdf);
        assert_eq!(joints.len(), robot.legs.len(), "{name}: one mount per leg");
        let mut parents: Vec<String> = joints.iter().map(|j| urdf.joints.iter().find(|u| u.name == *j).unwrap().parent.link.clone()).collect();
        parents.push(robot.body_link.clone()); // and the body's anchor
        parents.sort();
        parents.dedup();
        assert!(urdf.joints.iter().any(|u| u.child.link == anchor(&robot.body_link) && u.parent.link == robot.body_link), "{name}: the body's anchor");
        for p in parents {
            let (before, after) = (robots::rigid_inertia(&original, &p), robots::rigid_inertia(&urdf, &p));
            assert!((after.0 - before.0).abs() < 1e-12, "{name} {p}: mass {} vs {}", after.0, before.0);
            assert!((after.1 - before.1).norm() < 1e-12, "{name} {p}: centre {} vs {}", after.1, before.1);
            assert!((after.2 - before.2).norm() < 1e-9 * before.2.norm(), "{name} {p}: inertia {} vs {}", after.2, before.2);
        }
        // Each mount holds a leg's first joint, at that joint's origin.
        for j in &joints {
            let fixed = urdf.joints.iter().find(|u| u.name == *j).unwrap();
            let mount = &fixed.child.link;
            assert!(urdf.joints.iter().any(|u| u.parent.link == *mount && u.joint_type == JointType::Revolute), "{name}: {mount} carries a leg");
        }
    }
}
