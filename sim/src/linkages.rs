//! What a URDF tree cannot say, closed in rapier: the loop closures of a leg's linkage
//! (robot.toml `legs[].loops`, SCALER's 5-bars) and `<mimic>` joints.
//!
//! - A loop closure is an impulse joint between the two links' bodies holding their
//!   points together: in all three directions (a ball joint), or, for a planar loop
//!   (`axis` given), in the loop's plane only: the linkage holds the third direction
//!   itself, and a constraint there would have no Jacobian to act through. Rapier 0.36
//!   solves an impulse joint between two links of one multibody on their relative
//!   Jacobian (`generic_joint_constraint_builder.rs`, "loop closure").
//! - The passive joints have no motor, spring or damping; each start is solved from the
//!   actuated joints by the leg's [`robots::Linkage`], so the loop starts closed.
//! - A mimic joint is a multibody DoF coupling `q = multiplier·q_master + offset`, a
//!   velocity-level equality rapier solves with the contacts.

use crate::physics::JointHandle;
use crate::SimError;
use rapier3d::prelude::*;
use robots::RobotModel;

/// One leg with loop closures, as the simulator keeps it.
#[derive(Debug, Clone)]
pub struct ClosedLeg {
    /// The leg's actuated joints, indices into [`RobotModel::joints`].
    joints: Vec<usize>,
    linkage: robots::Linkage,
    /// Each passive joint: its index among the linkage's coordinates, and its handle.
    passive: Vec<(usize, JointHandle)>,
}

impl ClosedLeg {
    /// The robot's legs with loop closures, their passive joints found by `handle`.
    pub fn of(robot: &RobotModel, handle: &dyn Fn(&str) -> Result<JointHandle, SimError>) -> Result<Vec<ClosedLeg>, SimError> {
        let mut out = Vec::new();
        for leg in &robot.legs {
            let Some(linkage) = &leg.kinematics.linkage else { continue };
            let passive = linkage.passive.iter().map(|&k| Ok((k, handle(&linkage.coordinates[k])?))).collect::<Result<_, SimError>>()?;
            out.push(ClosedLeg { joints: leg.joints.clone(), linkage: linkage.clone(), passive });
        }
        Ok(out)
    }

    /// The passive joints' positions (rad or m) that close the loops with the robot's
    /// actuated joints at `q` (per [`RobotModel::joints`]); `None` where the linkage
    /// cannot close.
    pub fn passive_positions(&self, q: &[f64]) -> Option<Vec<(JointHandle, f64)>> {
        let a: Vec<f64> = self.joints.iter().map(|&j| q[j]).collect();
        let u = self.linkage.assemble(&a)?;
        Some(self.passive.iter().map(|(k, h)| (*h, u[*k])).collect())
    }
}

fn to_rapier(p: &nalgebra::Point3<f64>) -> Vector {
    Vector::new(p.x as f32, p.y as f32, p.z as f32)
}

/// Inserts one impulse joint per loop closure of `robot`'s legs, between the bodies
/// `body_of` gives for its links (posed by the multibody already, loops closed).
pub fn close_loops(
    robot: &RobotModel,
    bodies: &RigidBodySet,
    impulse_joints: &mut ImpulseJointSet,
    body_of: &dyn Fn(&str) -> Option<RigidBodyHandle>,
) -> Result<usize, SimError> {
    let mut n = 0;
    for leg in &robot.legs {
        let Some(linkage) = &leg.kinematics.linkage else { continue };
        for c in &linkage.closures {
            let [b1, b2] = [0, 1].map(|i| body_of(&c.links[i]));
            let (Some(b1), Some(b2)) = (b1, b2) else {
                return Err(SimError::Urdf { path: robot.urdf_path.clone(), message: format!("leg {}: a loop closure's link {:?} has no body in the simulator", leg.name, c.links) });
            };
            let joint = match c.axis {
                None => GenericJointBuilder::new(JointAxesMask::LIN_AXES).local_anchor1(to_rapier(&c.points[0])).local_anchor2(to_rapier(&c.points[1])),
                Some(axis) => {
                    // Frame 1 at the first point with its y on the loop's axis; frame 2 at
                    // the second point, turned alike in the world at the closed start.
                    let r1 = nalgebra::UnitQuaternion::rotation_between(&nalgebra::Vector3::y(), &axis).unwrap_or_else(|| nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), std::f64::consts::PI));
                    let (w1, w2) = (bodies[b1].position().rotation, bodies[b2].position().rotation);
                    let na = |r: Rotation| nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w as f64, r.x as f64, r.y as f64, r.z as f64));
                    let r2 = na(w2).inverse() * na(w1) * r1;
                    let rot = |q: nalgebra::UnitQuaternion<f64>| Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize();
                    GenericJointBuilder::new(JointAxesMask::LIN_X | JointAxesMask::LIN_Z)
                        .local_frame1(Pose::from_parts(to_rapier(&c.points[0]), rot(r1)))
                        .local_frame2(Pose::from_parts(to_rapier(&c.points[1]), rot(r2)))
                }
            };
            impulse_joints.insert(b1, b2, joint.contacts_enabled(false).build(), true);
            n += 1;
        }
    }
    Ok(n)
}

/// Couples each `<mimic>` joint of `urdf` to its master in the robot's multibody.
pub fn couple_mimics(urdf: &urdf_rs::Robot, multibody_joints: &mut MultibodyJointSet, handle: &dyn Fn(&str) -> Result<JointHandle, SimError>) -> Result<usize, SimError> {
    let mut n = 0;
    for j in urdf.joints.iter().filter(|j| j.mimic.is_some()) {
        let m = j.mimic.as_ref().expect("filtered");
        let (follower, master) = (handle(&j.name)?, handle(&m.joint)?);
        let (fh, mh) = (follower.handle, master.handle);
        let mb_of = |b: RigidBodyHandle| multibody_joints.rigid_body_link(b).map(|id| id.multibody);
        if mb_of(follower.body) != mb_of(master.body) {
            return Err(SimError::Urdf { path: urdf.name.clone().into(), message: format!("mimic joint `{}` and its master `{}` are in different multibodies (with [physics] articulation = \"limbs\", a mimic must couple joints of one limb)", j.name, m.joint) });
        }
        let link_of = |h: MultibodyJointHandle, set: &MultibodyJointSet| set.get(h).map(|(_, id)| id);
        let (Some(l2), Some(l1)) = (link_of(fh, multibody_joints), link_of(mh, multibody_joints)) else { continue };
        let Some((mb, _)) = multibody_joints.get_mut(mh) else { continue };
        mb.add_dof_coupling(rapier3d::dynamics::MultibodyDofCoupling {
            link1: l1,
            dof1: 0,
            axis1: master.axis,
            link2: l2,
            dof2: 0,
            axis2: follower.axis,
            coeff: m.multiplier.unwrap_or(1.0) as f32,
            offset: m.offset.unwrap_or(0.0) as f32,
        });
        n += 1;
    }
    Ok(n)
}
