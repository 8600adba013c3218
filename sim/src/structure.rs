//! The URDF the simulator builds: the robot's, without a bare root frame (see
//! `drop_bare_root`), with the foot spheres robot.toml adds (`add_feet`), and with its link flexures (`robots::Flexure`, section 4.3): each
//! flexed link split at its flexure into two links joined by a passive revolute joint,
//! whose spring (`MultibodyJoint::set_spring`, implicit like the servos') is the
//! flexure's stiffness. The near half keeps the link's name and its visuals; the far
//! half (`<link>__distal`) takes its collision shapes (the foot) and the joints to the
//! links further out. Each half carries half the link's mass and inertia at the link's
//! centre of mass (robots::structure's POLICY), so the whole is the URDF's link.

use robots::RobotModel;
use urdf_rs::{Axis, Joint, JointLimit, JointType, LinkName, Pose, Vec3};

/// Name of the far half of a flexed link.
pub fn distal(link: &str) -> String {
    format!("{link}__distal")
}

/// Name of a flexed link's passive joint.
pub fn flexure_joint(link: &str) -> String {
    format!("{link}__flexure")
}

/// A flexure's passive joint and its spring, for the physics.
#[derive(Debug, Clone)]
pub struct FlexureSpring {
    pub joint: String,
    pub stiffness: f64,
    pub damping: f64,
}

/// The URDF the simulator builds: the robot's, with its flexed links split (the
/// original links and joints keep their order; the halves and flexures follow them).
pub fn flexed_urdf(robot: &RobotModel) -> (urdf_rs::Robot, Vec<FlexureSpring>) {
    let mut urdf = robot.urdf.clone();
    drop_bare_root(&mut urdf);
    lump_bare_body(robot, &mut urdf);
    add_feet(robot, &mut urdf);
    let mut springs = Vec::new();
    for f in robot.legs.iter().flat_map(|l| &l.flexures) {
        let at = [f.at.x, f.at.y, f.at.z];
        let shift = |p: &mut Pose| {
            for k in 0..3 {
                p.xyz.0[k] -= at[k];
            }
        };
        let li = urdf.links.iter().position(|l| l.name == f.link).expect("flexed links are validated");
        let mut far = urdf.links[li].clone();
        far.name = distal(&f.link);
        far.visual.clear();
        shift(&mut far.inertial.origin);
        for c in &mut far.collision {
            shift(&mut c.origin);
        }
        let near = &mut urdf.links[li];
        near.collision.clear();
        halve(&mut near.inertial, 1.0 - robots::Flexure::DISTAL_SHARE);
        halve(&mut far.inertial, robots::Flexure::DISTAL_SHARE);
        for j in urdf.joints.iter_mut().filter(|j| j.parent.link == f.link) {
            j.parent.link = far.name.clone();
            shift(&mut j.origin);
        }
        let axis = f.axis.into_inner();
        urdf.joints.push(Joint {
            name: flexure_joint(&f.link),
            joint_type: JointType::Revolute,
            origin: Pose { xyz: Vec3(at), rpy: Vec3([0.0; 3]) },
            parent: LinkName { link: f.link.clone() },
            child: LinkName { link: far.name.clone() },
            axis: Axis { xyz: Vec3([axis.x, axis.y, axis.z]) },
            // No limit a link could reach bending (SiLVIA's bend 0.05 rad under a 2 cm push).
            limit: JointLimit { lower: -3.0, upper: 3.0, effort: 0.0, velocity: 0.0 },
            calibration: None,
            dynamics: None,
            mimic: None,
            safety_controller: None,
        });
        urdf.links.push(far);
        springs.push(FlexureSpring { joint: flexure_joint(&f.link), stiffness: f.stiffness, damping: f.damping });
    }
    (urdf, springs)
}

/// A body link that is a bare frame carrying its mass on links fixed to it (ANYmal's
/// `base`, its `base_inertia` below) takes their mass, centre and inertia, and they
/// keep none: a massless free root made rapier's braced forces wrong (see
/// `drop_bare_root`); lumped, the rigid body is the same.
fn lump_bare_body(robot: &RobotModel, urdf: &mut urdf_rs::Robot) {
    let Some(k) = urdf.links.iter().position(|l| l.name == robot.body_link) else { return };
    if !robots::massless(&urdf.links[k]) {
        return;
    }
    let (m, c, i) = robots::rigid_inertia(urdf, &robot.body_link);
    let group: Vec<String> = robots::rigid_group(urdf, &robot.body_link).into_iter().map(|(name, _)| name).collect();
    for l in urdf.links.iter_mut().filter(|l| group.contains(&l.name)) {
        l.inertial = urdf_rs::Inertial::default();
    }
    let body = &mut urdf.links[k];
    body.inertial.mass.value = m;
    body.inertial.origin = Pose { xyz: Vec3([c.x, c.y, c.z]), rpy: Vec3([0.0; 3]) };
    body.inertial.inertia = urdf_rs::Inertia { ixx: i[(0, 0)], ixy: i[(0, 1)], ixz: i[(0, 2)], iyy: i[(1, 1)], iyz: i[(1, 2)], izz: i[(2, 2)] };
}

/// The foot spheres robot.toml places (`foot_point`, `foot_radius`) where the URDF has
/// none, as `<collision>`s of their foot links named after the feet.
fn add_feet(robot: &RobotModel, urdf: &mut urdf_rs::Robot) {
    for leg in &robot.legs {
        let link = urdf.links.iter_mut().find(|l| l.name == leg.foot_link).expect("validated");
        let named = link.collision.iter().any(|c| c.name.as_deref() == Some(leg.foot.as_str()));
        let spheres = link.collision.iter().filter(|c| matches!(c.geometry, urdf_rs::Geometry::Sphere { .. })).count();
        if named || spheres > 0 {
            // The URDF's own foot (robots::RobotModel took it from there).
            continue;
        }
        let p = leg.kinematics.foot_point;
        link.collision.push(urdf_rs::Collision {
            name: Some(leg.foot.clone()),
            origin: Pose { xyz: Vec3([p.x, p.y, p.z]), rpy: Vec3([0.0; 3]) },
            geometry: urdf_rs::Geometry::Sphere { radius: leg.kinematics.foot_radius },
        });
    }
}

/// Scales an inertial's mass and inertia by `share` (its centre stays).
fn halve(i: &mut urdf_rs::Inertial, share: f64) {
    i.mass.value *= share;
    let t = &mut i.inertia;
    for v in [&mut t.ixx, &mut t.ixy, &mut t.ixz, &mut t.iyy, &mut t.iyz, &mut t.izz] {
        *v *= share;
    }
}

/// A URDF's root that is a bare frame (no mass, no inertia, no collision: a `base_link`)
/// held to one link by a fixed joint is taken out, so that the link it holds is the
/// multibody's root. (Kept, it made rapier's free root a massless body: SiLVIA braced
/// with 2.3 times its feet's forces; tests/suite/world_features.rs.)
fn drop_bare_root(urdf: &mut urdf_rs::Robot) {
    loop {
        let children: std::collections::BTreeSet<&str> = urdf.joints.iter().map(|j| j.child.link.as_str()).collect();
        let Some(root) = urdf.links.iter().position(|l| !children.contains(l.name.as_str())) else { return };
        let l = &urdf.links[root];
        // Visuals do not count: a frame marker's box is no body.
        let bare = robots::massless(l) && l.collision.is_empty();
        let out: Vec<usize> = urdf.joints.iter().enumerate().filter(|(_, j)| j.parent.link == l.name).map(|(k, _)| k).collect();
        if !bare || out.len() != 1 || urdf.joints[out[0]].joint_type != urdf_rs::JointType::Fixed {
            return;
        }
        urdf.joints.remove(out[0]);
        urdf.links.remove(root);
    }
}